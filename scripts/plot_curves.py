#!/usr/bin/env python3
"""Learning curves of planners, imitation then A2C, on one figure (docs/planner.md).

    python3 scripts/plot_curves.py LABEL=PRETRAIN_curves.csv,A2C_curves.csv [LABEL=...] --out OUT.png

Each LABEL names a planner and its two curve files as aos_train_planner writes them
(<stem>_curves.csv beside --out; docs/formats.md, "Learning curves"): its --pretrain run,
then its A2C run from that. Left: the val R@30 (the training's val subset) against the
training's wall-clock time, the A2C run's time counted after the pretraining's; the
imitation points are drawn hollow. Right: A2C's val R@30 and training success (the last 200
episodes) against A2C environment steps.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from results_io import fail  # noqa: E402


def read_curves(path):
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: not readable ({e})")
    needed = {"stage", "env_steps", "seconds", "success_rate", "val_recall_30"}
    if not rows or not needed <= set(rows[0]):
        fail(f"{path}: not a curves file (needs the columns {', '.join(sorted(needed))})")
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="LABEL=PRETRAIN_curves.csv,A2C_curves.csv")
    parser.add_argument("--out", required=True)
    parser.add_argument("--title", default="Learning curves (val R@30 on the training's 96-episode val subset)")
    args = parser.parse_args()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6))
    for k, run in enumerate(args.runs):
        if "=" not in run or "," not in run.split("=", 1)[1]:
            fail(f"'{run}': expected LABEL=PRETRAIN_curves.csv,A2C_curves.csv")
        label, files = run.split("=", 1)
        pre_path, a2c_path = files.split(",", 1)
        pre, a2c = read_curves(pre_path), read_curves(a2c_path)
        colour = f"C{k}"
        pre_t = [float(r["seconds"]) / 60.0 for r in pre]
        pre_v = [float(r["val_recall_30"]) for r in pre]
        offset = pre_t[-1] if pre_t else 0.0
        a2c_t = [offset + float(r["seconds"]) / 60.0 for r in a2c]
        a2c_v = [float(r["val_recall_30"]) for r in a2c]
        left.plot(pre_t, pre_v, "o--", color=colour, mfc="white", label=f"{label}: imitation (BC, DAgger)")
        left.plot([pre_t[-1]] + a2c_t if pre_t else a2c_t, [pre_v[-1]] + a2c_v if pre_v else a2c_v, "-",
                  color=colour, label=f"{label}: A2C")
        steps = [int(r["env_steps"]) / 1000.0 for r in a2c]
        right.plot(steps, a2c_v, "-", color=colour, label=f"{label}: val R@30")
        right.plot(steps, [float(r["success_rate"]) for r in a2c], ":", color=colour,
                   label=f"{label}: training success")
    left.set_xlabel("training time (min, 2 cores)")
    left.set_ylabel("val R@30 (%)")
    left.grid(alpha=0.3)
    left.legend(fontsize=8, loc="lower right")
    right.set_xlabel("A2C environment steps (thousands)")
    right.set_ylabel("%")
    right.grid(alpha=0.3)
    right.legend(fontsize=8, loc="lower right")
    fig.suptitle(args.title)
    fig.tight_layout()
    tmp = args.out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, args.out)


if __name__ == "__main__":
    sys.exit(main())
