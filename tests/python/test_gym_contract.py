"""aos.Env against Gymnasium's contract: what gymnasium.utils.env_checker.check_env checks
(reset's seeding and return types, options, observations in the space, step determinism,
render and close), and what it cannot check generically (episodes drawn from the split's
rooms, the end of an episode). gymnasium itself is not packaged in Debian: where it is
importable the real check_env runs too."""
import copy

import numpy as np
import pytest

import aos


def small(**kwargs):
    return aos.Env(width=32, height=24, **kwargs)


def same(a, b):
    """Exact equality of observations / infos (dicts of arrays, numbers and strings)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return type(a) is type(b) and a == b


def snapshot(obs):
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in obs.items()}


def test_reset_without_arguments_draws_a_random_episode_from_the_train_rooms():
    env = small()
    env.reset(seed=1)  # Gymnasium: later resets without a seed go on from this stream, so the draws are fixed
    rooms, targets = set(), set()
    for _ in range(40):
        obs, info = env.reset()
        assert env.observation_space.contains(obs) and isinstance(info, dict)
        assert info["room"] in aos.SPLIT_ROOMS["train"] and obs["target"] == info["target"]
        rooms.add(info["room"])
        targets.add(info["target"])
    assert len(rooms) > 10 and targets == set(aos.TARGETS)
    for split in ("val", "test"):
        env = small(split=split)
        assert {env.reset()[1]["room"] for _ in range(15)} <= set(aos.SPLIT_ROOMS[split])


def test_same_seed_same_bytes_different_seeds_different_episodes():
    a, b = small(), small()
    oa, ia = a.reset(seed=123)
    ob, ib = b.reset(seed=123)
    assert same(oa, ob) and same(ia, ib)
    # The generator goes on from the seed: the next unseeded episodes agree too.
    for _ in range(3):
        oa, ia = a.reset()
        ob, ib = b.reset()
        assert same(oa, ob) and same(ia, ib)
    episodes = {tuple(small().reset(seed=s)[1][k] for k in ("room", "scene_seed", "target")) for s in range(8)}
    assert len(episodes) == 8


def test_the_generator_is_gymnasiums_np_random():
    env = small()
    env.reset(seed=123)
    first = copy.deepcopy(env.np_random)
    assert isinstance(env.np_random, np.random.Generator) and env.unwrapped is env
    env.reset()
    env.reset(seed=123)
    assert env.np_random.bit_generator.state == first.bit_generator.state
    env.reset(seed=456)
    assert env.np_random.bit_generator.state != first.bit_generator.state
    # Stepping does not draw from it (check_step_determinism).
    env.reset(seed=7)
    before = copy.deepcopy(env.np_random.bit_generator.state)
    env.step(0)
    assert env.np_random.bit_generator.state == before


def test_step_is_deterministic_after_a_seeded_reset():
    env = small()
    env.action_space.seed(123)
    action = env.action_space.sample()
    env.reset(seed=123)
    first = env.step(action)
    first = (snapshot(first[0]),) + first[1:]
    env.reset(seed=123)
    second = env.step(action)
    assert same(first[0], second[0]) and first[1:] == second[1:]
    assert second[3] is False  # not truncated after one step


def test_action_space_sampling_is_deterministic_after_seeding():
    env = small()
    env.action_space.seed(5)
    a = [env.action_space.sample() for _ in range(20)]
    env.action_space.seed(5)
    assert a == [env.action_space.sample() for _ in range(20)]
    assert all(env.action_space.contains(x) for x in a) and len(set(int(x) for x in a)) > 3


def test_options_name_the_episode_and_unknown_keys_are_refused(tiny_benchmark):
    env = small()
    obs, info = env.reset(options={})
    assert env.observation_space.contains(obs)
    _, info = env.reset(seed=1, options={"room": 7, "seed": 3, "target": "Box"})
    assert (info["room"], info["scene_seed"], info["target"]) == (7, 3, "Box")
    keyword = small()
    assert same(keyword.reset(room=7, seed=3, target="Box")[0], env.reset(options={"room": 7, "seed": 3,
                                                                                     "target": "Box"})[0])
    bench = aos.Benchmark(tiny_benchmark)
    sample = bench.split("val")[1]
    _, info = env.reset(options={"sample": sample})
    assert info["sample_id"] == sample.id and info["room"] == sample.room
    with pytest.raises(ValueError, match=r"options: unknown key\(s\) \['rooms'\]"):
        env.reset(options={"rooms": 3})
    with pytest.raises(ValueError, match="by keywords or by options=, not both"):
        env.reset(room=3, target="Box", options={"room": 4})
    with pytest.raises(ValueError, match="room= and target= are required together"):
        env.reset(room=3)


def test_episodes_from_a_benchmark_are_its_samples(tiny_benchmark):
    bench = aos.Benchmark(tiny_benchmark)
    env = small(split=bench.split("test"))
    ids = {s.id for s in bench.split("test")}
    seen = set()
    for s in range(12):
        _, info = env.reset(seed=s)
        assert info["sample_id"] in ids
        seen.add(info["sample_id"])
    assert len(seen) > 1
    sample = bench.sample(info["sample_id"])
    assert (info["room"], info["scene_seed"], info["target"]) == (sample.room, sample.seed, sample.target)
    assert env.unwrapped._sim.pose().x == pytest.approx(sample.start.x)
    with pytest.raises(ValueError, match="split: must be 'train', 'val', 'test'"):
        small(split="holdout")
    with pytest.raises(ValueError, match="must hold at least one Sample"):
        small(split=[])


def test_reset_after_termination_and_truncation_and_no_step_after_the_end():
    truth = small(ground_truth=True)
    truth.reset(seed=2)
    box = truth._sim.target_box_array()
    env = small(detector=lambda obs: box)
    env.reset(seed=2)
    _, _, terminated, truncated, _ = env.step(0)
    assert terminated and not truncated
    with pytest.raises(ValueError, match=r"the episode has ended \(terminated\); call reset"):
        env.step(0)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    short = small(max_steps=2)
    short.reset(seed=4)
    assert short.step(1)[3] is False and short.step(1)[3] is True
    with pytest.raises(ValueError, match=r"\(truncated\)"):
        short.step(1)
    short.reset()
    assert short.step(1)[3] is False
    with pytest.raises(ValueError, match=r"call reset\(\) first"):
        small().step(0)


def test_every_observation_and_action_is_in_its_space():
    env = small()
    obs, _ = env.reset(seed=11)
    for k in range(30):
        assert env.observation_space.contains(obs), k
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert isinstance(reward, float) and isinstance(info, dict)
    for name in ("rgb", "depth", "pose", "intrinsics", "camera_pose"):
        assert obs[name].dtype == env.observation_space[name].dtype
        assert obs[name].shape == env.observation_space[name].shape


def test_render_modes_and_close():
    env = small()
    assert env.render_mode == "rgb_array" and env.metadata["render_modes"] == ["rgb_array"]
    obs, _ = env.reset(seed=1)
    frame = env.render()
    assert frame.shape == (24, 32, 3) and frame.dtype == np.uint8 and np.array_equal(frame, obs["rgb"])
    assert small(render_mode=None).render() is None
    with pytest.raises(ValueError, match="render_mode: must be None or 'rgb_array'"):
        small(render_mode="human")
    env.close()
    env.close()  # closing twice is allowed


def test_gymnasiums_own_checker_when_installed():
    gymnasium = pytest.importorskip("gymnasium", reason="gymnasium is not installed (not packaged in Debian)")
    from gymnasium.utils.env_checker import check_env
    check_env(small(), skip_render_check=False)
    env = gymnasium.make("AOS-v0", width=32, height=24)
    check_env(env.unwrapped)


def test_split_rooms_are_the_benchmark_configs(source_dir):
    import os
    import re
    text = open(os.path.join(source_dir, "configs", "benchmark.yaml")).read()
    for split, rooms in aos.SPLIT_ROOMS.items():
        first, last = map(int, re.search(split + r":\s*\{rooms: \[(\d+), (\d+)\]", text).groups())
        assert rooms == tuple(range(first, last + 1)), split
