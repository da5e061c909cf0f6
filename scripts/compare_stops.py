"""Two stops on the same searches, paired (docs/detector.md, "The target track").

    python3 scripts/compare_stops.py SINGLE.jsonl TRACKED.jsonl [--gt GT.jsonl] [--json OUT.json]
                                     [--figure OUT.png --sample SAMPLE_ID]

SINGLE and TRACKED are `aos_eval --episodes` logs of one planner on one split with two stops
(e.g. `--method csasr` and `--method csasr-tracked`): the planner's actions do not depend on
the stop, so up to the earlier stop the two searches are the same. Printed: R@30 of each and
their paired difference (scripts/paired.py's bootstrap), the stops on another object (IoU 0)
and on the target with a poor box (0 < IoU <= 0.25), and the mean IoU at the evaluated step
(MIoU@30) per category with its paired difference. With --gt, the truth's stop (GT-CSASR)
too. With --thresholds 0.25,0.3,... the two logs must be of searches that never stopped
(`aos_eval --stop-threshold 0.999`): each threshold's stop is then simulated on them (the
first step whose confidence exceeds it; the actions do not depend on the stop), for
choosing the threshold on val. --figure draws one search seen from above: the truth's footprint, every single-frame
box of the target and the fused box where the tracked stop stopped, and the IoU of both per
step.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paired import SUCCESS_IOU, describe, difference, load_episodes  # noqa: E402
from results_io import fail  # noqa: E402

T = 30


def mel(record, budget=T):
    """The episode's length at `budget`: its stop step, else the budget (or its last step)."""
    stop = record.get("stop_step")
    return stop if stop is not None and stop <= budget else min(budget, len(record["steps"]))


def evaluated_step(record, budget=T):
    steps = record["steps"]
    last = min(budget, len(steps))
    stop = record.get("stop_step")
    if stop is not None and stop <= budget:
        last = stop
    return steps[last - 1], stop is not None and stop <= budget


def outcome(record, budget=T):
    step, stopped = evaluated_step(record, budget)
    iou = step["iou"] if step.get("box") is not None else 0.0
    return {"iou": iou, "stopped": stopped, "success": step.get("box") is not None and iou > SUCCESS_IOU,
            "wrong_object": stopped and iou == 0.0, "poor_box": stopped and 0.0 < iou <= SUCCESS_IOU}


def bootstrap_mean(d, seed=20261222, resamples=10000):
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(d), size=(resamples, len(d)))
    means = np.sort(d[idx].mean(axis=1))
    return float(d.mean()), float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975))


def summary(logs):
    ids = sorted(next(iter(logs.values())))
    out = {"episodes": len(ids), "methods": {}}
    for name, log in logs.items():
        o = [outcome(log[i]) for i in ids]
        m = {"R": 100.0 * np.mean([x["success"] for x in o]), "MIoU": 100.0 * np.mean([x["iou"] for x in o]),
             "wrong_object_stops": int(sum(x["wrong_object"] for x in o)),
             "poor_box_stops": int(sum(x["poor_box"] for x in o)), "by_category": {}}
        for c in sorted({log[i]["target"] for i in ids}):
            sub = [x for i, x in zip(ids, o) if log[i]["target"] == c]
            m["by_category"][c] = {"episodes": len(sub), "R": 100.0 * np.mean([x["success"] for x in sub]),
                                   "MIoU": 100.0 * np.mean([x["iou"] for x in sub])}
        out["methods"][name] = m
    single, tracked = logs["single"], logs["tracked"]
    value, low, high = difference(tracked, single, T, ("tracked", "single"))
    out["R_difference"] = {"value": value, "low": low, "high": high}
    d = np.array([outcome(tracked[i])["iou"] - outcome(single[i])["iou"] for i in ids]) * 100.0
    v, lo, hi = bootstrap_mean(d)
    out["MIoU_difference"] = {"value": v, "low": lo, "high": hi}
    out["MIoU_difference_by_category"] = {}
    for c in sorted({single[i]["target"] for i in ids}):
        dc = np.array([outcome(tracked[i])["iou"] - outcome(single[i])["iou"] for i in ids if single[i]["target"] == c])
        v, lo, hi = bootstrap_mean(dc * 100.0)
        out["MIoU_difference_by_category"][c] = {"value": v, "low": lo, "high": hi}
    if "gt" in logs:
        value, low, high = difference(logs["gt"], tracked, T, ("gt", "tracked"))
        out["gt_minus_tracked"] = {"value": value, "low": low, "high": high}
        value, low, high = difference(logs["gt"], single, T, ("gt", "single"))
        out["gt_minus_single"] = {"value": value, "low": low, "high": high}
    return out


