"""scripts/frontier_settings.py: the checksum is the C++ reader's, the grid's choice rule,
and bad options refused. (tests/frontier_policy_test.cpp reads the shipped files it wrote.)"""
import json
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import frontier_settings as fs  # noqa: E402


def test_fnv1a_64_of_known_strings():
    # The FNV-1a 64 test vectors (src/common/fnv1a.h's function).
    assert fs.fnv1a_64(b"") == 0xcbf29ce484222325
    assert fs.fnv1a_64(b"a") == 0xaf63dc4c8601ec8c
    assert fs.fnv1a_64(b"foobar") == 0x85944171f73967e8


def test_the_checksum_covers_the_compact_body_without_it():
    text = fs.settings_text({"report_confidence": 0.3}, 2, "a test")
    j = json.loads(text)
    assert list(j)[-1] == "checksum"
    body = {k: v for k, v in j.items() if k != "checksum"}
    compact = json.dumps(body, separators=(",", ":")).encode()
    assert j["checksum"] == "%016x" % fs.fnv1a_64(compact)
    assert j["options"]["report_confidence"] == 0.300000012  # the float32, as the C++ writes it
    assert list(j["options"]) == list(fs.DEFAULTS)
    assert isinstance(j["options"]["map_cells"], int) and isinstance(j["options"]["view_min_m"], float)


def test_the_shipped_world_1_file_is_the_writers_output():
    root = os.path.join(os.path.dirname(__file__), "..", "..")
    j = json.load(open(os.path.join(root, "models", "frontier.json")))
    assert fs.settings_text({}, 1, j["chosen_on"]) == open(os.path.join(root, "models", "frontier.json")).read()


def report(r10, r20, r30):
    return {"metrics": {"10": {"all": {"R": r10}}, "20": {"all": {"R": r20}}, "30": {"all": {"R": r30}}}}


def test_the_best_mean_recall_is_kept_and_the_first_on_a_tie():
    points = [({}, report(70, 80, 90)), ({}, report(75, 80, 82)), ({}, report(79, 80, 81))]
    assert fs.choose(points) == 0  # means 80, 79, 80: a tie, the earlier grid point
    points = [({}, report(70, 80, 90)), ({}, report(75, 80, 88))]
    assert fs.choose(points) == 1  # 80 against 81
    assert fs.choose([({}, report(1, 2, 3)), ({}, report(1, 2, 4))]) == 1


def test_unknown_options_and_non_ascii_text_are_refused():
    with pytest.raises(ValueError, match="unknown frontier options: report"):
        fs.settings_text({"report": 0.1}, 1, "x")
    with pytest.raises(ValueError, match="ASCII"):
        fs.settings_text({}, 1, "\u00b1 2 points")


def test_chosen_on_names_the_benchmark_every_point_and_the_kept_one():
    points = [({"report_confidence": 0.05, "view_min_m": 1.0, "view_max_m": 2.0}, dict(report(70, 80, 90), episodes=9)),
              ({"report_confidence": 0.15, "view_min_m": 1.5, "view_max_m": 2.5}, dict(report(75, 80, 88), episodes=9))]
    text = fs.chosen_on_text("abc", 2, points, 1)
    assert text == ("val of the benchmark abc (world 2, 9 episodes), R@10 / R@20 / R@30: report 0.05, view 1-2 m: "
                    "70.00 / 80.00 / 90.00; report 0.15, view 1.5-2.5 m: 75.00 / 80.00 / 88.00 (kept: the best mean)")
