#!/usr/bin/env python3
"""Draw the paper's figures 2-5 from a rodflow sweep, and the history of a
transient run, with matplotlib's headless Agg backend.

    python scripts/figures.py steady out/figures/paper/index.json \
        --label printed --tag printed --out docs/figures
    python scripts/figures.py transient run.h5 --tag dense --out docs/figures

Every number drawn is read from the HDF5 files (``rodflow steady``/``sweep``
layout, docs/output.md; the transient layout, docs/figures.md); nothing is
recomputed here apart from the normalisations v/h and p/(rho g h).
``--manifest FILE`` writes what was drawn (figure, sources, per-curve
ranges) as JSON.
"""

import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 100


class FigureError(Exception):
    """Input the figures cannot be drawn from."""


# ---------------------------------------------------------------- steady sweeps


def _coefficient(orientation, bar_key, si_key, scale):
    """alpha_bar / nu_bar from the scenario, whichever way it was given."""
    value = orientation.get(bar_key)
    if value is None and orientation.get(si_key) is not None:
        value = orientation[si_key] / scale
    if value is None:
        raise FigureError(f"scenario gives neither orientation.{bar_key} nor {si_key}")
    return float(value)


def load_case(path):
    """The profiles of one steady result file, normalised as in the paper."""
    with h5py.File(path, "r") as f:
        if "steady" not in f:
            raise FigureError(f"{path}: no /steady group (not a steady result file)")
        scenario = json.loads(f.attrs["scenario"])
        s = f["steady"]
        h = float(s.attrs["height_m"])
        rho = float(scenario["rheology"]["bulk_density_kg_m3"])
        g = float(scenario["gravity_m_s2"])
        o = scenario["orientation"]
        return {
            "file": path,
            "alpha_bar": _coefficient(o, "alpha_bar", "alpha_m2", h * h),
            "nu_bar": _coefficient(o, "nu_bar_s", "nu_m_s", h),
            "rho": rho,
            "y_bar": s["y_bar"][:],
            "theta": s["theta"][:],
            "a3": s["nematic_order"][:],
            "zeta": s["ordering"][:],
            "v_bar": s["v"][:] / h,
            "p_bar": s["p"][:] / (rho * g * h),
        }


def load_sweep(index_path):
    """The solved cases of a sweep index (index.json), read from their files."""
    with open(index_path, encoding="utf-8") as f:
        index = json.load(f)
    base = os.path.dirname(os.path.abspath(index_path))
    cases = []
    for row in index.get("cases", []):
        if row.get("status") != "ok" or not row.get("file"):
            print(f"figures: skipping case {row.get('name')} ({row.get('status')})", file=sys.stderr)
            continue
        case = load_case(os.path.join(base, row["file"]))
        case["name"] = row["name"]
        cases.append(case)
    if not cases:
        raise FigureError(f"{index_path}: no solved case to draw")
    return index, cases


def _select(cases, **fixed):
    """Cases whose parameters equal `fixed`, sorted by the free parameter."""
    picked = [c for c in cases if all(math.isclose(c[k], v, rel_tol=1e-12, abs_tol=1e-15) for k, v in fixed.items())]
    free = "nu_bar" if "alpha_bar" in fixed else "alpha_bar"
    return sorted(picked, key=lambda c: c[free])


def _values(cases, key):
    return sorted({c[key] for c in cases})


def _ends(values):
    """The smallest and largest value (one if they coincide)."""
    return [values[0]] if len(values) == 1 else [values[0], values[-1]]


SYMBOL = {"alpha_bar": "ᾱ", "nu_bar": "ν̄"}
QUANTITY = {
    "theta": ("θ (degree)", "θ"),
    "a3": ("nematic order a₃", "a₃"),
    "zeta": ("ordering ζ", "ζ"),
    "v_bar": ("v̄ = v/h (1/s)", "v̄"),
    "p_bar": ("p̄ = p/(ρgh)", "p̄"),
    "p_dev": ("p̄ − p̄(0)(1 − ȳ)", "p̄ departure"),
}


