"""aos.VectorEnv: N simulators stepped in C++ threads, Gymnasium 1.x's vector API with
next-step autoreset; each sub-environment is exactly the aos.Env with the same seed."""
import numpy as np
import pytest

import aos

W, H = 32, 24


def test_sub_environments_are_the_single_env_with_the_same_seed():
    vec = aos.VectorEnv(3, width=W, height=H, threads=2)
    obs, infos = vec.reset(seed=10)
    assert obs["rgb"].shape == (3, H, W, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (3, H, W) and obs["depth"].dtype == np.float32
    assert obs["pose"].shape == (3, 4) and obs["camera_pose"].shape == (3, 4, 4) and obs["intrinsics"].shape == (3, 3, 3)
    assert len(obs["target"]) == 3 and infos["_room"].all()
    singles = [aos.Env(width=W, height=H) for _ in range(3)]
    for i, env in enumerate(singles):
        o, info = env.reset(seed=10 + i)
        assert np.array_equal(o["rgb"], obs["rgb"][i]) and np.array_equal(o["depth"], obs["depth"][i])
        assert (info["room"], info["scene_seed"], info["target"]) == (infos["room"][i], infos["scene_seed"][i],
                                                                       infos["target"][i])
        assert np.array_equal(o["intrinsics"], obs["intrinsics"][i]) and o["target"] == obs["target"][i]
    rng = np.random.default_rng(0)
    for _ in range(12):
        actions = rng.integers(0, 8, 3)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(int(actions[i]))
            assert np.array_equal(o["rgb"], obs["rgb"][i]) and np.array_equal(o["pose"], obs["pose"][i])
            assert np.array_equal(o["camera_pose"], obs["camera_pose"][i])
            assert (r, te, tr) == (rewards[i], terminated[i], truncated[i])
            assert info["collided"] == infos["collided"][i] and info["step"] == infos["step"][i]


def test_results_do_not_depend_on_the_thread_count():
    # 80 rows: several of the renderer's row blocks, so that the frames split between
    # threads (the last few of a step) really are drawn in parts.
    w, h = 48, 80

    def run(threads):
        vec = aos.VectorEnv(4, width=w, height=h, threads=threads, ground_truth=True)
        obs, infos = vec.reset(seed=3)
        frames = [obs["rgb"].tobytes() + obs["depth"].tobytes() + infos["instance"].tobytes()]
        for k in range(15):
            obs, _, _, _, infos = vec.step(np.array([k % 8, (k + 3) % 8, 5, 0]))
            frames.append(obs["rgb"].tobytes() + obs["depth"].tobytes() + infos["instance"].tobytes())
        return frames
    one = run(1)
    assert one == run(2) and one == run(3)
    assert aos.VectorEnv(2, width=W, height=H, threads=2).threads == 2


def test_next_step_autoreset():
    vec = aos.VectorEnv(2, width=W, height=H, max_steps=2, threads=2)
    vec.reset(seed=5)
    single = aos.Env(width=W, height=H, max_steps=2)
    single.reset(seed=6)  # sub-environment 1
    assert vec.step(np.array([1, 1]))[3].tolist() == [False, False]
    obs, rewards, terminated, truncated, infos = vec.step(np.array([1, 1]))
    assert truncated.tolist() == [True, True] and not terminated.any()
    # The next step resets both (their actions ignored): reward 0, neither flag.
    obs, rewards, terminated, truncated, infos = vec.step(np.array([4, 4]))
    assert rewards.tolist() == [0.0, 0.0] and not terminated.any() and not truncated.any()
    assert infos["step"].tolist() == [0, 0]
    single.step(1), single.step(1)
    o, _ = single.reset()  # the same generator draws the same next episode
    assert np.array_equal(o["rgb"], obs["rgb"][1])
    obs, _, _, _, infos = vec.step(np.array([4, 4]))
    assert infos["step"].tolist() == [1, 1]


def test_the_paper_reward_with_a_detector_and_reset_masks():
    truth = aos.VectorEnv(2, width=W, height=H, ground_truth=True, threads=1)
    _, infos = truth.reset(seed=1)
    boxes = infos["target_box"]
    assert boxes.shape == (2, 7) and infos["instance"].shape == (2, H, W)
    # A detector that finds sub-environment 0's target only.
    vec = aos.VectorEnv(2, width=W, height=H, threads=2,
                        detector=lambda obs: boxes[0] if obs["target"] == infos["target"][0] else None)
    vec.reset(seed=1)
    same_target = infos["target"][0] == infos["target"][1]
    _, rewards, terminated, truncated, _ = vec.step(np.array([4, 4]))
    assert terminated[0] and rewards[0] == pytest.approx(-1e-3 + 1.0 / 0.5 + 0.5)
    if not same_target:
        assert not terminated[1] and rewards[1] == pytest.approx(-1e-3)
    # Only sub-environment 1 is reset: 0 keeps its frame.
    before = vec.step(np.array([0, 0]))[0]["rgb"][0].copy()  # 0 autoresets here
    after, infos2 = vec.reset(options={"reset_mask": np.array([False, True])})
    assert np.array_equal(after["rgb"][0], before) and infos2["_room"].tolist() == [False, True]


def test_bad_input_is_a_value_error():
    vec = aos.VectorEnv(2, width=W, height=H, threads=1)
    with pytest.raises(ValueError, match="call reset"):
        vec.step(np.array([0, 0]))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="expected 2 integer actions"):
        vec.step(np.array([0, 0, 0]))
    with pytest.raises(ValueError, match="must be 0..7"):
        vec.step(np.array([0, 8]))
    with pytest.raises(ValueError, match="num_envs: must be in 1..4096"):
        aos.VectorEnv(0)
    with pytest.raises(ValueError, match="threads: must be in 1..256"):
        aos.VectorEnv(2, width=W, height=H, threads=0)
    with pytest.raises(ValueError, match=r"options: unknown key\(s\) \['mask'\]"):
        vec.reset(options={"mask": [True, True]})
    with pytest.raises(ValueError, match="seed: expected one int or 2 seeds"):
        vec.reset(seed=[1, 2, 3])
    assert vec.action_space.contains(vec.action_space.sample())


def test_world_two_sub_environments_are_the_world_two_env_with_the_same_seed():
    vec = aos.VectorEnv(2, width=W, height=H, threads=2, world=2)
    assert vec.world == 2
    obs, _ = vec.reset(seed=3)
    singles = [aos.Env(width=W, height=H, world=2) for _ in range(2)]
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=3 + i)
        assert np.array_equal(o["rgb"], obs["rgb"][i]) and np.array_equal(o["depth"], obs["depth"][i])
    for step in range(6):
        actions = np.array([step % 8, (step + 3) % 8])
        obs = vec.step(actions)[0]
        for i, env in enumerate(singles):
            o = env.step(int(actions[i]))[0]
            assert np.array_equal(o["rgb"], obs["rgb"][i]) and np.array_equal(o["depth"], obs["depth"][i])
    with pytest.raises(ValueError, match="world: must be 1 or 2"):
        aos.VectorEnv(1, width=W, height=H, world=0)
