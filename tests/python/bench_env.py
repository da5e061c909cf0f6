#!/usr/bin/env python3
"""Steps per second from Python (docs/python.md, "Speed"), beside `aos_sim --bench`.

PYTHONPATH=build/python python3 tests/python/bench_env.py [--steps N]

For 300 x 300 and 128 x 128: one Env stepped by aos.Env.step (observation dict, views,
info), the same Env stepped through the bare native call (_core.Simulator.step: the C++
cost as seen from Python), and two Envs on two Python threads (the GIL is released while
rendering). Overhead = Env.step time / native step time - 1. Then aos.VectorEnv of 2, 4 and 8
environments on 1 and 2 threads (env steps per second), against one aos.Env stepping the
same episodes with the same actions.
"""
import argparse
import os
import re
import subprocess
import threading
import time

import numpy as np

import aos


def steps_per_second(step, n):
    t0 = time.perf_counter()
    for k in range(n):
        step(k)
    return n / (time.perf_counter() - t0)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin"))
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 8, size=args.steps)
    for size in (300, 128):
        env = aos.Env(width=size, height=size, max_steps=10**9)
        env.reset(room=12, seed=3, target="HousePlant")
        python = steps_per_second(lambda k: env.step(int(actions[k])), args.steps)
        env.reset(room=12, seed=3, target="HousePlant")
        native = steps_per_second(lambda k: env._sim.step(int(actions[k])), args.steps)
        envs = [aos.Env(width=size, height=size, max_steps=10**9) for _ in range(2)]
        for e in envs:
            e.reset(room=12, seed=3, target="HousePlant")
        def run(e):
            for k in range(args.steps):
                e.step(int(actions[k]))
        threads = [threading.Thread(target=run, args=(e,)) for e in envs]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        two = 2 * args.steps / (time.perf_counter() - t0)
        cli = subprocess.run([os.path.join(args.bin, "aos_sim"), "--bench", "--width", str(size), "--height", str(size),
                              "--steps", str(args.steps)], capture_output=True, text=True, check=True).stdout
        cpp = float(re.search(r"steps_per_second: ([0-9.]+)", cli).group(1))
        print(f"{size}x{size}: aos.Env.step {python:8.0f} steps/s, native step {native:8.0f} steps/s "
              f"(Python overhead {100 * (native / python - 1):4.1f} %), two Envs on two threads {two:8.0f} steps/s, "
              f"aos_sim --bench {cpp:8.0f} steps/s")
        for n in (2, 4, 8):
            # The reference: one aos.Env stepping the same n episodes (sub-environment i's
            # episode is aos.Env's reset(seed=3 + i)) with the same actions, one after another.
            batches = max(1, args.steps // n)
            single = aos.Env(width=size, height=size, max_steps=10**9)
            t0 = time.perf_counter()
            for i in range(n):
                single.reset(seed=3 + i)
                for k in range(batches):
                    single.step(int(actions[(k * n + i) % args.steps]))
            reference = n * batches / (time.perf_counter() - t0)
            rates = []
            for threads in (1, 2):
                vec = aos.VectorEnv(n, width=size, height=size, threads=threads, max_steps=10**9)
                vec.reset(seed=3)
                batch = [np.array([actions[(k * n + i) % args.steps] for i in range(n)]) for k in range(batches)]
                rates.append(n * steps_per_second(lambda k: vec.step(batch[k]), batches))
            print(f"{size}x{size}: aos.VectorEnv({n}): threads=1 {rates[0]:8.0f}, threads=2 {rates[1]:8.0f} env steps/s; "
                  f"one aos.Env on the same episodes {reference:8.0f} steps/s: {rates[1] / reference:4.2f} x")


if __name__ == "__main__":
    main()
