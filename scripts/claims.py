"""The paper's claims, one line each, with the paper's figures, ours with the paired 95 %
interval, and a verdict computed from that interval, never typed (docs/results.md, "The
paper's claims"; scripts/make_results.py writes the table at the top of each results file).

Every line compares two methods over the same episodes (scripts/paired.py):
  - "higher" (a beats b in R): reproduced when the interval of a - b is above 0, not
    reproduced when it is below 0 (a significant difference the other way), inconclusive
    when it spans 0;
  - "lower" (a beats b in MEL, fewer steps): the same with the signs turned;
  - "close" (a is close to b): reproduced when the interval lies within +-CLOSE_MARGIN
    points, not reproduced when it lies wholly outside, inconclusive otherwise.
A line whose method has no report says why (its model is not shipped, ...).
"""
from dataclasses import dataclass

import paired

CLOSE_MARGIN = 5.0  # R points: "small" for GT-CSASR - CSASR (the paper's gap is 3.11)

REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NOT_MEASURED = "reproduced", "not reproduced", "inconclusive", "not measured"


@dataclass(frozen=True)
class Line:
    claim: str
    a: str          # our method names (aos_eval --method)
    b: str
    metric: str     # "R" or "MEL"
    T: int
    subset: str     # "all" or a difficulty
    direction: str  # "higher", "lower" or "close"
    paper: tuple    # (table, row of a, row of b, column) in docs/paper_tables.json


DIFFICULTIES = ("easy", "moderate", "hard")
COMPETITORS = (("nav", "Nav"), ("dqn", "DQN"), ("td-rl", "TD-RL"), ("dnn-rl", "DNN-RL"), ("cmp", "CMP"))
LAMBDAS = (("lambda-1e-4", "CSASR lambda=1e-4"), ("lambda-1e-2", "CSASR lambda=1e-2"),
           ("lambda-1e-1", "CSASR lambda=1e-1"))


def lines():
    out = []
    claim = "Active search beats the detector alone (ND < RA < CSASR)"
    for d in DIFFICULTIES:
        out.append(Line(claim, "ra", "nd", "R", 30, d, "higher", ("table1", "RA", "ND", f"{d} R")))
        out.append(Line(claim, "csasr", "ra", "R", 30, d, "higher", ("table1", "CSASR", "RA", f"{d} R")))
    claim = "CSASR beats each competitor at R@10, R@20, R@30 and in MEL"
    for name, row in COMPETITORS:
        for T in (10, 20, 30):
            out.append(Line(claim, "csasr", name, "R", T, "all", "higher", ("table2", "CSASR", row, f"R@{T}")))
        out.append(Line(claim, "csasr", name, "MEL", 30, "all", "lower", ("table2", "CSASR", row, "MEL@30")))
    claim = "The cost-sensitive reward helps (ASR < CSASR)"
    out.append(Line(claim, "csasr", "asr", "R", 30, "all", "higher", ("table3", "CSASR lambda=1e-3", "ASR", "R@30")))
    claim = "lambda = 1e-3 is best, and 1e-1 falls clearly"
    for name, row in LAMBDAS:
        out.append(Line(claim, "csasr", name, "R", 30, "all", "higher", ("table3", "CSASR lambda=1e-3", row, "R@30")))
    for name, row in LAMBDAS[:2]:
        out.append(Line(claim, name, "lambda-1e-1", "R", 30, "all", "higher", ("table3", row, "CSASR lambda=1e-1", "R@30")))
    claim = "A learned stop beats a Stop action (NC-CSASR < CSASR)"
    out.append(Line(claim, "csasr", "nc-csasr", "R", 30, "all", "higher", ("table4", "CSASR", "NC-CSASR", "R@30")))
    claim = "The learned stop is close to the truth's (GT-CSASR - CSASR is small)"
    out.append(Line(claim, "gt-csasr", "csasr", "R", 30, "all", "close", ("table4", "GT-CSASR", "CSASR", "R@30")))
    return out


def verdict(direction, low, high):
    if direction == "close":
        if -CLOSE_MARGIN < low and high < CLOSE_MARGIN:
            return REPRODUCED
        return NOT_REPRODUCED if low >= CLOSE_MARGIN or high <= -CLOSE_MARGIN else INCONCLUSIVE
    sign = 1.0 if direction == "higher" else -1.0
    lo, hi = sorted((sign * low, sign * high))
    if lo > 0:
        return REPRODUCED
    return NOT_REPRODUCED if hi < 0 else INCONCLUSIVE


