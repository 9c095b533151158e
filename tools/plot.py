#!/usr/bin/python3
"""Plot a taxidyn load history (CSV from `taxidyn run`) to a PNG.

One panel per channel group: strut and tire forces, strokes, and each cut with its
md and fs recoveries together. Uses Debian's numpy and matplotlib.
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

UNITS = {"strut_force": "force [lbf]", "tire_force": "force [lbf]", "stroke": "stroke [in]",
         "stroke_rate": "rate [in/s]", "w": "w [in]", "acc": "acc [in/s²]"}


def groups(names):
    """Channel groups in order: gear quantities, then one group per cut or node."""
    out = {}
    for i, n in enumerate(names):
        prefix, _, q = n.rpartition(".")
        key = q if q in ("strut_force", "tire_force", "stroke", "stroke_rate") else prefix
        out.setdefault(key, []).append(i)
    return out


def ylabel(key):
    if key in UNITS:
        return UNITS[key]
    if key.startswith("M"):
        return "moment [lbf·in]"
    if key.startswith("V"):
        return "shear [lbf]"
    return key


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", required=True, help="PNG file")
    ap.add_argument("--title", default="")
    ap.add_argument("--t-max", type=float, default=None, help="end of the time axis [s]")
    a = ap.parse_args()
    try:
        with open(a.csv) as f:
            names = f.readline().strip().split(",")
        data = np.loadtxt(a.csv, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"plot.py: {a.csv}: {e}")
    if names[0] != "time" or data.shape[1] != len(names):
        sys.exit(f"plot.py: {a.csv}: expected a taxidyn CSV with a time column")
    t = data[:, 0]
    g = groups(names[1:])
    fig, axes = plt.subplots(len(g), 1, figsize=(10, 2.3 * len(g)), sharex=True, squeeze=False)
    for ax, (key, cols) in zip(axes[:, 0], g.items()):
        for c in cols:
            style = "--" if names[c + 1].endswith(".md") else "-"
            ax.plot(t, data[:, c + 1], style, lw=0.9, label=names[c + 1])
        ax.set_ylabel(ylabel(key))
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper left", fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("time [s]")
    if a.t_max is not None:
        axes[-1, 0].set_xlim(t[0], a.t_max)
    if a.title:
        fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.output, dpi=110)


if __name__ == "__main__":
    main()
