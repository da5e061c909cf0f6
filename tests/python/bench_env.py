#!/usr/bin/env python3
"""Steps per second from Python (docs/python.md, "Speed"), beside `aos_sim --bench`.

PYTHONPATH=build/python python3 tests/python/bench_env.py [--steps N]

For 300 x 300 and 128 x 128: one Env stepped by aos.Env.step (observation dict, views,
info), the same Env stepped through the bare native call (_core.Simulator.step: the C++
cost as seen from Python), and two Envs on two Python threads (the GIL is released while
rendering). Overhead = Env.step time / native step time - 1. Then aos.VectorEnv of 2, 4 and 8
environments on 1 and 2 threads (env steps per second), against one aos.Env stepping the
same episodes with the same actions, in alternating rounds (--rounds), medians reported.
"""
import argparse
import os
import re
import statistics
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
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 128])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds of the VectorEnv comparison")
    parser.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin"))
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 8, size=args.steps)
    for size in args.sizes:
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
        for n in args.num_envs:
            # The reference: one aos.Env stepping the same n episodes (sub-environment i's
            # episode is aos.Env's reset(seed=3 + i)) with the same actions, one after another.
            # The three are measured in alternation, args.rounds times, and the medians kept:
            # on a shared virtual machine one run's rate drifts by tens of per cent.
            batches = max(1, args.steps // n)
            batch = [np.array([actions[(k * n + i) % args.steps] for i in range(n)]) for k in range(batches)]
            single = aos.Env(width=size, height=size, max_steps=10**9)
            vecs = {t: aos.VectorEnv(n, width=size, height=size, threads=t, max_steps=10**9) for t in (1, 2)}

            def reference():
                t0 = time.perf_counter()
                for i in range(n):
                    single.reset(seed=3 + i)
                    for k in range(batches):
                        single.step(int(actions[(k * n + i) % args.steps]))
                return n * batches / (time.perf_counter() - t0)

            def vector(t):
                vecs[t].reset(seed=3)
                return n * steps_per_second(lambda k: vecs[t].step(batch[k]), batches)

            rounds = [(reference(), vector(1), vector(2)) for _ in range(args.rounds)]
            ref, one, two = (statistics.median(r[j] for r in rounds) for j in range(3))
            ratio = statistics.median(r[2] / r[0] for r in rounds)
            print(f"{size}x{size}: aos.VectorEnv({n}): threads=1 {one:8.0f}, threads=2 {two:8.0f} env steps/s; "
                  f"one aos.Env on the same episodes {ref:8.0f} steps/s: {ratio:4.2f} x "
                  f"(median of {args.rounds} alternating rounds; range "
                  f"{min(r[2] / r[0] for r in rounds):4.2f}-{max(r[2] / r[0] for r in rounds):4.2f})")

if __name__ == "__main__":
    main()