def paper_figures(paper, line):
    table, row_a, row_b, column = line.paper
    t = paper[table]
    if column not in t["columns"]:
        raise KeyError(f"{table} has no column '{column}'")
    k = t["columns"].index(column)
    va, vb = t["rows"][row_a][k], t["rows"][row_b][k]
    return va, vb


def subset_of(log, subset):
    return log if subset == "all" else {k: v for k, v in log.items() if v.get("difficulty") == subset}


def ours(reports, line):
    """(a's value, b's value, a - b, low, high) over the line's episodes."""
    la = subset_of(reports.episode_log(line.a), line.subset)
    lb = subset_of(reports.episode_log(line.b), line.subset)
    names = (line.a, line.b)
    if line.metric == "R":
        value, low, high = paired.difference(la, lb, line.T, names=names)
        va = 100.0 * sum(paired.success(e, line.T) for e in la.values()) / len(la)
    else:
        ids = paired.paired_ids(la, lb, names)
        d = [paired.episode_length(la[i], line.T) - paired.episode_length(lb[i], line.T) for i in ids]
        value, low, high = paired.mean_difference(d)
        va = sum(paired.episode_length(e, line.T) for e in la.values()) / len(la)
    return va, va - value, value, low, high


def evaluate(reports, paper):
    """Every line as a dict: the comparison, the paper's figures, ours and the verdict."""
    results = []
    for line in lines():
        pa, pb = paper_figures(paper, line)
        entry = {"claim": line.claim, "a": line.a, "b": line.b, "metric": f"{line.metric}@{line.T}",
                 "subset": line.subset, "direction": line.direction, "paper": [pa, pb, pa - pb]}
        missing = [n for n in (line.a, line.b) if reports.get(n) is None]
        if missing:
            entry["verdict"] = NOT_MEASURED
            entry["why"] = "; ".join(f"{n}: {reports.missing(n)}" for n in missing)
        elif not subset_of(reports.episode_log(line.a), line.subset):
            entry["verdict"] = NOT_MEASURED
            entry["why"] = f"no {line.subset} episodes"
        else:
            va, vb, value, low, high = ours(reports, line)
            entry["ours"] = [va, vb, value, low, high]
            entry["verdict"] = verdict(line.direction, low, high)
        results.append(entry)
    return results


def markdown(results, episodes, split):
    counts = {v: sum(r["verdict"] == v for r in results) for v in (REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NOT_MEASURED)}
    out = ["## The paper's claims\n"]
    out.append(
        f"{len(results)} lines: **{counts[REPRODUCED]} reproduced, {counts[NOT_REPRODUCED]} not reproduced, "
        f"{counts[INCONCLUSIVE]} inconclusive**" + (f", {counts[NOT_MEASURED]} not measured" if counts[NOT_MEASURED] else "")
        + f". Each line compares two rows over the same {episodes} {split} episodes (or one difficulty's): "
        "\"ours\" is the first minus the second with its paired 95 % bootstrap interval (scripts/paired.py), and the "
        "verdict is computed from that interval (scripts/claims.py): reproduced when it lies on the claimed side "
        "of 0, not reproduced when it lies wholly on the other side, inconclusive when it spans 0. For \"close\", "
        f"reproduced when it lies within +-{CLOSE_MARGIN:g} points. R in %, MEL in steps (fewer is better).\n")
    out.append("| claim | comparison | paper | ours: difference [95 %] (the two rows) | verdict |")
    out.append("|---|---|---|---|---|")
    last = None
    for r in results:
        claim = r["claim"] if r["claim"] != last else ""
        last = r["claim"]
        where = "" if r["subset"] == "all" else f", {r['subset']}"
        op = {"higher": ">", "lower": "<", "close": "~"}[r["direction"]]
        comparison = f"`{r['a']}` {op} `{r['b']}`, {r['metric']}{where}"
        pa, pb, pd = r["paper"]
        paper_cell = f"{pd:+.2f} ({pa:.2f} vs {pb:.2f})"
        if "ours" in r:
            va, vb, value, low, high = r["ours"]
            ours_cell = f"{value:+.2f} [{low:+.2f}, {high:+.2f}] ({va:.2f} vs {vb:.2f})"
            verdict_cell = f"**{r['verdict']}**" if r["verdict"] != INCONCLUSIVE else r["verdict"]
        else:
            ours_cell, verdict_cell = r["why"], NOT_MEASURED
        out.append(f"| {claim} | {comparison} | {paper_cell} | {ours_cell} | {verdict_cell} |")
    out.append("")
    return out
