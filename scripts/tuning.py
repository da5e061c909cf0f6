#!/usr/bin/env python3
"""Print the val numbers behind every tuning choice of the competitors' protocol.

Reads docs/results/tuning/choices.json: for each method the settings tried on val (at most
four, docs/baselines.md "The protocol"), each with the aos_eval val report it gave, the
rule that chooses among them, and the setting shipped. Prints one table per method (R@10,
R@20, R@30 with its 95 % interval, MEL@30) and checks that the shipped setting is the one
the rule picks. Exit 1 when a report is missing, a method tried more than four settings,
or the shipped setting is not the rule's choice.

    python3 scripts/tuning.py [--choices docs/results/tuning/choices.json]
"""
import argparse
import json
import os
import sys

MAX_SETTINGS = 4


def metric(report, t, key):
    return report["metrics"][str(t)]["all"][key]


def rule_key(report, rule):
    # "largest val R@30, then R@10": the tuple sorts by the first, then the second.
    if rule == "largest R@30, then R@10":
        return (metric(report, 30, "R"), metric(report, 10, "R"))
    if rule == "largest R@10, then R@30":
        return (metric(report, 10, "R"), metric(report, 30, "R"))
    raise SystemExit(f"tuning: unknown rule '{rule}'")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--choices", default="docs/results/tuning/choices.json")
    args = parser.parse_args()
    with open(args.choices) as f:
        choices = json.load(f)
    base = os.path.dirname(args.choices)
    failed = False
    for method, entry in choices.items():
        settings = entry["settings"]
        print(f"## {method}: {entry['what']}")
        print(f"rule: {entry['rule']}; shipped: {entry['shipped']}")
        print()
        if len(settings) > MAX_SETTINGS:
            print(f"tuning: {method}: {len(settings)} settings tried, the protocol allows {MAX_SETTINGS}", file=sys.stderr)
            failed = True
        print("| setting | val R@10 | R@20 | R@30 [95 %] | MEL@30 | episodes |")
        print("|---|---|---|---|---|---|")
        reports = {}
        for s in settings:
            path = os.path.join(base, s["report"])
            if not os.path.exists(path):
                print(f"tuning: {method}: {path}: missing report", file=sys.stderr)
                failed = True
                continue
            with open(path) as f:
                r = json.load(f)
            if r.get("split") != "val":
                print(f"tuning: {method}: {path}: split '{r.get('split')}', not val", file=sys.stderr)
                failed = True
            reports[s["name"]] = r
            lo, hi = metric(r, 30, "R_ci")
            print(f"| {s['name']} | {metric(r, 10, 'R'):.2f} | {metric(r, 20, 'R'):.2f} | "
                  f"{metric(r, 30, 'R'):.2f} [{lo:.2f}, {hi:.2f}] | {metric(r, 30, 'MEL'):.2f} | {r['episodes']} |")
        print()
        if reports:
            best = max(reports, key=lambda n: rule_key(reports[n], entry["rule"]))
            verdict = "the rule's choice" if best == entry["shipped"] else f"NOT the rule's choice ({best} is)"
            print(f"chosen by the rule: {best}; shipped: {entry['shipped']}: {verdict}")
            print()
            if best != entry["shipped"]:
                failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
