"""A random agent over a benchmark split with the shipped learned detector and stop
controller (Algorithm 1): prints R@30. docs/python.md.
Usage: python3 docs/examples/random_agent.py BENCHMARK_DIR [N] (after pip install ., from
any folder; or with PYTHONPATH=build/python from the source tree)"""
import sys

import numpy as np

import aos

bench = aos.Benchmark(sys.argv[1])
detector = aos.Detector()  # the shipped models/detector.json (aos.model_path)
env = aos.Env(benchmark=bench, ground_truth=True)  # ground truth only to score the result
rng = np.random.default_rng(0)
samples = bench.split("test")[: int(sys.argv[2]) if len(sys.argv) > 2 else None]
found = []
for sample in samples:
    obs, info = env.reset(sample=sample)
    for t in range(1, 31):  # observe, predict, stop when the controller is confident
        box, p, confidence = detector.detect(obs)
        if confidence > 0.25 or t == 30:
            break
        obs, _, _, _, info = env.step(int(rng.integers(8)))
    found.append(box is not None and aos.iou(box, info["target_box"]) > 0.25)
print(f"R@30 {100 * np.mean(found):.2f} % over {len(found)} test episodes")
