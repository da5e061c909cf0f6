#!/usr/bin/python3
"""Draws the figures of docs/results.md with matplotlib from what the tools wrote.

    scripts/plot_results.py --reports DIR --methods METHODS.json --out-dir docs/figures
        [--episodes LOG.jsonl --searches DIR/figures.json] [--curves LABEL=CSV ...]
        [--detector-report REPORT.json]

- recall_vs_T.png: R@T against T for every method with a report in DIR (DIR/<method>.json,
  `aos_eval --T 5,10,...,30 --out`), 95 % interval bands; two panels, CSASR's rows and the
  competitors', with RA, CSASR and the oracle policy in both.
- lambda_sweep.png: R@30 (with its interval) and MEL@30 against lambda (ASR at lambda 0).
- learning_curves.png: val R@30 on the training's validation subset and the training
  success rate against env steps, one line per --curves CSV (aos_train_planner's).
- controller_iou.png (the paper's Figure 6): for the episode of --searches with the most
  steps that have a detection, the controller's predicted IoU and the true IoU of the detection at every step of the
  episode log, the 0.25 threshold and the stop.
- searches.png: the first searches of --searches (the PNGs aos_eval --figures drew) stacked.
- calibration.png: with --detector-report (aos_fit_detector --evaluate --report), the stop
  controller's predicted IoU against the true IoU of each view's detection.
Every file is written atomically; PNG metadata carries no date, so equal inputs give equal
bytes with the same matplotlib.
"""
import argparse
import csv
import json
import os
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from results_io import fail, load_json  # noqa: E402

LAMBDAS = [("asr", 0.0), ("lambda-1e-4", 1e-4), ("csasr", 1e-3), ("lambda-1e-2", 1e-2), ("lambda-1e-1", 1e-1)]
STYLE = {"csasr": ("black", "-", 2.5), "oracle": ("tab:green", "--", 1.5), "ra": ("tab:red", "-", 1.5),
         "nd": ("tab:gray", ":", 1.5), "gt-csasr": ("tab:green", ":", 1.5), "nc-csasr": ("tab:blue", "-", 1.5),
         "asr": ("tab:orange", "-", 1.5), "bc": ("tab:brown", "-.", 1.5),
         # The competitors (docs/baselines.md): dashed, colours no row of ours uses.
         "frontier": ("tab:purple", "--", 1.5), "nav": ("tab:cyan", "--", 1.5), "dnn-rl": ("tab:olive", "--", 1.5),
         "dqn": ("tab:pink", "--", 1.5), "td-rl": ("gold", "--", 1.5), "td-rl-features": ("goldenrod", ":", 1.5), "cmp": ("navy", "--", 1.5)}
# The lambda sweep's rows: thin, shades of grey-blue, so that the competitors stand out.
for _name, _colour in (("lambda-1e-4", "#9ecae1"), ("lambda-1e-2", "#6baed6"), ("lambda-1e-1", "#3182bd")):
    STYLE[_name] = (_colour, "-", 1.0)


def save(fig, path):
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=100, metadata={"Software": None})
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    plt.close(fig)


# The rows drawn in both panels of recall_vs_T.png, as references for the others.
REFERENCES = ("ra", "csasr", "oracle")
# The paper's competitors and ours (docs/baselines.md); a new one counts here too when its
# config lives in configs/baselines/.
COMPETITORS = ("frontier", "nav", "td-rl", "td-rl-features", "dnn-rl", "dqn", "cmp")


def is_competitor(method):
    return method["name"] in COMPETITORS or (method.get("config") or "").startswith("configs/baselines/")


def draw_recall(ax, reports, methods):
    for m in methods:
        r = reports.get(m["name"])
        if not r:
            continue
        budgets = sorted(int(T) for T in r["metrics"])
        if len(budgets) < 2:
            continue
        rs = [r["metrics"][str(T)]["all"]["R"] for T in budgets]
        lo = [r["metrics"][str(T)]["all"]["R_ci"][0] for T in budgets]
        hi = [r["metrics"][str(T)]["all"]["R_ci"][1] for T in budgets]
        colour, line, width = STYLE.get(m["name"], (None, "-", 1.0))
        # CSASR on top of the lines it lies among.
        drawn = ax.plot(budgets, rs, marker="o", markersize=3, color=colour, linestyle=line, linewidth=width,
                        label=f"{m['row']} ({m['name']})", zorder=3 if m["name"] == "csasr" else 2)
        ax.fill_between(budgets, lo, hi, color=drawn[0].get_color(), alpha=0.10, linewidth=0)
    ax.set_xlabel("budget T (steps)")
    ax.set_ylabel("R@T (% of episodes, 95 % interval shaded)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")


