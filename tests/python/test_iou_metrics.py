"""aos.iou against aos_iou on analytic pairs, batches and box forms; aos.metrics against
aos_iou --episodes on a logged run; the benchmark's samples; the learned agent."""
import numpy as np
import pytest

import aos
from conftest import tool

# Unit cubes: shifted by half (1/3), identical (1), apart (0), touching (0), nested (1/8),
# turned by 45 degrees about +y (exact: 1 / (2 * sqrt(2) - 1) ... see docs/geometry.md).
PAIRS = [
    ("0,0,0,1,1,1,0", "0.5,0,0,1,1,1,0"),
    ("0,0,0,1,1,1,0", "0,0,0,1,1,1,0"),
    ("0,0,0,1,1,1,0", "3,0,0,1,1,1,0"),
    ("0,0,0,1,1,1,0", "1,0,0,1,1,1,0"),
    ("0,0,0,1,1,1,0", "0,0,0,0.5,0.5,0.5,0"),
    ("0,0,0,1,1,1,0", "0,0,0,1,1,1,0.78539816339744828"),
    ("1,2,3,0.4,0.5,0.6,0.3", "1.1,2,3.05,0.5,0.4,0.6,1.2"),
]


def as_array(spec):
    return np.array([float(v) for v in spec.split(",")])


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_iou_matches_the_cli_on_analytic_pairs(method):
    for a, b in PAIRS:
        cli = tool("aos_iou", "--a", a, "--b", b, "--method", method).stdout.strip()
        assert repr(aos.iou(as_array(a), as_array(b), method=method)) == repr(float(cli)), (a, b)
    assert aos.iou(as_array(PAIRS[0][0]), as_array(PAIRS[0][1])) == pytest.approx(1 / 3, abs=1e-15)


def test_iou_is_vectorised_and_takes_every_box_form():
    a = np.array([as_array(p[0]) for p in PAIRS])
    b = np.array([as_array(p[1]) for p in PAIRS])
    batch = aos.iou(a, b)
    assert batch.shape == (len(PAIRS),)
    np.testing.assert_array_equal(batch, [aos.iou(x, y) for x, y in zip(a, b)])
    np.testing.assert_array_equal(aos.iou(a[0], b), [aos.iou(a[0], y) for y in b])  # one against many
    corners = np.array([aos.box_corners(x) for x in b])
    np.testing.assert_allclose(aos.iou(a, corners), batch, atol=1e-12)
    quaternion = np.array([[*x[:6], np.cos(x[6] / 2), 0, np.sin(x[6] / 2), 0] for x in b])
    np.testing.assert_allclose(aos.iou(a, quaternion), batch, atol=1e-12)
    with pytest.raises(ValueError, match=r"box_b\[1\]: size.x"):
        aos.iou(a[:2], np.array([b[0], [0, 0, 0, -1, 1, 1, 0]]))
    with pytest.raises(ValueError, match="expected shape"):
        aos.iou(np.zeros(5), b[0])
    with pytest.raises(ValueError, match="method: must be 'exact' or 'fast'"):
        aos.iou(a[0], b[0], method="approx")


def test_metrics_match_aos_iou_episodes(tiny_benchmark, tmp_path):
    log = tmp_path / "episodes.jsonl"
    tool("aos_eval", "--benchmark", tiny_benchmark, "--split", "val", "--policy", "random", "--detector", "gt",
         "--stop", "gt", "--episodes", log, "--T", "10,30")
    table = tool("aos_iou", "--episodes", log, "--T", "10,30").stdout
    m = aos.metrics(log, budgets=(10, 30))
    rows = [line.split("|")[1:-1] for line in table.splitlines() if line.startswith("| 10 ") or line.startswith("| 30 ")]
    assert rows, table
    for cells in rows:
        t, subset, episodes, r, _, miou, mel, spl, stop = [c.strip() for c in cells]
        got = m[int(t)][subset]
        assert got["episodes"] == int(episodes)
        for name, text in [("R", r), ("MIoU", miou), ("MEL", mel), ("SPL", spl), ("stop_error_rate", stop)]:
            assert f"{got[name]:.2f}" == text, (t, subset, name)
    assert aos.metrics(log.read_text()) == m  # the log's text works as well
    with pytest.raises(FileNotFoundError):
        aos.metrics(tmp_path / "missing.jsonl")
    with pytest.raises(ValueError, match="episodes:1: "):
        aos.metrics('{"sample_id": 3}\n')


def test_benchmark_lists_and_iterates_samples(tiny_benchmark):
    bench = aos.Benchmark(tiny_benchmark)
    assert len(bench) == 12 and len(bench.split("val")) == 4
    ids = [s.id for s in bench]
    assert ids == [bench[i].id for i in range(len(bench))] and bench[-1].id == ids[-1]
    s = bench.sample(ids[0])
    assert s.target in aos.TARGETS and s.oracle_length == len(s.oracle_actions) and s.target_box.shape == (7,)
    assert len(bench.config_hash) == 16
    with pytest.raises(ValueError, match="no sample 'nope'"):
        bench.sample("nope")
    with pytest.raises(IndexError):
        bench[12]


