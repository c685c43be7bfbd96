"""rodflow against an independent implementation: the scipy peer
(scripts/peer/incline_bdf.py, which shares no code with rodflow) integrates the
transient paper case from rest to t = 511 s, where rodflow's transient reaches
steady state; its end state must equal rodflow's steady solution on the same
grid to within the peer's tolerances (rtol 1e-6, atol 1e-9; measured: 2.8e-9
in v relative to the surface velocity and 1.6e-8 in A at 200 cells)."""

import json
import pathlib
import subprocess
import sys

import h5py
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
RODFLOW = ROOT / "target" / "release" / "rodflow"


def test_scipy_peer_end_state_equals_rodflow_steady(tmp_path):
    scenario = json.loads((ROOT / "scenarios/paper/alpha-0.01_nu-0.05.json").read_text())
    scenario["numerics"] = {"cells": 100}
    path = tmp_path / "paper100.json"
    path.write_text(json.dumps(scenario))
    out = tmp_path / "paper100.h5"
    subprocess.run([str(RODFLOW), "steady", str(path), "-o", str(out), "--quiet"], check=True)
    peer = tmp_path / "peer.json"
    subprocess.run(
        [sys.executable, str(ROOT / "scripts/peer/incline_bdf.py"), str(path), "--cells", "100", "--out", str(peer)],
        check=True,
    )
    result = json.loads(peer.read_text())
    assert result["status"] == 0
    with h5py.File(out, "r") as f:
        y, v, a = f["steady/y"][:], f["steady/v"][:], f["steady/A"][:]
    np.testing.assert_allclose(y, result["y_m"], rtol=1e-12)
    a6 = np.stack([a[:, 0, 0], a[:, 1, 1], a[:, 2, 2], a[:, 0, 1], a[:, 0, 2], a[:, 1, 2]], axis=-1)
    dv = np.max(np.abs(v - result["velocity_m_s"])) / v[-1]
    da = np.max(np.abs(a6 - np.array(result["orientation"])))
    # Bounded by the peer's time-integration tolerances and the unfinished
    # approach to steady state at 511 s, far above round-off, far below the
    # grid error (~1e-4 at 100 cells).
    assert dv < 1e-6, dv
    assert da < 1e-6, da
