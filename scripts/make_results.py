#!/usr/bin/python3
"""Writes docs/results.md: the paper's Tables 1-4 with our rows beside the paper's.

    scripts/make_results.py --reports DIR --episodes LOGS --methods METHODS.json --out docs/results.md
        [--paper docs/paper_tables.json] [--timings TIMINGS.json] [--command TEXT]
        [--commit HASH] [--figures-dir docs/figures] [--benchmark-note TEXT] [--world 1|2] [--claims-json FILE]

DIR holds one `aos_eval --out` report per method, DIR/<method>.json, all of one split, and
LOGS its episode log, LOGS/<method>.jsonl (`aos_eval --episodes`: the paired differences
between rows, scripts/paired.py); METHODS.json is `aos_eval --list-methods --json`.
Everything in the tables comes from those reports and logs; the timings (a JSON list of [stage, seconds]) go in the last section only,
so that two runs give the same file apart from that section. Written atomically.
"""
import argparse
import json
import os
import re
import tempfile

import claims
import paired
from results_io import fail, load_json

# Which of our methods fills which row of the paper's tables; a row whose method is not
# (yet) an aos_eval method, or whose model is not shipped, says so.
TABLE1 = [("nd", "ND"), ("ra", "RA"), ("csasr", "CSASR")]
TABLE2 = [("ra", "RA"), ("nav", "Nav"), ("dqn", "DQN"), ("td-rl", "TD-RL"), ("td-rl-features", "TD-RL (features)"), ("dnn-rl", "DNN-RL"), ("cmp", "CMP"),
          ("csasr", "CSASR")]
TABLE2_BEYOND = [("nd", "ND"), ("frontier", "frontier exploration"), ("bc", "BC + DAgger (CSASR's pretraining)"),
                 ("csasr-cnn", "CSASR with the CNN encoder (64 x 64 RGB)"),
                 ("csasr-a2c-only", "CSASR without imitation (A2C only: the expert's share)"),
                 ("oracle", "oracle policy (reads ground truth)")]
TABLE3 = [("asr", "ASR"), ("lambda-1e-4", "CSASR lambda=1e-4"), ("csasr", "CSASR lambda=1e-3"),
          ("lambda-1e-2", "CSASR lambda=1e-2"), ("lambda-1e-1", "CSASR lambda=1e-1")]
TABLE4 = [("nc-csasr", "NC-CSASR"), ("csasr", "CSASR"), ("csasr-tracked", "CSASR (tracked stop)"),
          ("gt-csasr", "GT-CSASR")]
CATEGORIES = ["Box", "Newspaper", "GarbageCan", "WateringCan", "HousePlant", "Statue"]




class Reports:
    def __init__(self, folder, logs_folder, methods):
        self.methods = {m["name"]: m for m in methods}
        self.reports = {}
        self.logs_folder, self.logs = logs_folder, {}
        for name in self.methods:
            path = os.path.join(folder, name + ".json")
            if os.path.exists(path):
                self.reports[name] = load_json(path, "aos_eval report")
                if "diagnostic" in self.reports[name]:  # aos_eval --allow-detector-mismatch
                    fail(f"{path}: a diagnostic run, not a result ({self.reports[name]['diagnostic']})")
        splits = {r["split"] for r in self.reports.values()}
        if len(splits) != 1:
            fail(f"{folder}: expected the reports of one split, found {sorted(splits) or 'none'}")
        self.split = splits.pop()
        episodes = {r["episodes"] for r in self.reports.values()}
        if len(episodes) != 1:
            fail(f"{folder}: the reports cover different episode counts {sorted(episodes)}")
        self.episodes = episodes.pop()

    def get(self, name):
        return self.reports.get(name)

    def missing(self, name):
        """Why a row has no report: not a method yet, or its model is not shipped."""
        m = self.methods.get(name)
        if m is None:
            return "not re-implemented yet"
        if not m["model_present"]:
            return f"model not shipped ({m['planner_model']})"
        return "not evaluated"

    def cell(self, name, T, subset, field):
        return self.reports[name]["metrics"][str(T)][subset][field]

    def difference(self, a, b, T):
        """`a` minus `b` at R@T over the same episodes: '+x.xx [lo, hi]' and whether 0 is outside."""
        return paired.describe(*paired.difference(self.episode_log(a), self.episode_log(b), T, names=(a, b)))

    def episode_log(self, name):
        if name not in self.logs:
            self.logs[name] = paired.load_episodes(os.path.join(self.logs_folder, name + ".jsonl"))
        return self.logs[name]


