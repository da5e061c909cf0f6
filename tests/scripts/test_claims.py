"""scripts/claims.py: the verdict rule, the MEL length of metrics.cpp, the paired interval
of a real-valued difference, and the table from logs with a known answer."""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import claims  # noqa: E402
import paired  # noqa: E402


def test_the_verdict_follows_the_interval_and_the_claimed_direction():
    assert claims.verdict("higher", 0.5, 3.0) == claims.REPRODUCED
    assert claims.verdict("higher", -3.0, -0.5) == claims.NOT_REPRODUCED
    assert claims.verdict("higher", -0.5, 3.0) == claims.INCONCLUSIVE
    assert claims.verdict("higher", 0.0, 3.0) == claims.INCONCLUSIVE  # touching 0 is not excluding it
    assert claims.verdict("lower", -3.0, -0.5) == claims.REPRODUCED    # fewer steps
    assert claims.verdict("lower", 0.5, 3.0) == claims.NOT_REPRODUCED
    assert claims.verdict("close", -1.0, 4.9) == claims.REPRODUCED
    assert claims.verdict("close", 3.0, 6.0) == claims.INCONCLUSIVE
    assert claims.verdict("close", 5.0, 9.0) == claims.NOT_REPRODUCED
    assert claims.verdict("close", -9.0, -5.0) == claims.NOT_REPRODUCED


def step(iou):
    return {"box": {"center": [0, 0, 0]}, "iou": iou}


def test_the_episode_length_is_metrics_cpps():
    good_stop = {"steps": [step(0.0), step(0.6), step(0.6)], "stop_step": 2}
    assert paired.episode_length(good_stop, 30) == 2   # stopped on a good box
    assert paired.episode_length(good_stop, 1) == 1    # the stop comes after T: T
    bad_stop = {"steps": [step(0.0), step(0.1)], "stop_step": 2}
    assert paired.episode_length(bad_stop, 30) == 30   # a failure counts T
    no_stop = {"steps": [step(0.9)], "stop_step": None}
    assert paired.episode_length(no_stop, 10) == 10    # found but never stopped: T
    assert paired.episode_length({"steps": [], "stop_step": None}, 30) == 30


def test_the_mean_difference_interval_is_the_normal_ones_and_deterministic():
    # 1,000 episodes: differences of -1 and +3 in equal numbers, mean 1, sd 2: the mean's
    # standard error is 2 / sqrt(1000) = 0.063, so about 1 -+ 0.124.
    d = [-1.0, 3.0] * 500
    value, low, high = paired.mean_difference(d)
    assert value == pytest.approx(1.0)
    assert 0.86 < low < 0.90 and 1.10 < high < 1.14
    assert paired.mean_difference(d) == (value, low, high)
    assert paired.mean_difference([2.0] * 10) == (2.0, 2.0, 2.0)


class FakeReports:
    """The part of make_results.Reports that claims.evaluate reads."""

    def __init__(self, logs):
        self.logs = logs

    def get(self, name):
        return {} if name in self.logs else None

    def missing(self, name):
        return "model not shipped (x.bin)"

    def episode_log(self, name):
        return self.logs[name]


def log(successes, difficulty="easy"):
    """sample -> an episode that stops at step 1 on a good box (or fails): R 100 / 0, MEL 1 / 30."""
    return {f"s{i:03d}": {"sample_id": f"s{i:03d}", "difficulty": difficulty, "stop_step": 1,
                         "steps": [step(0.9 if ok else 0.0)]} for i, ok in enumerate(successes)}


def test_a_table_from_logs_with_a_known_answer():
    paper = claims_paper()
    always, never, half = log([True] * 200), log([False] * 200), log([True, False] * 100)
    logs = {name: half for name in ("nd", "ra", "csasr", "nav", "dqn", "td-rl", "dnn-rl", "cmp", "asr",
                                    "lambda-1e-4", "lambda-1e-2", "lambda-1e-1", "nc-csasr", "gt-csasr")}
    logs["csasr"], logs["ra"], logs["nd"] = always, half, never
    del logs["cmp"]
    results = {(r["a"], r["b"], r["metric"], r["subset"]): r for r in claims.evaluate(FakeReports(logs), paper)}
    assert len(results) == len(claims.lines())
    r = results[("ra", "nd", "R@30", "easy")]
    assert r["verdict"] == claims.REPRODUCED and r["ours"][:3] == [50.0, 0.0, 50.0]
    hard = results[("ra", "nd", "R@30", "hard")]
    assert hard["verdict"] == claims.NOT_MEASURED and hard["why"] == "no hard episodes"
    assert results[("csasr", "nav", "R@30", "all")]["verdict"] == claims.REPRODUCED
    assert results[("lambda-1e-4", "lambda-1e-1", "R@30", "all")]["verdict"] == claims.INCONCLUSIVE  # the same logs
    mel = results[("csasr", "nav", "MEL@30", "all")]
    assert mel["verdict"] == claims.REPRODUCED and mel["ours"][2] == pytest.approx(1.0 - 15.5)
    assert results[("csasr", "cmp", "R@10", "all")]["verdict"] == claims.NOT_MEASURED
    assert "cmp: model not shipped" in results[("csasr", "cmp", "R@10", "all")]["why"]
    gt = results[("gt-csasr", "csasr", "R@30", "all")]
    assert gt["verdict"] == claims.NOT_REPRODUCED and gt["ours"][2] == -50.0  # far below, not close
    assert results[("csasr", "asr", "R@30", "all")]["paper"] == [pytest.approx(65.65), pytest.approx(60.97),
                                                                 pytest.approx(4.68)]
    text = "\n".join(claims.markdown(list(results.values()), 200, "test"))
    assert "not measured" in text and "| `ra` > `nd`, R@30, easy | +58.13 (60.90 vs 2.77) |" in text


def claims_paper():
    import json
    with open(os.path.join(os.path.dirname(__file__), "..", "..", "docs", "paper_tables.json")) as f:
        return json.load(f)


def test_the_lambda_note_states_the_step_cost_bound_only_when_1e1_does_not_fall():
    import make_results
    half, always, never = log([True, False] * 100), log([True] * 200), log([False] * 200)
    out = []
    make_results.lambda_1e1_note(out, FakeReports({"csasr": half, "lambda-1e-1": half}))
    assert len(out) == 1
    note = out[0]
    # configs/lambda/planner_lambda_1e-1.yaml: 30 actions, gamma 0.95: 0.1 (1 - 0.95^30) / 0.05 = 1.57;
    # the paper's 100 at 0.99: 6.34; a success earns more than 1.57 above IoU (1.57 - 0.5) / 2 = 0.54.
    assert "is +0.00 [+0.00, +0.00]" in note
    assert "ends after 30 actions with gamma 0.95" in note
    assert "at most 1.57, less than a success earns once its IoU is above 0.54" in note
    assert "allow 6.34" in note
    out = []
    make_results.lambda_1e1_note(out, FakeReports({"csasr": always, "lambda-1e-1": never}))
    assert out == []  # 1e-1 falls significantly, as in the paper: nothing to explain


def test_a_config_number_names_the_file_and_the_missing_key(tmp_path):
    import make_results
    config = tmp_path / "planner.yaml"
    config.write_text("reward:\n  timeout_at: 30\na2c:\n  gae_lambda: 0.9\n  gamma: 0.95\n")
    assert make_results.config_number(str(config), "gamma") == 0.95
    assert make_results.config_number(str(config), "timeout_at") == 30
    with pytest.raises(SystemExit) as e:
        make_results.config_number(str(config), "entropy")
    assert str(e.value).endswith(f"{config}: no 'entropy:'")
