#!/usr/bin/env python3
"""Compare the scipy peer's end state (incline_bdf.py --out) with a rodflow
HDF5 result on the same grid: the largest differences in v (relative to the
surface velocity) and in A.

Usage: compare.py PEER.json RODFLOW.h5 [--group steady|transient]
"""

import argparse
import json

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("peer")
ap.add_argument("rodflow")
ap.add_argument("--group", default="steady", help="steady, or transient (its last snapshot)")
args = ap.parse_args()
with open(args.peer) as f:
    peer = json.load(f)
with h5py.File(args.rodflow, "r") as f:
    g = f[args.group]
    y, v, a = g["y"][:], g["v"][:], g["A"][:]
    if args.group == "transient":
        v, a = v[-1], a[-1]
a6 = np.stack([a[:, 0, 0], a[:, 1, 1], a[:, 2, 2], a[:, 0, 1], a[:, 0, 2], a[:, 1, 2]], axis=-1)
assert np.allclose(y, peer["y_m"], rtol=1e-12, atol=0), "the two runs must use the same grid"
dv = np.max(np.abs(v - np.array(peer["velocity_m_s"]))) / abs(v[-1])
da = np.max(np.abs(a6 - np.array(peer["orientation"])))
print(f"max |dv|/v_surface = {dv:.3e}, max |dA| = {da:.3e} ({len(y) - 1} cells)")
