#!/usr/bin/env python3
"""Two planners on the same episodes, paired (docs/planner.md, "The CNN encoder").

    python3 scripts/compare_planners.py A.jsonl B.jsonl [--names A,B] [--T 10,20,30] [--json OUT.json]

A and B are `aos_eval --episodes` logs of two methods on one split (e.g. `--method csasr-cnn`
and `--method csasr`). Printed, overall and per target category: R@T of each, for each T, with
the paired difference A - B and its 95 % bootstrap interval (scripts/paired.py: the pair of an
episode's outcomes stays together), and MEL@T (mean episode length, src/benchmark/metrics.cpp:
the stop step of a success that stopped, else T) of each with its paired difference. An
interval that excludes 0 is marked with *.
"""
import argparse
import json
import sys

import numpy as np

import paired
from results_io import fail

CATEGORIES = ["Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue"]
RESAMPLES = 10000


def length(record, T):
    """MEL's length of an episode at budget T (src/benchmark/metrics.cpp, evaluate)."""
    steps = record["steps"]
    if not steps:
        return T
    stop = record.get("stop_step")
    stopped = stop is not None and stop <= T
    return stop if stopped and paired.success(record, T) else T


def mean_difference(values, seed):
    """Mean of per-episode differences and its 95 % bootstrap interval."""
    d = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    means = np.sort(d[rng.integers(0, len(d), size=(RESAMPLES, len(d)))].mean(axis=1))
    low, high = np.quantile(means, [0.025, 0.975])
    return float(d.mean()), float(low), float(high)


def compare(a, b, budgets, subset=None):
    ids = sorted(i for i in a if subset is None or a[i].get("target") == subset)
    if not ids:
        fail(f"no episodes of {subset}")
    sa, sb = {i: a[i] for i in ids}, {i: b[i] for i in ids}
    row = {"episodes": len(ids)}
    for T in budgets:
        ra = 100.0 * np.mean([paired.success(sa[i], T) for i in ids])
        rb = 100.0 * np.mean([paired.success(sb[i], T) for i in ids])
        d, low, high = paired.difference(sa, sb, T, names=("A", "B"))
        la = [length(sa[i], T) for i in ids]
        lb = [length(sb[i], T) for i in ids]
        md, mlow, mhigh = mean_difference([x - y for x, y in zip(la, lb)], paired.SEED + T)
        row[f"T{T}"] = {"recall": [ra, rb], "recall_difference": [d, low, high],
                        "mel": [float(np.mean(la)), float(np.mean(lb))], "mel_difference": [md, mlow, mhigh]}
    return row


def cell(v, low, high, digits=2):
    star = "*" if low > 0 or high < 0 else ""
    return f"{v:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}]{star}"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--names", default="A,B", help="the two methods' names for the table (default A,B)")
    parser.add_argument("--T", default="10,20,30", help="budgets (default 10,20,30)")
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    names = args.names.split(",")
    if len(names) != 2:
        fail(f"--names: expected two names separated by a comma, got '{args.names}'")
    try:
        budgets = [int(t) for t in args.T.split(",")]
    except ValueError:
        fail(f"--T: expected budgets like 10,20,30, got '{args.T}'")
    if any(T < 1 for T in budgets):
        fail(f"--T: budgets must be >= 1, got '{args.T}'")
    a, b = paired.load_episodes(args.a), paired.load_episodes(args.b)
    if a.keys() != b.keys():
        only = sorted(a.keys() ^ b.keys())
        fail(f"{args.a} and {args.b}: the episode logs cover different samples (e.g. '{only[0]}')")
    out = {"a": args.a, "b": args.b, "names": names, "all": compare(a, b, budgets)}
    for c in CATEGORIES:
        out[c] = compare(a, b, budgets, c)
    A, B = names
    print(f"{A} - {B}, paired over {out['all']['episodes']} episodes (* : the 95 % interval excludes 0)\n")
    header = "| subset | n |"
    rule = "|---|---|"
    for T in budgets:
        header += f" R@{T} {A} | R@{T} {B} | R@{T} diff |"
        rule += "---|---|---|"
    T = budgets[-1]
    header += f" MEL@{T} {A} | MEL@{T} {B} | MEL@{T} diff |"
    rule += "---|---|---|"
    print(header)
    print(rule)
    for subset in ["all"] + CATEGORIES:
        r = out[subset]
        line = f"| {subset} | {r['episodes']} |"
        for t in budgets:
            x = r[f"T{t}"]
            line += f" {x['recall'][0]:.2f} | {x['recall'][1]:.2f} | {cell(*x['recall_difference'])} |"
        x = r[f"T{T}"]
        line += f" {x['mel'][0]:.2f} | {x['mel'][1]:.2f} | {cell(*x['mel_difference'])} |"
        print(line)
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            json.dump(out, f, indent=1)
        import os
        os.replace(args.json + ".tmp", args.json)


if __name__ == "__main__":
    sys.exit(main())
