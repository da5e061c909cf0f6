"""scripts/paired.py: the success rule of src/benchmark/metrics.cpp, and the paired interval."""
import json
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import paired  # noqa: E402


def step(iou, box=True):
    return {"box": {"center": [0, 0, 0]} if box else None, "iou": iou}


def episode(ious, stop=None, sample="s"):
    return {"sample_id": sample, "stop_step": stop, "steps": [step(i) for i in ious]}


def test_success_is_judged_at_the_stop_within_the_budget_else_at_the_budgets_last_step():
    e = episode([0.0, 0.6, 0.1, 0.1], stop=2)
    assert paired.success(e, 30)          # stopped at step 2, its box is good
    assert not paired.success(e, 1)       # the stop comes after T = 1: step 1 is judged
    late = episode([0.0, 0.6, 0.1], stop=None)
    assert not paired.success(late, 30)   # no stop: the last step (3) within the budget
    assert paired.success(late, 2)        # T = 2: step 2
    assert not paired.success(episode([0.25]), 30)  # IoU must be above 0.25, as kSuccessIou
    assert not paired.success({"sample_id": "s", "stop_step": None, "steps": [step(0.9, box=False)]}, 30)
    assert not paired.success(episode([]), 30)


def logs(outcomes):
    """sample -> record whose success at any T is the given boolean."""
    return {f"s{i:04d}": episode([0.9 if ok else 0.0], sample=f"s{i:04d}") for i, ok in enumerate(outcomes)}


def test_identical_logs_differ_by_exactly_zero():
    a = logs([True, False] * 50)
    assert paired.difference(a, a, 30) == (0.0, 0.0, 0.0)


def test_one_method_always_right_the_other_always_wrong():
    assert paired.difference(logs([True] * 40), logs([False] * 40), 30) == (100.0, 100.0, 100.0)


def test_the_interval_matches_the_normal_approximation_and_is_deterministic():
    # 1,000 episodes, a wins 100 that b loses, the rest tie: +10 points, sd of the mean
    # sqrt(0.1 * 0.9 / 1000) = 0.95 points, so about +10 -+ 1.86.
    a = logs([True] * 100 + [True] * 400 + [False] * 500)
    b = logs([False] * 100 + [True] * 400 + [False] * 500)
    value, low, high = paired.difference(a, b, 30)
    assert value == pytest.approx(10.0)
    assert 7.9 < low < 8.4 and 11.6 < high < 12.1
    assert paired.difference(a, b, 30) == (value, low, high)
    assert paired.describe(value, low, high) == (f"+10.00 [{low:+.2f}, {high:+.2f}]", True)
    assert paired.describe(0.5, -1.0, 2.0)[1] is False


def test_logs_of_different_samples_are_refused():
    with pytest.raises(SystemExit, match="csasr and dqn: the episode logs cover different samples"):
        paired.difference(logs([True] * 3), logs([True] * 4), 30, names=("csasr", "dqn"))


def test_a_bad_log_line_names_the_file_and_the_line(tmp_path):
    path = tmp_path / "csasr.jsonl"
    path.write_text(json.dumps(episode([0.9], sample="a")) + "\n{not json\n")
    with pytest.raises(SystemExit, match=r"csasr.jsonl:2: not an episode record"):
        paired.load_episodes(str(path))
    path.write_text(json.dumps(episode([0.9], sample="a")) + "\n" + json.dumps(episode([0.1], sample="a")) + "\n")
    with pytest.raises(SystemExit, match=r"csasr.jsonl:2: sample_id 'a' appears twice"):
        paired.load_episodes(str(path))
    with pytest.raises(SystemExit, match="not a readable episode log"):
        paired.load_episodes(str(tmp_path / "missing.jsonl"))