def print_summary(s):
    n = s["episodes"]
    print(f"{n} episodes, T = {T}")
    print("| stop | R@30 | MIoU@30 | stops on another object (IoU 0) | stops on a poor box |")
    print("|---|---|---|---|---|")
    for name, m in s["methods"].items():
        print(f"| {name} | {m['R']:.2f} | {m['MIoU']:.2f} | {m['wrong_object_stops']} ({100.0 * m['wrong_object_stops'] / n:.2f} %) "
              f"| {m['poor_box_stops']} |")
    r = s["R_difference"]
    print(f"\ntracked - single, R@30: {describe(r['value'], r['low'], r['high'])[0]}")
    r = s["MIoU_difference"]
    print(f"tracked - single, MIoU@30: {describe(r['value'], r['low'], r['high'])[0]}")
    for key in ("gt_minus_tracked", "gt_minus_single"):
        if key in s:
            r = s[key]
            print(f"{key.replace('_', ' ')}, R@30: {describe(r['value'], r['low'], r['high'])[0]}")
    print("\n| category | episodes | R@30 single | R@30 tracked | MIoU@30 single | MIoU@30 tracked | paired MIoU difference |")
    print("|---|---|---|---|---|---|---|")
    single, tracked = s["methods"]["single"]["by_category"], s["methods"]["tracked"]["by_category"]
    for c in single:
        d = s["MIoU_difference_by_category"][c]
        print(f"| {c} | {single[c]['episodes']} | {single[c]['R']:.2f} | {tracked[c]['R']:.2f} | {single[c]['MIoU']:.2f} "
              f"| {tracked[c]['MIoU']:.2f} | {describe(d['value'], d['low'], d['high'])[0]} |")


def footprint(box):
    cx, _, cz = box["center"]
    sx, _, sz = box["size"]
    yaw = box["yaw"]
    # yaw about +y: the box's x axis is (cos yaw, 0, -sin yaw) in (x, z).
    ux, uz = math.cos(yaw), -math.sin(yaw)
    wx, wz = math.sin(yaw), math.cos(yaw)
    corners = [(cx + a * 0.5 * sx * ux + b * 0.5 * sz * wx, cz + a * 0.5 * sx * uz + b * 0.5 * sz * wz)
               for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]
    return [p[0] for p in corners], [p[1] for p in corners]


def draw(single, tracked, sample, out, thresholds=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if sample not in single or sample not in tracked:
        fail(f"--sample {sample}: not in both logs")
    a, b = single[sample], tracked[sample]
    if thresholds:  # never-stopping logs: each stop simulated at its threshold
        a, b = simulated_stop(a, thresholds[0]), simulated_stop(b, thresholds[1])
    fig, (top, curve) = plt.subplots(1, 2, figsize=(11, 4.6))
    x, z = footprint(a["target_box"])
    top.plot(x, z, color="black", lw=2.5, label="truth")
    first = True
    for s in a["steps"]:
        if s.get("box") is None or s["iou"] == 0.0 or (a.get("stop_step") and s["t"] > a["stop_step"]):
            continue
        x, z = footprint(s["box"])
        top.plot(x, z, color="tab:orange", lw=0.8, alpha=0.6,
                 label="single frame (each step to its stop)" if first else None)
        first = False
    step, _ = evaluated_step(b)
    if step.get("box") is not None:
        x, z = footprint(step["box"])
        top.plot(x, z, color="tab:blue", lw=2.0, label=f"fused, at the tracked stop (step {step['t']})")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("z (m)")
    top.set_title(f"{sample} ({a['target']}): footprints seen from above")
    top.legend(fontsize=8, loc="best")
    ts = [s["t"] for s in a["steps"]]
    curve.plot(ts, [s["iou"] for s in a["steps"]], "o-", color="tab:orange", ms=3, label="single-frame box")
    curve.plot([s["t"] for s in b["steps"]], [s["iou"] for s in b["steps"]], "o-", color="tab:blue", ms=3,
               label="tracked (fused) box")
    curve.axhline(SUCCESS_IOU, color="gray", ls=":", label="success IoU 0.25")
    for log, color in ((a, "tab:orange"), (b, "tab:blue")):
        if log.get("stop_step"):
            curve.axvline(log["stop_step"], color=color, ls="--", lw=1)
    curve.set_xlabel("step t")
    curve.set_ylabel("IoU with the truth")
    curve.set_ylim(0, 1)
    curve.set_title("IoU per step (dashed: where each stop stopped)")
    curve.legend(fontsize=8, loc="best")
    fig.tight_layout()
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)


