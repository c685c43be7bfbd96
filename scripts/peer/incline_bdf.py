#!/usr/bin/env python3
"""The transient incline problem of rodflow, written as a user without rodflow
would write it: the method of lines on the same vertex-centred grid with the
same discrete balances (docs/model.md Secs. 2-6), integrated by
scipy.integrate.solve_ivp(method="BDF") with the Jacobian's sparsity pattern
(scipy's finite-difference Jacobian). An independent implementation: it shares
no code with rodflow, only the equations.

Supports the power law with beta = 1 (closed-form pressure closure) and no
slip, which covers the paper's scenarios.

Usage: incline_bdf.py SCENARIO.json [--cells N] [--rtol R] [--atol A]
       [--epsilon E] [--t-end T] [--snapshot-times T1,T2,...] [--out RESULT.json]

--snapshot-times adds the states at those times (from solve_ivp's dense
output, as rodflow's snapshots come from the BDF interpolant) to the JSON
result, under "snapshots".
"""

import argparse
import json
import math
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

# Component order [xx, yy, zz, xy, xz, yz], as in rodflow.
PAIRS = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]


def to_full(a6):
    """(..., 6) components -> (..., 3, 3) symmetric matrices."""
    m = np.empty(a6.shape[:-1] + (3, 3))
    for k, (i, j) in enumerate(PAIRS):
        m[..., i, j] = a6[..., k]
        m[..., j, i] = a6[..., k]
    return m


def to_six(m):
    return np.stack([m[..., i, j] for i, j in PAIRS], axis=-1)