def test_the_shipped_learned_agent_is_callable(source_dir):
    import os
    detector = aos.Detector(os.path.join(source_dir, "models", "detector.json"))
    planner = aos.Planner(os.path.join(source_dir, "models", "planner.bin"),
                          os.path.join(source_dir, "models", "detector.json"))
    env = aos.Env()
    obs, _ = env.reset(room=26, seed=3, target="GarbageCan")
    planner.begin_episode(seed=1)
    actions = []
    for _ in range(5):
        box, p, confidence = detector.detect(obs)
        assert box is None or box.shape == (7,)
        assert 0.0 <= p <= 1.0
        a = planner.act(obs)
        assert 0 <= a < 8
        actions.append(a)
        obs, *_ = env.step(a)
    planner.begin_episode(seed=1)
    again = aos.Env()
    obs, _ = again.reset(room=26, seed=3, target="GarbageCan")
    replay = []
    for _ in range(5):
        replay.append(planner.act(obs))
        obs, *_ = again.step(replay[-1])
    assert replay == actions  # same seed, same actions
    with pytest.raises(FileNotFoundError):
        aos.Detector("/no/such/model.json")
    with pytest.raises(ValueError, match="field 'rgb': missing"):
        detector.detect({"target": "Box"})


def test_the_tracked_stop_fuses_a_search_and_refuses_another_detector(source_dir, tmp_path):
    import os
    import shutil
    models = os.path.join(source_dir, "models")
    tracker = aos.Tracker(os.path.join(models, "detector.json"))  # track.json beside it
    assert 0.0 < tracker.stop_threshold < 1.0
    with pytest.raises(ValueError, match="call begin"):
        tracker.update({"target": "Box"})
    env = aos.Env()
    obs, _ = env.reset(room=26, seed=3, target="GarbageCan")
    tracker.begin("GarbageCan")
    results = []
    for a in (6, 7, 4, 4, 5, 5):  # look up and down, turn about
        box, confidence = tracker.update(obs)
        assert box is None or box.shape == (7,)
        results.append((None if box is None else box.tolist(), confidence))
        obs, *_ = env.step(a)
    tracks = tracker.tracks()
    assert len(tracks) <= 8
    for t in tracks:
        assert t["views"] >= 1 and len(t["features"]) == 26 and t["box"].shape == (7,)
        assert t["first_step"] <= t["last_step"] <= 6
    # The same frames again: the same boxes and confidences.
    tracker.begin("GarbageCan")
    obs, _ = env.reset(room=26, seed=3, target="GarbageCan")
    again = []
    for a in (6, 7, 4, 4, 5, 5):
        box, confidence = tracker.update(obs)
        again.append((None if box is None else box.tolist(), confidence))
        obs, *_ = env.step(a)
    assert again == results
    with pytest.raises(ValueError, match="tracker began on GarbageCan"):
        tracker.update(dict(obs, target="Box"))
    # Beside another detector file, the track model is refused.
    other = tmp_path / "detector.json"
    other.write_text(open(os.path.join(models, "detector.json")).read() + " ")
    shutil.copy(os.path.join(models, "track.json"), tmp_path / "track.json")
    with pytest.raises(ValueError, match="field 'detector_hash'"):
        aos.Tracker(str(other))


def test_methods_name_the_rows_and_load_their_planners(source_dir, tmp_path):
    import os
    import shutil
    names = [m["name"] for m in aos.methods()]
    for name in ("nd", "ra", "oracle", "csasr", "asr", "nc-csasr", "gt-csasr", "lambda-1e-4", "lambda-1e-2",
                 "lambda-1e-1", "lambda-1e-3"):
        assert name in names
    by_name = {m["name"]: m for m in aos.methods()}
    assert by_name["ra"]["policy"] == "random" and by_name["ra"]["planner_model"] is None
    assert by_name["nc-csasr"]["stop"] == "policy" and by_name["gt-csasr"]["stop"] == "gt"
    assert by_name["lambda-1e-3"]["same_as"] == "csasr"
    assert by_name["lambda-1e-3"]["planner_model"] == by_name["csasr"]["planner_model"] == "planner.bin"
    models = os.path.join(source_dir, "models")
    planner = aos.Planner.from_method("csasr", models=models)
    assert not planner.stop_action
    env = aos.Env()
    obs, _ = env.reset(room=26, seed=3, target="GarbageCan")
    planner.begin_episode(seed=1)
    reference = aos.Planner(os.path.join(models, "planner.bin"), os.path.join(models, "detector.json"))
    reference.begin_episode(seed=1)
    assert planner.act(obs) == reference.act(obs)
    # TD-RL is a planner too, shown a target image instead of the name it is given.
    td_rl = aos.Planner.from_method("td-rl-features", models=models)
    td_rl.begin_episode(seed=1)
    first = td_rl.act(obs)
    td_rl.begin_episode(seed=1)
    assert td_rl.act(obs) == first and 0 <= first < 8
    # The CNN planner reads the camera image itself (the 64 x 64 RGB), deterministically.
    cnn = aos.Planner.from_method("csasr-cnn", models=models)
    cnn.begin_episode(seed=1)
    first = cnn.act(obs)
    cnn.begin_episode(seed=1)
    assert cnn.act(obs) == first and 0 <= first < 8
    with pytest.raises(ValueError, match="unknown method 'nope' \\(known: nd, ra, "):
        aos.Planner.from_method("nope", models=models)
    with pytest.raises(ValueError, match="method 'ra' has no planner \\(policy random\\)"):
        aos.Planner.from_method("ra", models=models)
    # A checkpoint where a model should be: one message naming both kinds.
    shutil.copy(os.path.join(models, "detector.json"), tmp_path / "detector.json")
    (tmp_path / "planner.bin").write_bytes(b"AOSPCKP1" + bytes(64))
    with pytest.raises(ValueError, match="not a planner model: it is a planner checkpoint"):
        aos.Planner.from_method("csasr", models=str(tmp_path))


def test_the_docs_random_agent_example_runs(tiny_benchmark, source_dir):
    import os
    import subprocess
    import sys
    result = subprocess.run([sys.executable, os.path.join(source_dir, "docs", "examples", "random_agent.py"),
                             str(tiny_benchmark), "2"], capture_output=True, text=True, cwd=source_dir)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("R@30 ") and "over 2 test episodes" in result.stdout