def _curve(case, quantity):
    if quantity == "p_dev":
        return case["p_bar"] - case["p_bar"][0] * (1.0 - case["y_bar"])
    return case[quantity]


class Drawing:
    """Collects what was drawn, for the manifest."""

    def __init__(self):
        self.figures = []

    def panel(self, ax, cases, quantity, free, record, title):
        label, _ = QUANTITY[quantity]
        for case in cases:
            y = _curve(case, quantity)
            ax.plot(case["y_bar"], y, label=f"{SYMBOL[free]} = {case[free]:g}")
            finite = y[np.isfinite(y)]
            record["curves"].append(
                {
                    "panel": title,
                    "quantity": quantity,
                    "case": case["name"],
                    "file": case["file"],
                    "min": float(finite.min()) if finite.size else None,
                    "max": float(finite.max()) if finite.size else None,
                }
            )
        ax.set_xlabel("ȳ = y/h")
        ax.set_ylabel(label)
        ax.set_title(title, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)

    def save(self, fig, path, record):
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
        record["png"] = path
        self.figures.append(record)


def _heading(number, what, label, rho):
    prefix = f"{label} " if label else ""
    return f"Fig. {number} analogue: {what} — {prefix}ρ = {rho:g} kg/m³"


def steady_figures(index_path, out_dir, label="", tag="sweep"):
    """Figures 2-5 of a sweep; returns the manifest records."""
    _, cases = load_sweep(index_path)
    rhos = _values(cases, "rho")
    if len(rhos) != 1:
        raise FigureError(f"{index_path}: cases with different bulk densities {rhos}")
    rho = rhos[0]
    alphas, nus = _values(cases, "alpha_bar"), _values(cases, "nu_bar")
    os.makedirs(out_dir, exist_ok=True)
    drawing = Drawing()
    orientation = ["theta", "a3", "zeta"]

    # Fig. 2: the alpha sweep at the smallest and largest nu; Fig. 3: the nu
    # sweep at the smallest and largest alpha.
    for number, fixed_key, free, fixed_values in (
        (2, "nu_bar", "alpha_bar", _ends(nus)),
        (3, "alpha_bar", "nu_bar", _ends(alphas)),
    ):
        fig, axes = plt.subplots(len(fixed_values), 3, figsize=(12, 3.6 * len(fixed_values)), squeeze=False)
        record = {"figure": number, "curves": []}
        for row, value in zip(axes, fixed_values):
            chosen = _select(cases, **{fixed_key: value})
            for ax, quantity in zip(row, orientation):
                title = f"{QUANTITY[quantity][1]} at {SYMBOL[fixed_key]} = {value:g}"
                drawing.panel(ax, chosen, quantity, free, record, title)
        fig.suptitle(_heading(number, f"{SYMBOL[free]} sweep", label, rho))
        fig.tight_layout()
        drawing.save(fig, os.path.join(out_dir, f"fig{number}-{tag}.png"), record)

    # Figs. 4 and 5: (a) the smallest nu, varying alpha; (b) the largest
    # alpha, varying nu, as in the paper; (c), not in the paper, the largest
    # nu, varying alpha. Fig. 5 also shows the departure from a straight line.
    panels = [("nu_bar", nus[0], "alpha_bar"), ("alpha_bar", alphas[-1], "nu_bar")]
    if len(nus) > 1:
        panels.append(("nu_bar", nus[-1], "alpha_bar"))
    for number, quantities in ((4, ["v_bar"]), (5, ["p_bar", "p_dev"])):
        fig, axes = plt.subplots(
            len(quantities), len(panels), figsize=(5 * len(panels), 3.8 * len(quantities)), squeeze=False
        )
        record = {"figure": number, "curves": []}
        for r, quantity in enumerate(quantities):
            for col, (fixed_key, value, free) in enumerate(panels):
                chosen = _select(cases, **{fixed_key: value})
                title = f"({'abc'[col]}) {QUANTITY[quantity][1]} at {SYMBOL[fixed_key]} = {value:g}"
                drawing.panel(axes[r][col], chosen, quantity, free, record, title)
        what = "velocity" if number == 4 else "pressure"
        fig.suptitle(_heading(number, what, label, rho))
        fig.tight_layout()
        drawing.save(fig, os.path.join(out_dir, f"fig{number}-{tag}.png"), record)
    return drawing.figures


