"""Print a steady rodflow result: a few rows of the profiles, read with h5py."""
import sys

import h5py
import numpy as np

with h5py.File(sys.argv[1], "r") as f:
    print(f"{sys.argv[1]}: rodflow {f.attrs['rodflow_version']}, status {f.attrs['status']}")
    s = f["steady"]
    y_bar, v, p = s["y_bar"][:], s["v"][:], s["p"][:]
    theta, a3, zeta = s["theta"][:], s["nematic_order"][:], s["ordering"][:]
    print(f"{'y/h':>6} {'v [' + s['v'].attrs['units'] + ']':>12} {'p [' + s['p'].attrs['units'] + ']':>11}"
          f" {'theta [' + s['theta'].attrs['units'] + ']':>14} {'a_3':>7} {'zeta':>7}")
    for i in np.linspace(0, len(y_bar) - 1, 11).astype(int):
        print(f"{y_bar[i]:6.3f} {v[i]:12.5e} {p[i]:11.4e} {theta[i]:14.3f} {a3[i]:7.4f} {zeta[i]:7.4f}")