def fmt(v):
    return f"{v:.2f}"


def fmt_r(report_cell):
    lo, hi = report_cell["R_ci"]
    return f"{report_cell['R']:.2f} [{lo:.2f}, {hi:.2f}]"


def paper_row(paper, table, row):
    return paper[table]["rows"].get(row)


def method_rows(out, reports, paper, table, rows, cells_of, columns, source="ours"):
    """Per (method, paper row): our row (its cells, or why there is none), then the paper's
    row of `table` when it has one."""
    for name, row in rows:
        r = reports.get(name)
        if r:
            out.append(f"| {row} | {source} (`{name}`) | " + " | ".join(cells_of(r)) + " |")
        else:
            out.append(f"| {row} | {source} (`{name}`) | {reports.missing(name)}" + " |" * columns)
        p = paper_row(paper, table, row) if table else None
        if p:
            out.append("| | paper | " + " | ".join(fmt(v) for v in p) + " |")


def table1(out, reports, paper):
    out.append("## Table 1: R and MIoU per difficulty at T = 30\n")
    out.append("| method | source | easy R | easy MIoU | moderate R | moderate MIoU | hard R | hard MIoU |")
    out.append("|---|---|---|---|---|---|---|---|")

    def cells(r):
        cells = []
        for d in ("easy", "moderate", "hard"):
            c = r["metrics"]["30"][d]
            cells += [fmt_r(c), fmt(c["MIoU"])]
        return cells

    method_rows(out, reports, paper, "table1", TABLE1, cells, 6)
    out.append("")


def budget_cells(r):
    cells = []
    for T in (10, 20, 30):
        c = r["metrics"][str(T)]["all"]
        cells += [fmt_r(c), fmt(c["MIoU"]), fmt(c["MEL"])]
    return cells


def budget_table(out, reports, paper, table, rows, ours_only=()):
    out.append("| method | source | R@10 | MIoU@10 | MEL@10 | R@20 | MIoU@20 | MEL@20 | R@30 | MIoU@30 | MEL@30 |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|")
    method_rows(out, reports, paper, table, rows, budget_cells, 9)
    method_rows(out, reports, paper, None, ours_only, budget_cells, 9, source="ours only")
    out.append("")


PAIRED = ("[a, b] after a difference is its 95 % interval, paired over the same episodes (a bootstrap over "
          "episodes, scripts/paired.py): a difference is significant when its interval excludes 0.")


def table2_note(out, reports):
    """CSASR against each competitor that has a report, at T = 10 and 30 (docs/baselines.md)."""
    csasr = reports.get("csasr")
    rivals = [(name, row) for name, row in TABLE2 + TABLE2_BEYOND
              if name not in ("csasr", "nd", "bc", "oracle") and reports.get(name)]
    if not csasr or not rivals:
        return
    parts, level = [], []
    for name, row in rivals:
        gaps = []
        for T in (10, 30):
            text, significant = reports.difference("csasr", name, T)
            gaps.append(f"{text} at R@{T}")
            if T == 30 and not significant:
                level.append(row)
        parts.append(f"{row}: " + ", ".join(gaps))
    text = (f"CSASR minus each competitor, same detector, stop and episodes. {PAIRED} " + "; ".join(parts) + ". ")
    text += ("At R@30 CSASR is significantly ahead of or behind every competitor." if not level else
             "At R@30 no significant difference from: " + ", ".join(level) + ".")
    missing = [row for name, row in TABLE2 if not reports.get(name)]
    if missing:
        text += " Not measured (no shipped model): " + ", ".join(missing) + "."
    out.append(text + " What each keeps of its paper: docs/baselines.md.\n")