def simulated_stop(record, threshold):
    """A copy of a never-stopping search stopped where `threshold` would have stopped it."""
    for s in record["steps"][:T]:
        if s.get("box") is not None and s["confidence"] > threshold:
            return dict(record, stop_step=s["t"])
    return dict(record, stop_step=None)


def sweep(logs, thresholds):
    ids = sorted(logs["single"])
    print("| threshold | " + " | ".join(f"{name} R@10 | {name} R@30 | {name} MIoU@30 | {name} MEL@30 | "
                                         f"{name} IoU-0 stops" for name in logs) + " |")
    print("|---" * (1 + 5 * len(logs)) + "|")
    rows = []
    for th in thresholds:
        cells, row = [], {"threshold": th}
        for name, log in logs.items():
            for i in ids:
                if log[i].get("stop_step") is not None and log[i]["stop_step"] < min(T, len(log[i]["steps"])):
                    fail(f"--thresholds: {name}'s search of {i} stopped at step {log[i]['stop_step']}: "
                         "the logs must be of searches that never stop (aos_eval --stop-threshold 0.999)")
            stopped = [simulated_stop(log[i], th) for i in ids]
            o = [outcome(x) for x in stopped]
            r, miou, wrong = (100.0 * np.mean([x["success"] for x in o]), 100.0 * np.mean([x["iou"] for x in o]),
                              sum(x["wrong_object"] for x in o))
            r10 = 100.0 * np.mean([outcome(x, 10)["success"] for x in stopped])
            length = float(np.mean([mel(x) for x in stopped]))
            cells += [f"{r10:.2f}", f"{r:.2f}", f"{miou:.2f}", f"{length:.2f}", str(wrong)]
            row[name] = {"R10": r10, "R": r, "MIoU": miou, "MEL": length, "wrong_object_stops": wrong}
        rows.append(row)
        print(f"| {th:g} | " + " | ".join(cells) + " |")
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("single")
    p.add_argument("tracked")
    p.add_argument("--gt")
    p.add_argument("--json")
    p.add_argument("--figure")
    p.add_argument("--sample")
    p.add_argument("--thresholds", help="simulate these stops on never-stopping logs (a sweep; with --figure: "
                                        "SINGLE,TRACKED, the two stops' thresholds)")
    args = p.parse_args()
    logs = {"single": load_episodes(args.single), "tracked": load_episodes(args.tracked)}
    if args.thresholds and args.figure:
        if not args.sample:
            fail("--figure needs --sample SAMPLE_ID")
        draw(logs["single"], logs["tracked"], args.sample, args.figure, [float(v) for v in args.thresholds.split(",")])
        return
    if args.thresholds:
        rows = sweep(logs, [float(v) for v in args.thresholds.split(",")])
        if args.json:
            tmp = args.json + ".tmp"
            with open(tmp, "w") as f:
                f.write(json.dumps(rows, indent=1) + "\n")
            os.replace(tmp, args.json)
        return
    if args.gt:
        logs["gt"] = load_episodes(args.gt)
    s = summary(logs)
    print_summary(s)
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            f.write(json.dumps(s, indent=1) + "\n")
        os.replace(tmp, args.json)
    if args.figure:
        if not args.sample:
            fail("--figure needs --sample SAMPLE_ID")
        draw(logs["single"], logs["tracked"], args.sample, args.figure)


if __name__ == "__main__":
    main()
