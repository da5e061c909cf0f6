#!/usr/bin/python3
"""Plots a detector range report (aos_fit_detector --evaluate --views range --report R.json).

    scripts/plot_detector_range.py REPORT.json OUT.png [--before OLD.json] [--visible half|partly]
        [--label TEXT] [--before-label TEXT]

Left: recall@0.25 against the distance to the target, one line per category (and all);
right: "seen" (a proposal of the target's class overlapping it). Views with at least half
of the target visible by default. With --before, a second report is drawn dashed (a model
before a change). Bins with fewer than 10 views are left out. Written atomically.
"""
import argparse
import json
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

CATEGORIES = ["Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue", "all"]
COLOURS = {"Box": "tab:brown", "Newspaper": "tab:gray", "GarbageCan": "tab:green", "WateringCan": "tab:blue",
           "HousePlant": "tab:olive", "Statue": "tab:purple", "all": "black"}
MIN_VIEWS = 10


def load(path):
    try:
        with open(path) as f:
            report = json.load(f)
        report["categories"], report["distance_bins_from_m"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"plot_detector_range: {path}: not a range report ({e})")
    return report


def series(report, category, visible, field):
    edges = report["distance_bins_from_m"]
    xs, ys = [], []
    for k, cell in enumerate(report["categories"][category][visible]):
        if cell["views"] < MIN_VIEWS:
            continue
        # Bin centres; the last, open bin is drawn half a metre past its lower edge.
        xs.append(edges[k] + 0.5)
        ys.append(cell[field])
    return xs, ys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("out")
    parser.add_argument("--before", help="a second report, drawn dashed")
    parser.add_argument("--label", default=None, help="legend text of REPORT (default: its file name)")
    parser.add_argument("--before-label", default=None, help="legend text of --before (default: its file name)")
    parser.add_argument("--visible", choices=["half", "partly"], default="half")
    args = parser.parse_args()
    after = load(args.report)
    before = load(args.before) if args.before else None

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    for ax, field, title in ((axes[0], "recall_at_0.25", "recall@0.25 (detection IoU > 0.25)"),
                             (axes[1], "seen", "seen (a right-class proposal overlaps the target)")):
        for c in CATEGORIES:
            width = 2.5 if c == "all" else 1.5
            xs, ys = series(after, c, args.visible, field)
            ax.plot(xs, ys, marker="o", color=COLOURS[c], linewidth=width, label=c)
            if before:
                xs, ys = series(before, c, args.visible, field)
                ax.plot(xs, ys, linestyle="--", color=COLOURS[c], linewidth=1, alpha=0.7)
        ax.set_title(title)
        ax.set_xlabel("horizontal distance to the target (m; bin centres, last bin >= 5 m)")
        ax.set_xticks([0.5, 1.5, 2.5, 3.5, 4.5, 5.5], ["0-1", "1-2", "2-3", "3-4", "4-5", ">=5"])
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("% of views")
    which = "at least half" if args.visible == "half" else "less than half (but some)"
    note = f"{after['split']} split, {after['views']} views of {after['samples']} samples; {which} of the target visible"
    if before:
        label = args.label or os.path.basename(args.report)
        before_label = args.before_label or os.path.basename(args.before)
        note += f"\nsolid: {label}; dashed: {before_label}"
    fig.suptitle(note, fontsize=10)
    axes[1].legend(loc="lower left", fontsize=9)
    fig.tight_layout()

    out_dir = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=out_dir)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=100)
        os.replace(tmp, args.out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


if __name__ == "__main__":
    main()
