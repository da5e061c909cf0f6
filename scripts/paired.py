"""Paired differences of R@T between two methods over the same episodes (scripts/make_results.py).

Two rows of a table are measured on the same 888 test episodes, so their difference has a far
tighter interval than the two rows' own intervals suggest: an episode that is hard for one
method is mostly hard for the other. The difference is bootstrapped over episodes, the pair
of outcomes of an episode staying together.

The success of an episode at budget T is src/benchmark/metrics.cpp's: the evaluated step is
the stop if it came within T, else step min(T, steps); it succeeds when that step has a box
whose IoU with the truth is above 0.25.
"""
import json

import numpy as np

from results_io import fail

SUCCESS_IOU = 0.25  # kSuccessIou, src/benchmark/episode.h
RESAMPLES = 10000
SEED = 20261221  # fixed: the same logs give the same interval, byte for byte


def load_episodes(path):
    """sample_id -> episode record of an `aos_eval --episodes` log."""
    episodes = {}
    try:
        with open(path) as f:
            for number, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    record = json.loads(line)
                    sample = record["sample_id"]
                except (ValueError, KeyError, TypeError) as e:
                    fail(f"{path}:{number}: not an episode record ({e})")
                if sample in episodes:
                    fail(f"{path}:{number}: sample_id '{sample}' appears twice")
                episodes[sample] = record
    except OSError as e:
        fail(f"{path}: not a readable episode log ({e})")
    return episodes


def success(record, T):
    steps = record["steps"]
    if not steps:
        return False
    last = min(T, len(steps))
    stop = record.get("stop_step")
    if stop is not None and stop <= T:
        last = stop
    step = steps[last - 1]
    return step.get("box") is not None and step["iou"] > SUCCESS_IOU


def episode_length(record, T):
    """MEL's length of an episode at budget T (src/benchmark/metrics.cpp, evaluate): the stop
    step when it came within T and succeeded, else T."""
    steps = record["steps"]
    if not steps:
        return T
    stop = record.get("stop_step")
    stopped = stop is not None and stop <= T
    return (stop if stopped else T) if success(record, T) else T


def mean_difference(d, scale=1.0):
    """The mean of per-episode differences `d` (times `scale`) and its 95 % paired bootstrap
    interval (low, high), over RESAMPLES draws of the episodes with replacement (SEED)."""
    d = np.asarray(d, dtype=float)
    n = len(d)
    if n == 0:
        fail("no episodes to compare")
    rng = np.random.default_rng(SEED)
    means = np.empty(RESAMPLES)
    for start in range(0, RESAMPLES, 1000):  # in blocks: 1000 x n indices at a time
        idx = rng.integers(0, n, size=(min(1000, RESAMPLES - start), n))
        means[start:start + idx.shape[0]] = d[idx].mean(axis=1)
    low, high = np.quantile(scale * means, [0.025, 0.975])
    return scale * float(d.mean()), float(low), float(high)


def paired_ids(a, b, names):
    if a.keys() != b.keys():
        only = sorted(a.keys() ^ b.keys())
        fail(f"{names[0]} and {names[1]}: the episode logs cover different samples (e.g. '{only[0]}')")
    if not a:
        fail(f"{names[0]} and {names[1]}: empty episode logs")
    return sorted(a)


def difference(a, b, T, names=("a", "b")):
    """R@T of a minus R@T of b in points, and its 95 % paired bootstrap interval (low, high)."""
    ids = paired_ids(a, b, names)
    d = np.array([int(success(a[i], T)) - int(success(b[i], T)) for i in ids])
    n = len(d)
    # d takes the values -1, 0, +1: a resample is a draw of their counts.
    counts = np.array([(d == -1).sum(), (d == 0).sum(), (d == 1).sum()])
    draws = np.random.default_rng(SEED).multinomial(n, counts / n, size=RESAMPLES)
    means = np.sort(100.0 * (draws[:, 2] - draws[:, 0]) / n)
    low, high = np.quantile(means, [0.025, 0.975])
    return 100.0 * d.mean(), float(low), float(high)


def describe(value, low, high):
    """'+2.48 [+0.79, +4.28]' and whether the interval excludes 0."""
    return f"{value:+.2f} [{low:+.2f}, {high:+.2f}]", low > 0 or high < 0
