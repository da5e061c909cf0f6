#!/usr/bin/env python3
"""World 2's calibration curve: ND easy R, RA R@30 and the oracle policy's R@30 on val
against the sensor noise multiplier, from the CSVs that scripts/world2-noise-sweep writes
(one per detector config: solid, then dotted lines), with the targets as dashed lines.

    python3 scripts/plot_world2_sweep.py OUT.png SWEEP.csv:LABEL [SWEEP2.csv:LABEL2]
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(8, 5))
    styles = ["-", ":"]
    ticks = set()
    for k, spec in enumerate(sys.argv[2:]):
        path, label = spec.split(":", 1)
        with open(path) as f:
            rows = sorted(csv.DictReader(f), key=lambda r: float(r["noise_multiplier"]))
        m = [float(r["noise_multiplier"]) for r in rows]
        ticks.update(m)
        style = styles[k % len(styles)]
        ax.plot(m, [float(r["oracle_R30"]) for r in rows], "o" + style, color="tab:green",
                label=f"oracle policy R@30 ({label})")
        if k == 0:
            ax.fill_between(m, [float(r["oracle_R30_ci_low"]) for r in rows],
                            [float(r["oracle_R30_ci_high"]) for r in rows], color="tab:green", alpha=0.15,
                            label=f"oracle policy, 95 % interval ({label})")
        ax.plot(m, [float(r["ra_R30"]) for r in rows], "s" + style, color="tab:orange", label=f"RA R@30 ({label})")
        ax.plot(m, [float(r["nd_easy_R"]) for r in rows], "^" + style, color="tab:blue",
                label=f"ND R, easy samples ({label})")
    right = max(ticks)
    for y, colour, text in [(80, "tab:green", "oracle >= 80"), (45, "tab:orange", "RA <= 45"),
                            (30, "tab:blue", "ND easy <= 30")]:
        ax.axhline(y, color=colour, linestyle="--", linewidth=0.8)
        ax.text(right, y + 1, text, color=colour, ha="right", fontsize=8)
    ax.set_xlabel("sensor noise multiplier (0: clean; 1: habitat's Redwood and Gaussian models)")
    ax.set_ylabel("success rate on val (%)")
    ax.set_ylim(0, 100)
    ax.set_xticks(sorted(ticks))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title("World 2 on val: a detector fitted at each multiplier (1,000 train samples)")
    fig.tight_layout()
    out = sys.argv[1]
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