def recall_vs_T(reports, methods, path):
    """Two panels: the paper's own rows (ours) and the competitors, RA, CSASR and the oracle
    policy in both, so that neither panel carries more than a dozen lines."""
    ours = [m for m in methods if not is_competitor(m)]
    competitors = [m for m in methods if is_competitor(m)]
    panels = []
    if any(m["name"] in reports for m in ours):
        panels.append(("CSASR, its variants and the references", ours))
    # Without a competitor's report the second panel would only repeat the references.
    if any(m["name"] in reports for m in competitors):
        references = [m for m in methods if m["name"] in REFERENCES]
        panels.append(("the competitors beside RA, CSASR and the oracle policy", references + competitors))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 5.2), squeeze=False)
    for ax, (title, rows) in zip(axes[0], panels):
        draw_recall(ax, reports, rows)
        ax.set_title(title, fontsize=10)
    first = next(iter(reports.values()))
    fig.suptitle(f"R@T against the budget, {first['split']} split ({first['episodes']} episodes)")
    fig.tight_layout()
    save(fig, path)


def lambda_sweep(reports, path):
    rows = [(name, lam, reports[name]) for name, lam in LAMBDAS if name in reports]
    if len(rows) < 2:
        return False
    # lambda 0 cannot sit on a log axis: it is drawn one decade left of the smallest lambda.
    xs = [lam if lam > 0 else 1e-5 for _, lam, _ in rows]
    labels = ["0 (ASR)" if lam == 0 else f"{lam:g}" for _, lam, _ in rows]
    c30 = [r["metrics"]["30"]["all"] for _, _, r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.6))
    ax.errorbar(xs, [c["R"] for c in c30], yerr=[[c["R"] - c["R_ci"][0] for c in c30],
                                                 [c["R_ci"][1] - c["R"] for c in c30]],
                marker="o", color="black", capsize=4, label="R@30 (95 % interval)")
    ax.set_xscale("log")
    ax.set_xticks(xs, labels)
    ax.minorticks_off()
    ax.set_xlabel("step cost weight lambda")
    ax.set_ylabel("R@30 (%)")
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(xs, [c["MEL"] for c in c30], marker="s", color="tab:blue", linestyle="--", label="MEL@30")
    twin.set_ylabel("MEL@30 (steps)", color="tab:blue")
    lines = ax.get_legend_handles_labels(), twin.get_legend_handles_labels()
    ax.legend(lines[0][0] + lines[1][0], lines[0][1] + lines[1][1], loc="lower left", fontsize=9)
    ax.set_title(f"Table 3: lambda, {rows[0][2]['split']} split")
    fig.tight_layout()
    save(fig, path)
    return True


def read_curves(spec):
    label, _, path = spec.partition("=")
    if not path:
        fail(f"--curves {spec}: expected LABEL=CSV")
    try:
        with open(path) as f:
            rows = [r for r in csv.DictReader(f) if r["stage"] == "a2c"]
    except (OSError, KeyError) as e:
        fail(f"{path}: not a learning-curve CSV ({e})")
    return label, rows


def learning_curves(specs, path):
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    palette = plt.get_cmap("tab10").colors
    for k, spec in enumerate(specs):
        label, rows = read_curves(spec)
        steps = [int(r["env_steps"]) / 1000 for r in rows]
        # Ten colours, then the same ten dashed: every run keeps a style of its own.
        style = dict(linewidth=1.3, label=label, color=palette[k % 10], linestyle="-" if k < 10 else "--")
        axes[0].plot(steps, [float(r["val_recall_30"]) for r in rows], **style)
        axes[1].plot(steps, [float(r["success_rate"]) for r in rows], **style)
    axes[0].set_ylabel("val R@30 on the training's 96-episode subset (%)")
    axes[1].set_ylabel("training success rate, last 200 episodes (%)")
    for ax in axes:
        ax.set_xlabel("A2C environment steps (thousands)")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, loc="lower right")
    fig.suptitle("A2C from the imitation pretraining (the world's planner_bc.bin; TD-RL, TD-RL (features) and "
                 "csasr-cnn from their own; csasr-a2c-only from fresh weights)", fontsize=11)
    fig.tight_layout()
    save(fig, path)


