#!/usr/bin/env python3
"""The same views in world 1 and world 2, side by side (docs/simulator.md, "World 2").

Renders a walk with aos_sim in both worlds from the same room, scene seed, target and
start pose (world 1's best view of the target, then the given actions), and draws the RGB
and depth of the first and last frames: world 1 on the top row, world 2 below.

    python3 scripts/plot_world_side_by_side.py [--aos-sim build/bin/aos_sim] [--room 26]
        [--seed 5] [--target Statue] [--actions MoveBack,MoveBack,RotateRight]
        [--out docs/figures/world2_side_by_side.png]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import image as mpimg  # noqa: E402
import numpy as np  # noqa: E402


def run(sim, world, room, seed, target, start, actions, out):
    cmd = [sim, "--world", str(world), "--room", str(room), "--seed", str(seed), "--target", target,
           "--start", start, "--actions", actions, "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def depth_metres(path):
    # aos_sim writes depth as 16-bit PNG in millimetres (docs/formats.md).
    from PIL import Image
    return np.asarray(Image.open(path), dtype=np.float64) / 1000.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aos-sim", default="build/bin/aos_sim")
    ap.add_argument("--room", type=int, default=26)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--target", default="Statue")
    ap.add_argument("--actions", default="MoveBack,MoveBack,RotateRight")
    ap.add_argument("--out", default="docs/figures/world2_side_by_side.png")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        first = os.path.join(tmp, "w1")
        run(a.aos_sim, 1, a.room, a.seed, a.target, "target", a.actions, first)
        with open(os.path.join(first, "poses.jsonl")) as f:
            p = json.loads(f.readline())
        start = f"{p['x']},{p['z']},{p['yaw_deg']},{p['horizon_deg']}"
        second = os.path.join(tmp, "w2")
        run(a.aos_sim, 2, a.room, a.seed, a.target, start, a.actions, second)
        last = len(a.actions.split(","))
        fig, axes = plt.subplots(2, 4, figsize=(16, 8.4))
        for row, (world, folder) in enumerate([(1, first), (2, second)]):
            for col, step in enumerate([0, last]):
                rgb = mpimg.imread(os.path.join(folder, f"rgb_{step:03d}.png"))
                depth = depth_metres(os.path.join(folder, f"depth_{step:03d}.png"))
                ax = axes[row][2 * col]
                ax.imshow(rgb)
                ax.set_title(f"world {world}, step {step}: RGB")
                ax.set_xlabel("u (px)")
                ax.set_ylabel("v (px)")
                ax = axes[row][2 * col + 1]
                shown = np.where(depth > 0, depth, np.nan)
                im = ax.imshow(shown, cmap="viridis", vmin=0, vmax=6)
                ax.set_title(f"world {world}, step {step}: depth (0 = no return, white)")
                ax.set_xlabel("u (px)")
                fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="depth (m)")
        fig.suptitle(f"room {a.room}, scene seed {a.seed}, target {a.target}: the same poses in both worlds")
        fig.tight_layout()
        os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
        tmp_out = a.out + ".tmp.png"
        fig.savefig(tmp_out, dpi=80)
        os.replace(tmp_out, a.out)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
