"""scripts/tuning.py: the val numbers behind each tuning choice, and its checks."""
import json
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
SCRIPT = os.path.join(ROOT, "scripts", "tuning.py")


def report(r10, r30, split="val"):
    m = lambda r: {"all": {"R": r, "R_ci": [r - 2, r + 2], "MEL": 9.0}}  # noqa: E731
    return {"split": split, "episodes": 966, "metrics": {"10": m(r10), "20": m(r10), "30": m(r30)}}


def run(tmp_path, reports, shipped, rule="largest R@30, then R@10"):
    for name, r in reports.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(r))
    choices = {"x": {"what": "a knob", "rule": rule, "shipped": shipped,
                     "settings": [{"name": n, "report": f"{n}.json"} for n in reports]}}
    (tmp_path / "choices.json").write_text(json.dumps(choices))
    return subprocess.run([sys.executable, SCRIPT, "--choices", str(tmp_path / "choices.json")],
                          capture_output=True, text=True)


def test_the_shipped_files_pass_their_own_rule():
    out = subprocess.run([sys.executable, SCRIPT, "--choices", os.path.join(ROOT, "docs/results/tuning/choices.json")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "NOT the rule's choice" not in out.stdout


def test_the_rule_picks_the_largest_r30_then_r10(tmp_path):
    out = run(tmp_path, {"a": report(70, 80), "b": report(72, 80), "c": report(75, 79)}, shipped="b")
    assert out.returncode == 0, out.stderr
    assert "chosen by the rule: b; shipped: b: the rule's choice" in out.stdout
    assert "| a | 70.00 | 70.00 | 80.00 [78.00, 82.00] | 9.00 | 966 |" in out.stdout


def test_a_shipped_setting_that_is_not_the_rules_choice_fails(tmp_path):
    out = run(tmp_path, {"a": report(70, 80), "b": report(72, 81)}, shipped="a")
    assert out.returncode == 1
    assert "NOT the rule's choice (b is)" in out.stdout


def test_more_than_four_settings_a_missing_report_or_a_test_split_fail(tmp_path):
    five = {n: report(70, 80 + i) for i, n in enumerate("abcde")}
    assert run(tmp_path, five, shipped="e").returncode == 1
    out = run(tmp_path, {"a": report(70, 80, split="test")}, shipped="a")
    assert out.returncode == 1 and "split 'test', not val" in out.stderr
    choices = tmp_path / "choices.json"
    data = json.loads(choices.read_text())
    data["x"]["settings"].append({"name": "gone", "report": "gone.json"})
    choices.write_text(json.dumps(data))
    out = subprocess.run([sys.executable, SCRIPT, "--choices", str(choices)], capture_output=True, text=True)
    assert out.returncode == 1 and "missing report" in out.stderr