def table3_note(out, reports):
    csasr = reports.get("csasr")
    rows = [(name, row) for name, row in TABLE3 if name != "csasr" and reports.get(name)]
    if not csasr or not rows:
        out.append("The sweep is not complete: the rows without a report above have no shipped model yet.\n")
        return
    diffs = [(row,) + reports.difference(name, "csasr", 30) for name, row in rows]
    level = [f"{row} ({text})" for row, text, significant in diffs if not significant]
    apart = [f"{row} ({text})" for row, text, significant in diffs if significant]
    c = csasr["metrics"]["30"]["all"]
    text = (f"Each row minus CSASR (lambda = 1e-3: R@30 {fmt_r(c)}) at R@30, measured on this split with the same "
            f"pretraining, budget and seed. {PAIRED} ")
    if level:
        text += "No significant difference, so lambda makes no measurable difference between these: " + ", ".join(level) + ". "
    if apart:
        text += "Significant: " + ", ".join(apart) + ". "
    missing = [row for name, row in TABLE3 if not reports.get(name)]
    if missing:
        text += "Not measured (no shipped model): " + ", ".join(missing) + "."
    out.append(text.strip() + "\n")
    if reports.get("lambda-1e-1"):
        lambda_1e1_note(out, reports)


def config_number(path, key):
    """The number after `key:` in a shipped YAML config (the planner configs' reward and a2c keys are unique)."""
    with open(path) as f:
        for line in f:
            m = re.match(rf"\s*{key}:\s*([0-9.eE+-]+)", line)
            if m:
                return float(m.group(1))
    fail(f"{path}: no '{key}:'")


def lambda_1e1_note(out, reports):
    """Why lambda = 1e-1 need not fall here as in the paper: how much step cost an episode can hold."""
    diff, low, high = paired.difference(reports.episode_log("csasr"), reports.episode_log("lambda-1e-1"), 30,
                                        names=("csasr", "lambda-1e-1"))
    if low > 0:
        return  # 1e-1 falls significantly, as in the paper
    config = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs", "lambda",
                          "planner_lambda_1e-1.yaml")
    steps, gamma = int(config_number(config, "timeout_at")), config_number(config, "gamma")
    ours = 0.1 * (1 - gamma ** steps) / (1 - gamma)
    paper = 0.1 * (1 - 0.99 ** 100) / (1 - 0.99)
    out.append(
        f"Where the ordering differs from the paper's: the paper's lambda = 1e-1 falls by 14.86 points at R@30 "
        f"below lambda = 1e-3; here CSASR minus lambda = 1e-1 is {diff:+.2f} [{low:+.2f}, {high:+.2f}]. What "
        f"differs from the paper's setting (design facts, not a measured cause): an episode here ends after "
        f"{steps} actions with gamma {gamma:g} (`reward.timeout_at`, `a2c.gamma` in "
        f"configs/lambda/planner_lambda_1e-1.yaml), so at lambda = 1e-1 the discounted step cost of a whole "
        f"episode is at most {ours:.2f}, less than a success earns once its IoU is above {(ours - 0.5) / 2:.2f} "
        f"(R_a = IoU / 0.5 + 0.5, at most 2.50); the paper's T_max = 100 and gamma 0.99 allow {paper:.2f}, more "
        f"than the largest success reward, so there a long search can cost more than finding the target earns. "
        f"Only a lambda = 1e-1 run with the paper's timeout and gamma would measure that part.\n")


