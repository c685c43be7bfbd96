#!/usr/bin/env python3
"""Plots of a `rodflow fit` result, from its output directory alone.

    .venv/bin/python scripts/plot_fit.py OUTDIR [-o PREFIX]

Reads OUTDIR/fit.h5 (the fitted profiles, the data and the residuals) and
OUTDIR/fit.json (the profile-likelihood scans), and writes
PREFIX-profiles.png (for each data set and quantity, the data with their
error bars against the fitted profile, height upward) and PREFIX-scans.png
(chi2 along each parameter with the others re-fitted, and the minimum + 1
that bounds the 68 % interval). PREFIX defaults to OUTDIR/fit.
"""

import argparse
import json
import pathlib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

UNITS = {"v": "m/s", "p": "Pa", "theta": "degree"}
COMPONENTS = {"A_xx": (0, 0), "A_yy": (1, 1), "A_zz": (2, 2), "A_xy": (0, 1)}


def profile(steady, quantity):
    """The fitted node profile of a data-file quantity."""
    if quantity in COMPONENTS:
        i, j = COMPONENTS[quantity]
        return steady["A"][:, i, j]
    return steady[quantity][:]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=pathlib.Path)
    parser.add_argument("-o", "--prefix", type=pathlib.Path, default=None)
    args = parser.parse_args()
    prefix = args.prefix or args.outdir / "fit"
    report = json.loads((args.outdir / "fit.json").read_text())

    with h5py.File(args.outdir / "fit.h5", "r") as f:
        panels = []
        for name in sorted(k for k in f if k.startswith("data_")):
            g = f[name]
            quantities = [q.decode() if isinstance(q, bytes) else q for q in g["quantity"][:]]
            for q in dict.fromkeys(quantities):
                panels.append((name, g, q, np.array(quantities) == q))
        fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 4), squeeze=False)
        for ax, (name, g, q, mask) in zip(axes[0], panels):
            steady = g["steady"]
            ax.plot(profile(steady, q), steady["y"][:], "-", label="fit")
            ax.errorbar(
                g["value"][:][mask], g["y"][:][mask], xerr=g["sigma"][:][mask],
                fmt="o", ms=3, capsize=2, label="data",
            )
            ax.set_xlabel(f"{q} ({UNITS.get(q, '1')})")
            ax.set_title(f"{name}: {q}", fontsize=9)
        axes[0][0].set_ylabel("y (m)")
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"{report['status']}, chi2 = {report['chi2']:.4g} for {report['dof']} dof", fontsize=10)
        fig.tight_layout()
        fig.savefig(f"{prefix}-profiles.png", dpi=100)
        plt.close(fig)

    scans = report.get("profile_likelihood", [])
    if scans:
        fig, axes = plt.subplots(1, len(scans), figsize=(4 * len(scans), 3.5), squeeze=False)
        for ax, scan in zip(axes[0], scans):
            chi2 = np.array([np.nan if c is None else c for c in scan["chi2"]])
            ax.plot(scan["values"], chi2, "o-")
            ax.axhline(report["chi2"] + 1.0, color="grey", ls="--", lw=1, label="min + 1")
            lo, hi = scan["interval_68"]
            for x in (lo, hi):
                if x is not None:
                    ax.axvline(x, color="grey", ls=":", lw=1)
            ax.set_xlabel(scan["parameter"])
            ax.set_ylabel("chi2 (others re-fitted)")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(f"{prefix}-scans.png", dpi=100)
        plt.close(fig)
    print(f"wrote {prefix}-profiles.png" + (f" and {prefix}-scans.png" if scans else ""))


if __name__ == "__main__":
    main()