def controller_iou(log_path, searches, path):
    index = load_json(searches, "figures index")
    drawn = {e["sample_id"] for e in index["episodes"]}
    if not drawn:
        return False
    # Of the searches drawn, the one with the most steps that have a detection (the first
    # such on ties): the controller's curve has the most to show there.
    episode, best = None, -1
    with open(log_path) as f:
        for line in f:
            e = json.loads(line)
            if e["sample_id"] not in drawn:
                continue
            detections = sum(1 for s in e["steps"] if s["box"] is not None)
            if detections > best:
                episode, best = e, detections
    if episode is None:
        fail(f"{log_path}: none of the episodes named by {searches}")
    wanted = episode["sample_id"]
    ts = [s["t"] for s in episode["steps"]]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(ts, [s["iou"] for s in episode["steps"]], marker="o", color="tab:green", label="true IoU of the box")
    ax.plot(ts, [max(0.0, s["confidence"]) for s in episode["steps"]], marker="s", color="tab:blue",
            label="controller's predicted IoU")
    ax.axhline(0.25, color="tab:red", linestyle="--", linewidth=1, label="stop threshold 0.25")
    if episode.get("stop_step"):
        ax.axvline(episode["stop_step"], color="black", linestyle=":", linewidth=1,
                   label=f"stop at step {episode['stop_step']}")
    ax.set_xlabel("step t")
    ax.set_ylabel("IoU with the target's box")
    ax.set_ylim(0, 1)
    ax.set_xticks(ts)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9, loc="upper left")
    ax.set_title(f"Figure 6: {wanted}, target {episode['target']} ({episode['difficulty']})")
    fig.tight_layout()
    save(fig, path)
    return True


def searches_png(searches, path, count=3):
    index = load_json(searches, "figures index")
    shown = index["episodes"][:count]
    if not shown:
        return False
    images = [mpimg.imread(os.path.join(os.path.dirname(searches), e["png"])) for e in shown]
    width = max(i.shape[1] for i in images) / 100
    fig, axes = plt.subplots(len(images), 1, figsize=(width, sum(i.shape[0] for i in images) / 100 + 0.2))
    for ax, image in zip(axes if len(images) > 1 else [axes], images):
        ax.imshow(image)
        ax.axis("off")
    fig.subplots_adjust(left=0, right=1, top=1, bottom=0, hspace=0.02)
    save(fig, path)
    return True


def calibration(report_path, path):
    report = load_json(report_path, "detector evaluation report")
    views = [v for v in report.get("views", []) if v["detected"]]
    if not views:
        return False
    fig, ax = plt.subplots(figsize=(5.8, 5.4))
    ax.scatter([v["iou"] for v in views], [v["confidence"] for v in views], s=6, alpha=0.35, color="tab:blue",
               label=f"one detection per view ({len(views)})")
    ax.plot([0, 1], [0, 1], color="black", linewidth=1, label="predicted = true")
    ax.axhline(0.25, color="tab:red", linestyle="--", linewidth=1, label="stop threshold (predicted 0.25)")
    ax.axvline(0.25, color="tab:green", linestyle=":", linewidth=1, label="success (true IoU 0.25)")
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.1, 1)
    ax.set_xlabel("true IoU of the detection with the target's box")
    ax.set_ylabel("stop controller's predicted IoU")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    a = report["subsets"]["all"]
    ax.set_title(f"{report['split']} split, oracle final views: recall@0.25 {a['recall_at_0.25']:.1f} %, "
                 f"stop agreement {a['stop_agreement']:.1f} %", fontsize=9)
    fig.tight_layout()
    save(fig, path)
    return True


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reports", required=True)
    parser.add_argument("--methods", required=True)
    parser.add_argument("--out-dir", required=True)
    parser.add_argument("--episodes", help="the episode log of the searches drawn (Figure 6)")
    parser.add_argument("--searches", help="figures.json written by aos_eval --figures")
    parser.add_argument("--curves", nargs="*", default=[], help="LABEL=CURVES.csv ...")
    parser.add_argument("--detector-report", help="aos_fit_detector --evaluate --report REPORT.json (calibration)")
    args = parser.parse_args()
    methods = [m for m in load_json(args.methods, "method list") if not m["same_as"]]
    reports = {}
    for m in methods:
        p = os.path.join(args.reports, m["name"] + ".json")
        if os.path.exists(p):
            reports[m["name"]] = load_json(p, "aos_eval report")
    if not reports:
        fail(f"{args.reports}: no reports")
    recall_vs_T(reports, methods, os.path.join(args.out_dir, "recall_vs_T.png"))
    lambda_sweep(reports, os.path.join(args.out_dir, "lambda_sweep.png"))
    if args.detector_report:
        calibration(args.detector_report, os.path.join(args.out_dir, "calibration.png"))
    if args.curves:
        learning_curves(args.curves, os.path.join(args.out_dir, "learning_curves.png"))
    if args.searches:
        searches_png(args.searches, os.path.join(args.out_dir, "searches.png"))
        if args.episodes:
            controller_iou(args.episodes, args.searches, os.path.join(args.out_dir, "controller_iou.png"))


if __name__ == "__main__":
    main()
