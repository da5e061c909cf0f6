#!/usr/bin/env python3
"""The stop controller's threshold, swept from one run that never stops (docs/planner.md).

    aos_eval --benchmark DIR --split val --policy learned --detector learned --stop learned \
             --stop-threshold 0.999 --episodes NOSTOP.jsonl --out NOSTOP.json
    python3 docs/examples/stop_threshold_sweep.py NOSTOP.jsonl [--thresholds 0.25 0.3 ...]

(`--policy oracle`, `--planner-model M`: any policy with the learned stop.) Per category: R@30.

At 0.999 no episode stops (the script refuses a log in which one did), so every walk is
whole. A
threshold does not change the walk before its stop (the planner does not see the stop
rule), so the run with threshold X stops at the first step whose confidence exceeds X:
this replays that rule on the logged steps and prints R@10 and R@30 per threshold, with
the paired 95 % bootstrap interval of the difference to the first threshold (the same
episodes, so the interval is much narrower than each row's own). With X = 0.25 it gives
the figures of the run made at 0.25 exactly.
"""
import argparse
import json
import sys

import numpy as np

CATEGORIES = ("Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue")
SUCCESS_IOU = 0.25


def outcomes(episodes, threshold, budget):
    """Success of each episode when it stops at the first confidence above `threshold`."""
    success = np.zeros(len(episodes), bool)
    for k, episode in enumerate(episodes):
        steps = episode["steps"][:budget]
        stop = next((s for s in steps if s["confidence"] > threshold), steps[-1])
        success[k] = stop["iou"] > SUCCESS_IOU  # no stop: the last view's box counts (R@T)
    return success


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("log", help="episode log (aos_eval --episodes) of a never-stopping run")
    parser.add_argument("--thresholds", type=float, nargs="+", default=[0.25, 0.3, 0.35, 0.4, 0.45, 0.5])
    parser.add_argument("--resamples", type=int, default=2000)
    args = parser.parse_args()
    try:
        with open(args.log) as f:
            episodes = [json.loads(line) for line in f if line.strip()]
    except (OSError, ValueError) as e:
        sys.exit(f"stop_threshold_sweep: {args.log}: {e}")
    if not episodes:
        sys.exit(f"stop_threshold_sweep: {args.log}: no episodes")
    stopped = sum(e.get("stop_step") is not None for e in episodes)
    if stopped:
        sys.exit(f"stop_threshold_sweep: {args.log}: {stopped} episodes stopped before their budget: "
                 "make the run with --stop-threshold 0.999")
    category = np.array([e["target"] for e in episodes])
    resample = np.random.default_rng(0).integers(0, len(episodes), (args.resamples, len(episodes)))
    reference = {T: outcomes(episodes, args.thresholds[0], T).astype(float) for T in (10, 30)}
    print(f"{len(episodes)} episodes; differences to threshold {args.thresholds[0]}, paired")
    for threshold in args.thresholds:
        cells = []
        for T in (10, 30):
            success = outcomes(episodes, threshold, T)
            diff = (success - reference[T])[resample].mean(axis=1) * 100
            cells.append(f"R@{T} {success.mean() * 100:6.2f} ({diff.mean():+.2f} "
                         f"[{np.percentile(diff, 2.5):+.2f}, {np.percentile(diff, 97.5):+.2f}])")
        per_category = " ".join(f"{c} {success[category == c].mean() * 100:.1f}" for c in CATEGORIES)
        print(f"threshold {threshold:.2f}: " + "  ".join(cells) + "  " + per_category)


if __name__ == "__main__":
    main()