class Incline:
    def __init__(self, scenario, cells, epsilon):
        s = scenario
        g = s.get("geometry", {})
        d = s["grains"]["diameter_m"]
        self.h = g["height_m"] if "height_m" in g else g["height_diameters"] * d
        self.slope = math.radians(g["slope_deg"])
        self.g = s.get("gravity_m_s2", 9.81)
        gr = s["grains"]
        if "length_m" in gr:
            rg = (gr["length_m"] - d) / (gr["length_m"] + d)
            self.lam = 2 / math.pi * math.atan(5.5 * rg)
            self.psi = 0.85 * math.exp(-4 * rg * rg)
        else:
            self.lam, self.psi = gr["lambda"], gr["psi"]
        r = s["rheology"]
        f = r["friction"]
        assert f["law"] == "power" and f["beta"] == 1, "the peer supports the power law with beta = 1"
        self.mu_s, self.mu_1 = f["mu_s"], f["mu_1"]
        self.phi, self.eta = r["phi"], r["eta"]
        self.rho_s, self.rho = r["solid_density_kg_m3"], r["bulk_density_kg_m3"]
        self.d = d
        o = s["orientation"]
        self.alpha = o["alpha_bar"] * self.h**2 if "alpha_bar" in o else o["alpha_m2"]
        self.nu = o["nu_bar_s"] * self.h if "nu_bar_s" in o else o["nu_m_s"]
        bed = o["bed"]
        if bed == "flat":
            self.a_s = np.array([0.5, 0.0, 0.5, 0.0, 0.0, 0.0])
        elif bed == "isotropic":
            self.a_s = np.array([1 / 3, 1 / 3, 1 / 3, 0.0, 0.0, 0.0])
        else:
            self.a_s = np.array([bed[k] for k in ["xx", "yy", "zz", "xy", "xz", "yz"]])
        assert s.get("velocity", {}).get("slip_m_per_pa_s", 0.0) == 0.0, "the peer supports no slip"
        c = s.get("numerics", {}).get("clustering", 0.9)
        self.n = n = cells
        xi = np.arange(n + 1) / n
        self.y = self.h * (xi - c * np.sin(2 * np.pi * xi) / (2 * np.pi))
        self.y[-1] = self.h
        self.w = np.diff(self.y)
        self.yf = 0.5 * (self.y[:-1] + self.y[1:])
        left = np.concatenate(([0.0], self.w))
        right = np.concatenate((self.w, [0.0]))
        self.vol = 0.5 * (left + right)
        self.wl, self.wr = left / (left + right), right / (left + right)
        self.eps = epsilon
        self.fixed_bed = self.alpha > 0 and self.nu == 0
        self.first = 1 if self.fixed_bed else 0  # first node whose A is an unknown
        # Unit simple shear L = i (x) j.
        self.D = np.zeros((3, 3))
        self.D[0, 1] = self.D[1, 0] = 0.5
        self.W = np.zeros((3, 3))
        self.W[0, 1], self.W[1, 0] = 0.5, -0.5
        self.load = self.rho * self.g * math.cos(self.slope) * (self.h - self.yf)
        self.nv = n
        self.na = n + 1 - self.first

    def split(self, yvec):
        v = np.zeros(self.n + 1)
        v[1:] = yvec[: self.nv]
        a = np.empty((self.n + 1, 6))
        if self.fixed_bed:
            a[0] = self.a_s
        a[self.first :] = yvec[self.nv :].reshape(self.na, 6)
        return v, a

    def initial(self):
        a = np.tile([1 / 3, 1 / 3, 1 / 3, 0.0, 0.0, 0.0], (self.na, 1))
        return np.concatenate((np.zeros(self.nv), a.ravel()))

    def rhs(self, t, yvec):
        v, a = self.split(yvec)
        vp = np.diff(v) / self.w
        rate = np.sqrt(0.5 * vp * vp + self.eps**2)
        dbar = 0.5 * vp / rate
        af = 0.5 * (a[:-1] + a[1:])
        c = self.phi * self.eta * dbar * (2 / 3) * af[:, 3]
        shear_factor = self.phi * dbar * (1 + self.eta * (af[:, 0] + af[:, 1]))
        # Pressure closure, beta = 1: a quadratic in q = sqrt(p).
        k = rate * self.d * math.sqrt(self.rho_s)
        a2 = 1 - self.mu_s * c
        b = self.mu_1 * k * c
        q = (b + np.sqrt(b * b + 4 * a2 * self.load)) / (2 * a2)
        mu = self.mu_s + self.mu_1 * k / q
        sigma = q * q * mu * shear_factor
        # Momentum at nodes 1..N, zero stress above the free surface.
        right = np.concatenate((sigma[1:], [0.0]))
        dv = (right - sigma) / (self.rho * self.vol[1:]) + self.g * math.sin(self.slope)
        # Orientation: production at node rates, diffusion in flux form.
        zero = np.zeros(1)
        node_shear = self.wl * np.concatenate((zero, vp)) + self.wr * np.concatenate((vp, zero))
        node_rate = self.wl * np.concatenate((zero, rate)) + self.wr * np.concatenate((rate, zero))
        am = to_full(a)
        a_d = np.einsum("nij,ij->n", am, self.D)
        flow = self.W @ am - am @ self.W + self.lam * (am @ self.D + self.D @ am - 2 * a_d[:, None, None] * am)
        iso = np.array([1 / 3, 1 / 3, 1 / 3, 0.0, 0.0, 0.0])
        res = self.vol[:, None] * (node_shear[:, None] * to_six(flow) - self.psi * node_rate[:, None] * (a - iso))
        flux = self.alpha * rate[:, None] * np.diff(a, axis=0) / self.w[:, None]
        res[:-1] += flux
        res[1:] -= flux
        if self.alpha > 0 and self.nu > 0:
            res[0] -= self.alpha / self.nu * (a[0] - self.a_s)
        da = res[self.first :] / self.vol[self.first :, None]
        return np.concatenate((dv, da.ravel()))

    def sparsity(self):
        """Node i couples to the unknowns of nodes i-1, i, i+1 (through its two faces)."""
        size = self.nv + 6 * self.na
        pattern = lil_matrix((size, size), dtype=np.int8)

        def unknowns(i):
            idx = [i - 1] if i >= 1 else []
            if i >= self.first:
                start = self.nv + 6 * (i - self.first)
                idx += list(range(start, start + 6))
            return idx

        for i in range(self.n + 1):
            rows = unknowns(i)
            cols = [c for j in (i - 1, i, i + 1) if 0 <= j <= self.n for c in unknowns(j)]
            for r in rows:
                pattern[r, cols] = 1
        return pattern.tocsr()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--cells", type=int, default=200)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--atol", type=float, default=1e-9)
    ap.add_argument("--epsilon", type=float, default=1e-6, help="regularisation of |D| (1/s)")
    ap.add_argument("--t-end", type=float, default=511.0, help="end time (s)")
    ap.add_argument("--snapshot-times", default="", help="comma-separated times (s) < t-end of extra states in the JSON result")
    ap.add_argument("--out", help="write the end state and counters as JSON")
    args = ap.parse_args()
    with open(args.scenario) as f:
        problem = Incline(json.load(f), args.cells, args.epsilon)
    pattern = problem.sparsity()
    snapshot_times = sorted(float(t) for t in args.snapshot_times.split(",") if t.strip())
    assert all(0 < t < args.t_end for t in snapshot_times), "snapshot times must lie in (0, t-end)"
    start = time.perf_counter()
    sol = solve_ivp(
        problem.rhs,
        (0.0, args.t_end),
        problem.initial(),
        method="BDF",
        rtol=args.rtol,
        atol=args.atol,
        jac_sparsity=pattern,
        t_eval=snapshot_times + [args.t_end],
    )
    wall = time.perf_counter() - start
    v, a = problem.split(sol.y[:, -1])
    result = {
        "status": int(sol.status),
        "message": sol.message,
        "t_end_s": float(sol.t[-1]),
        "wall_time_s": wall,
        "cells": args.cells,
        "rtol": args.rtol,
        "atol": args.atol,
        "steps_rhs_evaluations": int(sol.nfev),
        "jacobian_evaluations": int(sol.njev),
        "lu_decompositions": int(sol.nlu),
        "y_m": problem.y.tolist(),
        "velocity_m_s": v.tolist(),
        "orientation": a.tolist(),
        "snapshots": [],
    }
    for k, t in enumerate(snapshot_times):
        vs, as_ = problem.split(sol.y[:, k])
        result["snapshots"].append({"time_s": float(sol.t[k]), "velocity_m_s": vs.tolist(), "orientation": as_.tolist()})
    print(
        f"scipy BDF: status {sol.status} ({sol.message}), t = {sol.t[-1]:.4g} s, wall {wall:.3f} s, "
        f"{sol.nfev} rhs evaluations, {sol.njev} Jacobians, {sol.nlu} LU, surface velocity {v[-1]:.6e} m/s"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f)


if __name__ == "__main__":
    main()
