#!/usr/bin/env python3
"""Draw the plots of a work-precision study (rodflow-study accuracy) as PNG.

Reads DIR/plots.json, written by the study beside its SVG plots (the same
lines), and writes DIR/<name>.png for each plot: log-log, one line per grid or
tolerance, dashed lines are guides.

Usage: .venv/bin/python scripts/plot_study.py DIR [DIR ...]
(bash scripts/venv.sh installs matplotlib into .venv.)
"""

import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def visible(points):
    return [(x, y) for x, y in points if x is not None and y is not None and x > 0 and y > 0 and math.isfinite(x) and math.isfinite(y)]


def draw(spec, path):
    plot = spec["plot"]
    fig, ax = plt.subplots(figsize=(7.6, 4.8))
    for series in plot["series"]:
        pts = visible(series["points"])
        if not pts:
            continue
        xs, ys = zip(*pts)
        if series["dashed"]:
            ax.plot(xs, ys, "--", color="grey", label=series["label"])
        else:
            ax.plot(xs, ys, "o-", ms=4, label=series["label"])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(plot["x_label"])
    ax.set_ylabel(plot["y_label"])
    ax.set_title(plot["title"], fontsize=9)
    ax.grid(True, which="major", alpha=0.4)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for d in map(Path, sys.argv[1:]):
        for spec in json.loads((d / "plots.json").read_text()):
            out = d / (Path(spec["file"]).stem + ".png")
            draw(spec, out)
            print(out)


if __name__ == "__main__":
    main()
