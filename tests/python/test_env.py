"""aos.Env: Gymnasium's reset/step contract, determinism, zero-copy frames, refused
actions, ground truth behind its flag, the reward, errors and threads."""
import threading

import numpy as np
import pytest

import aos


def test_reset_and_step_follow_the_gymnasium_contract():
    env = aos.Env(width=64, height=48)
    obs, info = env.reset(room=5, seed=42, target="HousePlant")
    assert set(obs) == {"rgb", "depth", "pose", "intrinsics", "camera_pose", "target"}
    assert obs["rgb"].shape == (48, 64, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (48, 64) and obs["depth"].dtype == np.float32
    assert obs["pose"].shape == (4,) and obs["intrinsics"].shape == (3, 3) and obs["camera_pose"].shape == (4, 4)
    assert obs["target"] == "HousePlant"
    assert obs["intrinsics"][0, 0] == pytest.approx(32.0)  # 90 deg: fx = width / 2
    assert env.observation_space.contains(obs)
    assert info == {"success": True, "collided": False, "failed": False, "step": 0, "room": 5, "scene_seed": 42,
                    "target": "HousePlant", "sample_id": None}
    result = env.step("RotateLeft")
    assert len(result) == 5
    obs2, reward, terminated, truncated, info = result
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert reward == pytest.approx(-1e-3) and not terminated and not truncated
    assert obs2["pose"][2] == pytest.approx((obs["pose"][2] + 45.0) % 360.0)
    assert info["step"] == 1 and env.action_space.contains(3) and not env.action_space.contains(8)
    assert aos.ACTIONS[4] == "RotateLeft"


def test_same_seed_same_bytes_other_seed_other_room():
    def walk(seed):
        env = aos.Env(width=80, height=60, copy=True)
        frames = [env.reset(room=7, seed=seed, target="Box")[0]]
        for a in ["MoveAhead", "RotateRight", "LookDown", 0, 5]:
            frames.append(env.step(a)[0])
        return b"".join(f["rgb"].tobytes() + f["depth"].tobytes() + f["pose"].tobytes() for f in frames)

    assert walk(3) == walk(3)
    assert walk(3) != walk(4)


def test_frames_are_views_of_the_simulators_buffers_unless_copied():
    env = aos.Env(width=32, height=32)
    obs, _ = env.reset(room=1, seed=0, target="Box")
    assert obs["rgb"].base is env._sim and obs["depth"].base is env._sim
    assert not obs["rgb"].flags.writeable and not obs["depth"].flags.writeable
    before = obs["rgb"].copy()
    obs2, *_ = env.step("RotateLeft")
    assert np.shares_memory(obs["rgb"], obs2["rgb"])
    assert not np.array_equal(before, obs["rgb"])  # the old view shows the new frame
    copied = aos.Env(width=32, height=32, copy=True)
    c, _ = copied.reset(room=1, seed=0, target="Box")
    c2, *_ = copied.step("RotateLeft")
    assert c["rgb"].base is None or not np.shares_memory(c["rgb"], c2["rgb"])
    assert np.array_equal(c["rgb"], before)


def test_a_refused_look_and_a_refused_move_keep_the_pose_and_are_flagged():
    env = aos.Env(width=32, height=32)
    obs, _ = env.reset(room=5, seed=42, target="HousePlant")
    horizons, flags = [], []
    for _ in range(4):
        obs, _, _, _, info = env.step("LookDown")
        horizons.append(obs["pose"][3])
        flags.append(info["failed"])
    assert horizons[-1] == 60 and flags[-1] and not info["collided"] and not info["success"]
    pose = obs["pose"].copy()
    for _ in range(60):
        obs, _, _, _, info = env.step("MoveAhead")
        if info["collided"]:
            break
        pose = obs["pose"].copy()
    assert info["collided"] and not info["failed"]
    np.testing.assert_array_equal(obs["pose"], pose)


def test_ground_truth_only_behind_its_flag_and_the_papers_reward():
    env = aos.Env(width=48, height=48)
    _, info = env.reset(room=2, seed=1, target="Statue")
    assert "instance" not in info and "target_box" not in info
    gt = aos.Env(width=48, height=48, ground_truth=True)
    _, info = gt.reset(room=2, seed=1, target="Statue")
    assert info["instance"].shape == (48, 48) and info["instance"].dtype == np.uint16
    box = info["target_box"]
    assert box.shape == (7,)
    assert gt.reward(box) == pytest.approx(-1e-3 + 1.0 / 0.5 + 0.5)  # IoU 1
    assert gt.reward(None) == pytest.approx(-1e-3)
    far = box.copy()
    far[0] += 10.0
    assert gt.reward(far) == pytest.approx(-1e-3)
    # A detector that returns the truth ends the first step with the found reward.
    cheat = aos.Env(width=48, height=48, detector=lambda obs: box)
    cheat.reset(room=2, seed=1, target="Statue")
    _, reward, terminated, truncated, _ = cheat.step("RotateLeft")
    assert terminated and not truncated and reward == pytest.approx(2.499)
    # Without a success the episode is truncated at max_steps with -1.
    blind = aos.Env(width=16, height=16, detector=lambda obs: None, max_steps=3)
    blind.reset(room=2, seed=1, target="Statue")
    rewards = [blind.step("RotateLeft")[1:4] for _ in range(3)]
    assert [r[2] for r in rewards] == [False, False, True]
    assert rewards[-1][0] == pytest.approx(-1.001)
    with pytest.raises(ValueError, match=r"the episode has ended \(truncated\); call reset"):
        blind.step("RotateLeft")


def test_reset_from_a_benchmark_sample(tiny_benchmark):
    bench = aos.Benchmark(tiny_benchmark)
    sample = bench.split("test")[0]
    env = aos.Env(width=32, height=32, benchmark=tiny_benchmark)
    obs, _ = env.reset(sample=sample.id)
    p = sample.start
    np.testing.assert_allclose(obs["pose"], [p.x, p.z, p.yaw_deg, p.horizon_deg])
    assert obs["target"] == sample.target
    for action in sample.oracle_actions:
        obs, _, _, _, info = env.step(action)
        assert info["success"]


@pytest.mark.parametrize("kwargs, message", [
    (dict(room=0, seed=0, target="Box"), "room: must be in 1..30, got 0"),
    (dict(room=3, seed=0, target="Foo"), "target: unknown category 'Foo'"),
    (dict(room=3, seed=0, target="Box", start=(0, 0, 0, 0)), "start pose (0, 0) is not free"),
    (dict(room=3, seed=0, target="Box", start=(1, 1, 0, 45)), "start horizon_deg must be -30, 0, 30 or 60, got 45"),
    (dict(room=3, seed=0, target="Box", start="1,1,nan,0"), "start: expected four finite numbers"),
])
def test_bad_reset_is_a_value_error_with_the_clis_message(kwargs, message):
    with pytest.raises(ValueError) as e:
        aos.Env(width=16, height=16).reset(**kwargs)
    assert message in str(e.value)


def test_bad_action_size_and_order_are_value_errors():
    env = aos.Env(width=16, height=16)
    with pytest.raises(ValueError, match="call reset"):
        env.step(0)
    env.reset(room=1, seed=0, target="Box")
    with pytest.raises(ValueError, match="unknown action 'Jump'"):
        env.step("Jump")
    with pytest.raises(ValueError, match="must be 0..7"):
        env.step(8)
    with pytest.raises(ValueError, match="width/height must be in 8..4096"):
        aos.Env(width=4, height=16)
    with pytest.raises(FileNotFoundError, match="samples.jsonl: cannot open for reading"):
        aos.Benchmark("/no/such/folder")


def test_threads_step_environments_in_parallel_with_the_same_results():
    def run(env, out):
        env.reset(room=9, seed=5, target="Box")
        for k in range(40):
            out.append(env.step(k % 8)[0]["rgb"].tobytes())

    sequential = []
    run(aos.Env(width=64, height=64), sequential)
    outs = [[], []]
    threads = [threading.Thread(target=run, args=(aos.Env(width=64, height=64), o)) for o in outs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert outs[0] == sequential and outs[1] == sequential


def test_world_two_is_another_world_and_a_bad_world_is_refused():
    def frame(world):
        env = aos.Env(width=64, height=48, copy=True, world=world)
        assert env.world == (world or 1)
        obs = env.reset(room=9, seed=3, target="Statue", start=None)[0]
        return obs["rgb"].tobytes() + obs["depth"].tobytes()

    assert frame(2) == frame(2)  # the same seed, the same noisy bytes
    assert frame(2) != frame(1)
    assert frame(None) == frame(1)
    with pytest.raises(ValueError, match="world: must be 1 or 2"):
        aos.Env(world=3)
