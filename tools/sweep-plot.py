#!/usr/bin/python3
"""Plots of a sweep's peaks: each channel's max and min against each axis.

Usage: tools/sweep-plot.py SWEEP_DIR [--out DIR] [--channels A,B,...]

Reads SWEEP_DIR/peaks.json (written by `taxidyn sweep`) and writes one PNG per channel
and axis, DIR/<channel>--<axis>.png (DIR defaults to SWEEP_DIR/plots): the channel's
max (solid) and min (dashed) of every done case against the axis's values, one line
per combination of the other axes' values, and the envelope's cases marked. Axes whose
values are not numbers (named cases) are plotted at their positions, labelled.
Debian's numpy and matplotlib (Agg backend).
"""
import argparse
import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def number(s):
    try:
        return float(s)
    except ValueError:
        return None


def safe(name):
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--out")
    ap.add_argument("--channels", help="comma-separated channels (default: all)")
    a = ap.parse_args()
    d = Path(a.sweep_dir)
    try:
        p = json.loads((d / "peaks.json").read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"sweep-plot: {d / 'peaks.json'}: {e}; expected the directory of a finished `taxidyn sweep`")
    out = Path(a.out) if a.out else d / "plots"
    out.mkdir(parents=True, exist_ok=True)
    axes, channels = p["axes"], p["channels"]
    if a.channels:
        want = a.channels.split(",")
        unknown = [c for c in want if c not in channels]
        if unknown:
            sys.exit(f"sweep-plot: no channel {', '.join(unknown)}; the sweep has {', '.join(channels)}")
        channels = want
    done = [c for c in p["cases"] if c["status"] == "done"]
    if not done:
        sys.exit("sweep-plot: no case of the sweep is done")
    written = 0
    for ch in channels:
        env = p["envelope"].get(ch, {})
        for k, axis in enumerate(axes):
            labels = sorted({c["labels"][k] for c in done},
                            key=lambda s: (number(s) is None, number(s) if number(s) is not None else 0, s))
            numeric = all(number(s) is not None for s in labels)
            pos = {s: (number(s) if numeric else i) for i, s in enumerate(labels)}
            lines = {}
            for c in done:
                rest = tuple(l for j, l in enumerate(c["labels"]) if j != k)
                lines.setdefault(rest, []).append(c)
            fig, ax = plt.subplots(figsize=(8, 5))
            for rest, cs in sorted(lines.items()):
                cs = sorted(cs, key=lambda c: pos[c["labels"][k]])
                x = [pos[c["labels"][k]] for c in cs]
                name = ", ".join(f"{axes[j]} {l}" for j, l in zip([j for j in range(len(axes)) if j != k], rest))
                h = ax.plot(x, [c["peaks"][ch]["max"] for c in cs], "o-", lw=1, ms=3, label=name or "max")[0]
                ax.plot(x, [c["peaks"][ch]["min"] for c in cs], "o--", lw=1, ms=3, color=h.get_color())
            for c in done:
                for which, mark in (("max", "^"), ("min", "v")):
                    if env.get(f"{which}_case") == c["id"]:
                        ax.plot(pos[c["labels"][k]], c["peaks"][ch][which], mark, ms=10, mfc="none", color="k",
                                label=f"envelope {which} ({c['id']})")
            if not numeric:
                ax.set_xticks(list(pos.values()), labels)
            ax.set_xlabel(axis)
            ax.set_ylabel(f"{ch}: max (solid), min (dashed)")
            ax.grid(alpha=0.3)
            if len(lines) <= 12:
                ax.legend(fontsize=7)
            ax.set_title(f"{ch} against {axis} ({len(done)} cases)")
            fig.tight_layout()
            fig.savefig(out / f"{safe(ch)}--{safe(axis)}.png", dpi=100)
            plt.close(fig)
            written += 1
    print(f"sweep-plot: {written} plots in {out}")


if __name__ == "__main__":
    main()