def table4(out, reports, paper):
    out.append("## Table 4: the stop, at T = 30\n")
    out.append("| method | source | R@30 | MIoU@30 | MEL@30 | stop error rate |")
    out.append("|---|---|---|---|---|---|")
    def cells(r):
        c = r["metrics"]["30"]["all"]
        return [fmt_r(c), fmt(c["MIoU"]), fmt(c["MEL"]), fmt(c["stop_error_rate"])]

    method_rows(out, reports, paper, "table4", TABLE4, cells, 4)
    out.append("")
    nc, csasr, gt = reports.get("nc-csasr"), reports.get("csasr"), reports.get("gt-csasr")
    if nc and csasr:
        a, b = nc["metrics"]["30"]["all"], csasr["metrics"]["30"]["all"]
        gap, significant = reports.difference("nc-csasr", "csasr", 30)
        order = (f"the paired difference {gap}, " +
                 ("significant" if significant else "not significant"))
        out.append(
            f"Where the ordering differs from the paper's: the paper's NC-CSASR (a Stop action learned by A2C "
            f"alone) fails almost always (R@30 7.27 % against CSASR's 65.65 %, stop error 46.41 %). Ours reaches "
            f"R@30 {fmt(a['R'])} % against CSASR's {fmt(b['R'])} % ({order}), with a stop error of "
            f"{fmt(a['stop_error_rate'])} % against {fmt(b['stop_error_rate'])} %: far from the paper's "
            f"collapse. What differs from the paper's setting (design facts, not a measured "
            f"cause): ours starts from CSASR's imitation pretraining (the Stop row added to it), its Stop is "
            f"rewarded by the box's IoU where it stops (`reward.wrong_stop`, docs/planner.md), and the "
            f"controller's predicted IoU is one of the planner's inputs, so the policy sees what the controller "
            f"would decide. The paper says nothing of pretraining for NC-CSASR; an NC-CSASR run without it "
            f"(A2C from scratch) is what would measure that part, and it has not been run on this detector.")
        if gt:
            g = gt["metrics"]["30"]["all"]
            out.append("")
            out.append(f"GT-CSASR (the same planner with the truth's stop) bounds what a better controller could "
                       f"add: R@30 {fmt(g['R'])} % against {fmt(b['R'])} %, so the learned stop costs "
                       f"{fmt(g['R'] - b['R'])} points here (the paper: 3.11).")
            tracked = reports.get("csasr-tracked")
            if tracked:
                t = tracked["metrics"]["30"]["all"]
                gap, significant = reports.difference("csasr-tracked", "csasr", 30)
                out.append("")
                out.append(f"The tracked stop (the target tracked and fused across views, docs/detector.md) on the "
                           f"same planner: R@30 {fmt(t['R'])} %, MIoU@30 {fmt(t['MIoU'])}, against the single-frame "
                           f"stop's {fmt(b['R'])} % and {fmt(b['MIoU'])} (paired: {gap}, " +
                           ("significant" if significant else "not significant") +
                           f"); the truth's stop is {fmt(g['R'] - t['R'])} points above it.")
        out.append("")


def per_category(out, reports):
    rows = [(name, reports.get(name)) for name in ("csasr", "oracle", "ra") if reports.get(name)]
    if not rows:
        return
    out.append("## Per target category, R@30\n")
    out.append("| method | " + " | ".join(CATEGORIES) + " |")
    out.append("|---|" + "---|" * len(CATEGORIES))
    for name, r in rows:
        at = r["metrics"]["30"]
        out.append(f"| `{name}` | " + " | ".join(fmt(at[c]["R"]) if c in at else "-" for c in CATEGORIES) + " |")
    if reports.get("csasr") and reports.get("oracle"):
        a, o = reports.get("csasr")["metrics"]["30"], reports.get("oracle")["metrics"]["30"]
        out.append("| `csasr` / `oracle` | " + " | ".join(
            f"{a[c]['R'] / o[c]['R']:.2f}" if c in a and c in o and o[c]["R"] > 0 else "-" for c in CATEGORIES) + " |")
    out.append("")


