"""What a Python user of rodflow pays for a run from rest, against the scipy
peer in the same process (docs/python.md, "Cost").

The scipy peer is scripts/peer/incline_bdf.py: the same discrete balances,
integrated by `solve_ivp(method="BDF")` with the Jacobian's sparsity, to
t = 511 s (where rodflow's run of the paper case is steady), no output. In
each round, back to back: the peer once, then `rodflow.run` three times
as a dict of arrays and three times as a Dataset (every snapshot and step
row kept, no error estimate). The paper case and the thin layer at 200
cells, rtol 1e-6, atol 1e-9, as the user-path bench (crates/study/benches/
user_path.rs) runs them.

Run: .venv/bin/python python/benches/peer.py [--rounds N]
"""

import argparse
import importlib.util
import json
import pathlib
import statistics
import subprocess
import time

from scipy.integrate import solve_ivp

import rodflow

REPO = pathlib.Path(__file__).resolve().parents[2]
CASES = {
    "paper case": REPO / "scenarios" / "paper" / "alpha-0.01_nu-0.05.json",
    "thin layer": REPO / "scenarios" / "paper" / "alpha-0.001_nu-0.05.json",
}
CELLS = 200
T_END = 511.0


def peer_module():
    spec = importlib.util.spec_from_file_location("incline_bdf", REPO / "scripts" / "peer" / "incline_bdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def peer_run(peer, scenario: rodflow.Scenario) -> float:
    """The peer's solve_ivp wall time (s), as its main() measures it."""
    s = scenario.to_dict()
    problem = peer.Incline(s, CELLS, s["transient"]["regularisation_per_s"])
    pattern = problem.sparsity()
    start = time.perf_counter()
    sol = solve_ivp(
        problem.rhs,
        (0.0, T_END),
        problem.initial(),
        method="BDF",
        rtol=s["transient"]["rtol"],
        atol=s["transient"]["atol"],
        jac_sparsity=pattern,
    )
    wall = time.perf_counter() - start
    assert sol.status == 0, sol.message
    return wall


def timed_run(scenario, use_xarray):
    start = time.perf_counter()
    h = rodflow.run(scenario, error_estimate=False, xarray=use_xarray)
    wall = time.perf_counter() - start
    status = h.attrs["status"] if use_xarray else h["attrs"]["status"]
    assert status == "steady", status
    return wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    revision = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    peer = peer_module()
    print(f"# rodflow.run against the scipy peer in one process, revision {revision}")
    print(f"# {args.rounds} rounds; {CELLS} cells; medians, ratios per round")
    print("| case | peer (s) | rodflow.run → dict (ms) | peer / run | → Dataset (ms) | peer / run |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, path in CASES.items():
        scenario = rodflow.Scenario.from_file(path).with_values({"numerics.cells": CELLS})
        peers, dicts, sets, r_dict, r_set = [], [], [], [], []
        for _ in range(args.rounds):
            p = peer_run(peer, scenario)
            d = statistics.median(timed_run(scenario, False) for _ in range(3))
            x = statistics.median(timed_run(scenario, True) for _ in range(3))
            peers.append(p)
            dicts.append(d)
            sets.append(x)
            r_dict.append(p / d)
            r_set.append(p / x)
        m = statistics.median
        print(
            f"| {name} | {m(peers):.3f} | {m(dicts) * 1e3:.1f} | {m(r_dict):.1f} "
            f"| {m(sets) * 1e3:.1f} | {m(r_set):.1f} |"
        )


if __name__ == "__main__":
    main()