# ------------------------------------------------------------- transient runs


def transient_figures(run_path, out_dir, tag="transient"):
    """Space-time maps of a_3 and θ, and the histories of the boundary-layer
    thickness and the surface velocity, of a transient run file."""
    with h5py.File(run_path, "r") as f:
        if "transient" not in f:
            raise FigureError(f"{run_path}: no /transient group (not a transient run file)")
        t = f["transient"]
        y_bar, time = t["y_bar"][:], t["time"][:]
        a3, theta = t["nematic_order"][:], t["theta"][:]
        steps = t["steps"]
        step_time = steps["time"][:]
        surface = steps["surface_velocity"][:]
        layer = steps["boundary_layer_thickness"][:]
        status = f.attrs.get("status", "")
    if a3.shape != (time.size, y_bar.size):
        raise FigureError(f"{run_path}: nematic_order has shape {a3.shape}, expected {(time.size, y_bar.size)}")
    os.makedirs(out_dir, exist_ok=True)
    records = []

    later = time > 0  # log10 time: the initial state at t = 0 has no place
    log_t = np.log10(time[later])
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, data, name, cmap in ((axes[0], a3, "nematic order a₃", "viridis"), (axes[1], theta, "θ (degree)", "magma")):
        mesh = ax.pcolormesh(log_t, y_bar, np.ma.masked_invalid(data[later].T), shading="nearest", cmap=cmap)
        fig.colorbar(mesh, ax=ax, label=name)
        ax.set_xlabel("log₁₀ (t / s)")
        ax.set_ylabel("ȳ = y/h")
        ax.set_title(name, fontsize=9)
    fig.suptitle(f"Transient run {os.path.basename(run_path)} ({status}): orientation against height and time")
    fig.tight_layout()
    path = os.path.join(out_dir, f"transient-{tag}-maps.png")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    records.append({"figure": "transient maps", "png": path, "sources": [run_path]})

    positive = step_time > 0
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, data, name in ((axes[0], layer, "boundary-layer thickness (m)"), (axes[1], surface, "surface velocity (m/s)")):
        ax.plot(step_time[positive], data[positive])
        ax.set_xscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Transient run {os.path.basename(run_path)}: history")
    fig.tight_layout()
    path = os.path.join(out_dir, f"transient-{tag}-history.png")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    records.append({"figure": "transient history", "png": path, "sources": [run_path]})
    return records


# ------------------------------------------------------------------------ CLI


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="kind", required=True)
    steady = sub.add_parser("steady", help="figures 2-5 from a sweep index (index.json)")
    steady.add_argument("index", help="index.json written by `rodflow sweep`")
    steady.add_argument("--label", default="", help='words before "ρ = …" in the titles, e.g. printed')
    steady.add_argument("--tag", default="sweep", help="file-name suffix: fig2-<tag>.png")
    steady.add_argument("--out", required=True, help="directory of the PNGs")
    steady.add_argument("--manifest", help="write what was drawn to this JSON file")
    transient = sub.add_parser("transient", help="maps and histories of a transient run file")
    transient.add_argument("run", help="HDF5 file written by `rodflow run`")
    transient.add_argument("--tag", default="transient", help="file-name part: transient-<tag>-maps.png")
    transient.add_argument("--out", required=True, help="directory of the PNGs")
    transient.add_argument("--manifest", help="write what was drawn to this JSON file")
    args = parser.parse_args(argv)
    try:
        if args.kind == "steady":
            records = steady_figures(args.index, args.out, args.label, args.tag)
        else:
            records = transient_figures(args.run, args.out, args.tag)
    except (FigureError, OSError, KeyError) as e:
        print(f"figures: error: {e}", file=sys.stderr)
        return 1
    if args.manifest:
        with open(args.manifest, "w", encoding="utf-8") as f:
            json.dump({"figures": records}, f, indent=1)
    for r in records:
        print(f"figures: wrote {r['png']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