def figures(out, figures_dir, results_dir):
    rel = os.path.relpath(figures_dir, results_dir)
    listed = [
        ("searches.png", "Figure 7: searches of CSASR on the split (key frames with the predicted box, the map)"),
        ("controller_iou.png", "Figure 6: the controller's predicted IoU against the true IoU over one search"),
        ("recall_vs_T.png", "R@T against the budget T for every method, with 95 % intervals"),
        ("lambda_sweep.png", "Table 3 as a plot: R@30 and MEL@30 against lambda"),
        ("learning_curves.png", "learning curves of the shipped planners' A2C runs"),
        ("detector_range.png", "the detector's recall against the distance to the target (val views)"),
        ("calibration.png", "the stop controller's predicted IoU against the true IoU (val, oracle final views)"),
    ]
    out.append("## Figures\n")
    for name, what in listed:
        if os.path.exists(os.path.join(figures_dir, name)):
            out.append(f"{what[0].upper() + what[1:]} (`{rel}/{name}`):\n")
            out.append(f"![{what}]({rel}/{name})\n")
    search = os.path.join(figures_dir, "search", "figures.json")
    if os.path.exists(search):
        index = load_json(search, "figures index")
        out.append("Every search drawn: " + ", ".join(
            f"[{e['sample_id']}]({rel}/search/{e['png']}) ({e['target']}, {'success' if e['success'] else 'failure'})"
            for e in index["episodes"]))
    out.append("")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reports", required=True)
    parser.add_argument("--episodes", required=True)
    parser.add_argument("--methods", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--paper", default=os.path.join(os.path.dirname(__file__), "..", "docs", "paper_tables.json"))
    parser.add_argument("--timings")
    parser.add_argument("--command", default="scripts/reproduce")
    parser.add_argument("--commit", default="unknown")
    parser.add_argument("--figures-dir")
    parser.add_argument("--benchmark-note", default="")
    parser.add_argument("--world", type=int, choices=(1, 2), default=1, help="the benchmark's world (the title)")
    parser.add_argument("--claims-json", help="also write the claims table's lines as JSON (scripts/claims.py)")
    args = parser.parse_args()

    methods = load_json(args.methods, "method list (aos_eval --list-methods --json)")
    paper = load_json(args.paper, "paper table file")
    reports = Reports(args.reports, args.episodes, methods)
    other = "docs/results.md" if args.world == 1 else "docs/results_world1.md"
    out = [f"# Results on world {args.world}: the paper's tables on the AOS benchmark", "",
           f"(World {3 - args.world}'s: {other}; the worlds: docs/benchmark.md, \"World 2\".)", ""]
    out.append(
        f"Generated by `{args.command}` at commit `{args.commit}`: the {reports.split} split, {reports.episodes} "
        f"episodes per row, the shipped models (`aos_eval --method NAME`, docs/benchmark.md \"Methods by name\"). "
        f"{args.benchmark_note}".strip())
    out.append("")
    out.append(
        "R, MIoU and SPL in %, MEL in steps; [a, b] is the 95 % bootstrap interval of R. Our benchmark is the "
        "procedural one of docs/benchmark.md, not the paper's AI2-THOR scenes, and our detector is stronger than "
        "the paper's from random views, so the paper's figures stand beside ours for the layout and the ordering, "
        "not as targets. Every learned row uses the learned detector and stop controller (`models/detector.json`); "
        "rows marked as reading ground truth are diagnostics.")
    out.append("")
    verdicts = claims.evaluate(reports, paper)
    out += claims.markdown(verdicts, reports.episodes, reports.split)
    if args.claims_json:
        write_atomically(args.claims_json, json.dumps(verdicts, indent=1) + "\n")
    table1(out, reports, paper)
    out.append("## Table 2: R, MIoU and MEL at T = 10, 20, 30\n")
    budget_table(out, reports, paper, "table2", TABLE2, TABLE2_BEYOND)
    table2_note(out, reports)
    out.append("## Table 3: the step cost weight lambda\n")
    budget_table(out, reports, paper, "table3", TABLE3)
    table3_note(out, reports)
    table4(out, reports, paper)
    per_category(out, reports)
    if args.figures_dir:
        figures(out, args.figures_dir, os.path.dirname(os.path.abspath(args.out)))
    if args.timings:
        timings = load_json(args.timings, "timings file")
        out.append("## How long each stage took (wall time of the run that did it)\n")
        out.append("| stage | seconds |")
        out.append("|---|---|")
        for stage, seconds in timings:
            out.append(f"| {stage} | {seconds:.0f} |")
        out.append("")

    write_atomically(args.out, "\n".join(out))


def write_atomically(path, text):
    fd, tmp = tempfile.mkstemp(suffix=".tmp", dir=os.path.dirname(os.path.abspath(path)))
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


if __name__ == "__main__":
    main()
