"""AOS from Python: the simulator as a Gymnasium-style environment, the benchmark's
samples, the exact 3D IoU, the paper's metrics and the shipped learned agent.

See docs/python.md. The heavy lifting is C++ (aos._core); frames are NumPy views of the
simulator's own buffers, and the GIL is released while a scene is built or a frame rendered.
"""

import os

import numpy as np

from . import _core
from ._core import ACTIONS, TARGETS, AgentPose, Benchmark, Sample, box_corners, methods

__all__ = ["ACTIONS", "SPLIT_ROOMS", "TARGETS", "AgentPose", "Benchmark", "Detector", "Env", "Planner", "Sample",
           "Tracker", "VectorEnv", "box_corners", "iou", "methods", "metrics", "model_path", "models_dir", "spaces"]

SUCCESS_IOU = 0.25  # paper Eq. (1): R_a = IoU / 0.5 + 0.5 above this


def models_dir(folder=None):
    """The folder of the shipped models: `folder` when given; else ./models when it exists
    (the source tree), else $AOS_MODELS, else the installed package's aos/models (pip)."""
    if folder is not None:
        return os.fspath(folder)
    candidates = ["models", os.environ.get("AOS_MODELS"), os.path.join(os.path.dirname(__file__), "models")]
    for c in candidates:
        if c and os.path.isfile(os.path.join(c, "detector.json")):
            return c
    return "models"


def model_path(name="detector.json", folder=None):
    """A shipped model file by name ("detector.json", "planner.bin", "lambda/lambda_1e-2.bin")."""
    return os.path.join(models_dir(folder), name)


class Detector(_core.Detector):
    """The shipped learned detector and stop controller (docs/python.md, "Learned agent");
    model=None reads model_path("detector.json")."""

    def __init__(self, model=None):
        super().__init__(os.fspath(model) if model is not None else model_path("detector.json"))


class Tracker(_core.Tracker):
    """The tracked stop (docs/python.md, "Learned agent"): the target tracked and fused
    across a search's frames. detector_model=None reads model_path("detector.json"),
    track_model=None the track.json beside it."""

    def __init__(self, detector_model=None, track_model=None):
        detector_model = os.fspath(detector_model) if detector_model is not None else model_path("detector.json")
        if track_model is None:
            track_model = os.path.join(os.path.dirname(detector_model), "track.json")
        super().__init__(detector_model, os.fspath(track_model))


class Planner(_core.Planner):
    """The shipped learned planner (docs/python.md, "Learned agent"); model=None reads
    model_path("planner.bin"), detector_model=None the detector beside it."""

    def __init__(self, model=None, detector_model=None, greedy=False):
        model = os.fspath(model) if model is not None else model_path("planner.bin")
        if detector_model is None:
            beside = os.path.join(os.path.dirname(model), "detector.json")
            detector_model = beside if os.path.isfile(beside) else model_path("detector.json")
        super().__init__(model, os.fspath(detector_model), greedy)

    @staticmethod
    def from_method(method, models=None, greedy=False):
        """The planner of a named method (aos.methods(); aos_eval --method) from the models folder."""
        return _core.Planner.from_method(method, models_dir(models), greedy)


def iou(box_a, box_b, method="exact"):
    """IoU of two boxes, or of N pairs (one box against many broadcasts).

    A box is 7 floats (cx, cy, cz, sx, sy, sz, yaw: metres, radians about +y), 10 floats
    (centre, size, quaternion w, x, y, z) or 8 x 3 corners in pytorch3d's order; a batch
    stacks them: (N, 7), (N, 10) or (N, 8, 3). method: "exact" (the default, every value
    the exact IoU rounded once) or "fast" (double precision, 1e-9 of exact). Returns a
    float for one pair, else an (N,) array.
    """
    return _core.iou(box_a, box_b, method)


def metrics(episodes, budgets=(10, 30)):
    """The paper's metrics of an episode log, as `aos_iou --episodes` computes them.

    episodes: a path to a log written by `aos_eval --episodes`, or its text. Every IoU is
    rescored exactly first. Returns {T: {"all"|"easy"|"moderate"|"hard": {"episodes",
    "R", "MIoU", "MEL", "SPL", "stop_error_rate", and "<name>_ci" 95% intervals}}} with
    R, MIoU, SPL and the stop error rate in percent.
    """
    if isinstance(episodes, (str, os.PathLike)) and os.path.exists(episodes):
        path = os.fspath(episodes)
        with open(path) as f:
            return _core.metrics_of_log(f.read(), path, list(budgets))
    if isinstance(episodes, os.PathLike) or (isinstance(episodes, str) and "\n" not in episodes and
                                              not episodes.lstrip().startswith("{")):
        raise FileNotFoundError(f"{os.fspath(episodes)}: cannot open for reading")
    return _core.metrics_of_log(episodes, "episodes", list(budgets))


class _Box:
    """A plain stand-in for gymnasium.spaces.Box when gymnasium is not installed."""

    def __contains__(self, x):
        return self.contains(x)

    def __init__(self, low, high, shape, dtype):
        self.low, self.high, self.shape, self.dtype = low, high, tuple(shape), np.dtype(dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and x.dtype == self.dtype and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"


class _Discrete:
    def __init__(self, n):
        self.n = n
        self.shape, self.dtype = (), np.dtype(np.int64)
        self._rng = None

    def contains(self, x):
        return isinstance(x, (int, np.integer)) and 0 <= int(x) < self.n

    def __contains__(self, x):
        return self.contains(x)

    def seed(self, seed=None):
        """Seeds sample() as gymnasium.spaces.Discrete.seed does; returns [seed]."""
        self._rng = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        if self._rng is None:
            self._rng = np.random.default_rng()
        return self._rng

    def sample(self, mask=None):
        if mask is not None:
            allowed = np.flatnonzero(np.asarray(mask, dtype=np.int8))
            return np.int64(allowed[self.np_random.integers(len(allowed))]) if len(allowed) else np.int64(0)
        return np.int64(self.np_random.integers(self.n))

    def __repr__(self):
        return f"Discrete({self.n})"


class _Dict(dict):
    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.keys() and all(s.contains(x[k]) for k, s in self.items())

    def __contains__(self, x):
        return self.contains(x)


class _Text:
    def __init__(self, values):
        self.values = tuple(values)

    def contains(self, x):
        return isinstance(x, str) and x in self.values

    def __repr__(self):
        return f"Text({self.values})"


def spaces(width=300, height=300):
    """(action_space, observation_space) in Gymnasium's terms: gymnasium.spaces objects
    when gymnasium is installed, plain objects with the same fields and contains() if not."""
    try:
        import gymnasium.spaces as gs
        box, discrete, dict_space = gs.Box, gs.Discrete, gs.Dict
        text = lambda values: gs.Text(max_length=max(len(v) for v in values))  # noqa: E731
    except ImportError:
        box, discrete, dict_space, text = _Box, _Discrete, _Dict, _Text
    inf = np.inf
    observation = dict_space({
        "rgb": box(0, 255, (height, width, 3), np.uint8),
        "depth": box(0.0, inf, (height, width), np.float32),
        "pose": box(-inf, inf, (4,), np.float64),
        "intrinsics": box(-inf, inf, (3, 3), np.float64),
        "camera_pose": box(-inf, inf, (4, 4), np.float64),
        "target": text(TARGETS),
    })
    return discrete(len(ACTIONS)), observation


# Rooms of each split (configs/benchmark.yaml: train 1-20, val 21-25, test 26-30).
SPLIT_ROOMS = {"train": tuple(range(1, 21)), "val": tuple(range(21, 26)), "test": tuple(range(26, 31))}

try:  # With gymnasium installed, Env is a gymnasium.Env (check_env, wrappers, make("AOS-v0")).
    import gymnasium as _gymnasium
    _EnvBase = _gymnasium.Env
except ImportError:
    _gymnasium = None
    _EnvBase = object


def _box_detector(detector):
    """detector= of Env and VectorEnv as a callable obs -> box or None."""
    if isinstance(detector, _core.Detector):
        native = detector
        return lambda obs: native.detect(obs)[0]
    if detector is not None and not callable(detector):
        raise ValueError("detector: must be callable (observation -> box or None) or an aos.Detector")
    return detector


def _episode_source(split):
    """(rooms, None) for a split's name, (None, samples) for a Benchmark or a list of Samples."""
    if isinstance(split, str):
        if split not in SPLIT_ROOMS:
            raise ValueError(f"split: must be 'train', 'val', 'test', an aos.Benchmark or a list of Samples, "
                             f"got {split!r}")
        return SPLIT_ROOMS[split], None
    samples = list(split)
    if not samples or not all(isinstance(x, Sample) for x in samples):
        raise ValueError("split: an aos.Benchmark or a list of Samples must hold at least one Sample")
    return None, samples


def _draw_episode(rng, rooms, samples):
    """(room, scene seed, target, start or None, sample id or None) drawn by rng."""
    if samples is not None:
        s = samples[int(rng.integers(len(samples)))]
        return s.room, s.seed, s.target, s.start, s.id
    room = rooms[int(rng.integers(len(rooms)))]
    scene_seed = int(rng.integers(0, 2**31))
    target = TARGETS[int(rng.integers(len(TARGETS)))]
    return room, scene_seed, target, None, None


class Env(_EnvBase):
    """The simulator with Gymnasium's reset/step contract (docs/python.md).

    Env(width=300, height=300, hfov_deg=90, detector=None, ground_truth=False, copy=False,
        max_steps=100, cost_weight=1e-3, benchmark=None, split="train", render_mode="rgb_array",
        world=None)

    world: 1 (the original) or 2 (light, shadows, sensor noise, clutter; docs/simulator.md);
    None takes the benchmark's world (benchmark=), else 1. A world that disagrees with the
    benchmark's is an error.

    - reset(*, seed=None, options=None) -> (obs, info): a random episode (room, scene seed,
      target; the start pose the scene seed's) drawn from split= (the rooms of "train",
      "val" or "test", or the samples of an aos.Benchmark or a list of Samples) by the
      Env's own generator np_random, seeded by seed= as Gymnasium defines it. options may
      name the episode instead: {"room", "seed" (the scene's), "target", "start"} or
      {"sample": Sample or id}.
    - reset(room=, seed=, target=, start=None) or reset(sample=Sample or id): the keyword
      forms; with room= or sample= given, seed= is the scene seed (not the generator's).
    - step(action) -> (obs, reward, terminated, truncated, info); action an index 0..7 or a
      name ("MoveAhead", ...). After terminated or truncated, step() raises until reset().
    obs: {"rgb" (H, W, 3) uint8, "depth" (H, W) float32 metres (0 = nothing), "pose"
    [x, z, yaw_deg, horizon_deg], "intrinsics" 3 x 3 K, "camera_pose" 4 x 4 X_WC, "target"}.
    With copy=False (the default) rgb and depth are views of the simulator's buffers: valid
    until the next step() or reset() of this Env, which overwrite them; copy=True returns
    copies. info: "collided" (a refused move), "failed" (a refused look), "success" (the
    action was done), "step"; reset's info also "room", "scene_seed", "target" and
    "sample_id" (None unless a sample); with ground_truth=True also "instance" (H, W)
    uint16 ids and "target_box" (7 floats), for training labels only.

    Reward (paper Eq. 1-2) needs a prediction: with detector= (a callable obs -> box or
    None, or an aos.Detector) each step scores the detector's box on the new frame:
    r = cost_weight * (-1) + (IoU / 0.5 + 0.5 if IoU > 0.25, ending the episode), and -1
    more when max_steps is reached (truncated). Without a detector r is the step cost alone
    and terminated stays False; env.reward(box) scores any box at the current step.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    spec = None

    def __init__(self, width=300, height=300, hfov_deg=90.0, detector=None, ground_truth=False, copy=False,
                 max_steps=100, cost_weight=1e-3, benchmark=None, split="train", render_mode="rgb_array",
                 world=None):
        if max_steps < 1:
            raise ValueError(f"max_steps: must be >= 1, got {max_steps}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: must be None or 'rgb_array' (no window is offered), got {render_mode!r}")
        bench = Benchmark(benchmark) if isinstance(benchmark, (str, os.PathLike)) else benchmark
        if isinstance(split, Benchmark) and bench is None:
            bench = split
        bench_world = bench.world if bench is not None else None
        if world is None:
            world = bench_world if bench_world is not None else 1
        if world not in (1, 2):
            raise ValueError(f"world: must be 1 or 2, got {world!r}")
        if bench_world is not None and world != bench_world:
            raise ValueError(f"world: {world}, but the benchmark {bench.dir} is world {bench_world}")
        self.world = int(world)
        self._sim = _core.Simulator(width, height, hfov_deg, self.world)
        self.width, self.height = width, height
        self.ground_truth, self.copy = bool(ground_truth), bool(copy)
        self.max_steps, self.cost_weight = int(max_steps), float(cost_weight)
        self.render_mode = render_mode
        self._detector = _box_detector(detector)
        self._benchmark = bench if benchmark is not None else None
        self._rooms, self._samples = _episode_source(split)
        self.action_space, self.observation_space = spaces(width, height)
        self._np_random = None
        self._t = 0
        self._ended = None  # None before the first reset, then False, "terminated" or "truncated"

    # -- Gymnasium API ------------------------------------------------------------------
    @property
    def np_random(self):
        """The generator of random episodes (numpy Generator), seeded by reset(seed=)."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    @np_random.setter
    def np_random(self, value):
        self._np_random = value

    @property
    def unwrapped(self):
        return self

    def reset(self, *, seed=None, options=None, room=None, target=None, start=None, sample=None):
        options = dict(options or {})
        unknown = set(options) - {"room", "seed", "target", "start", "sample"}
        if unknown:
            raise ValueError(f"options: unknown key(s) {sorted(unknown)} (room, seed, target, start, sample)")
        named = room is not None or sample is not None or target is not None or start is not None
        scene_seed = None
        if named:  # the keyword form: seed= is the scene's
            scene_seed = seed
        elif seed is not None:
            self._np_random = np.random.default_rng(seed)
        if options:
            if named:
                raise ValueError("reset: name the episode either by keywords or by options=, not both")
            room, scene_seed = options.get("room"), options.get("seed")
            target, start, sample = options.get("target"), options.get("start"), options.get("sample")
        sample_id = None
        if sample is not None:
            if isinstance(sample, str):
                if self._benchmark is None:
                    raise ValueError("sample: an id needs Env(benchmark=DIR)")
                sample = self._benchmark.sample(sample)
            if room is not None or target is not None or start is not None:
                raise ValueError("reset: give either sample= or room=/seed=/target=/start=, not both")
            room, scene_seed, target, start, sample_id = sample.room, sample.seed, sample.target, sample.start, sample.id
        elif room is None and target is None and start is None and scene_seed is None:
            room, scene_seed, target, start, sample_id = self._random_episode()
        if room is None or target is None:
            raise ValueError("reset: room= and target= are required together (or sample=, or neither)")
        scene_seed = 0 if scene_seed is None else scene_seed
        if isinstance(start, str):
            start = _core.parse_start(start)
        elif start is not None and not isinstance(start, AgentPose):
            x, z, yaw, horizon = start
            if int(horizon) != horizon:
                raise ValueError(f"start: horizon_deg must be a whole number of degrees, got {horizon}")
            start = AgentPose(float(x), float(z), float(yaw), int(horizon))
        self._sim.reset(int(room), int(scene_seed), str(target), start)
        self._t = 0
        self._ended = False
        info = self._info(True, False, False)
        info.update(room=int(room), scene_seed=int(scene_seed), target=str(target), sample_id=sample_id)
        return self._observation(), info

    def _random_episode(self):
        return _draw_episode(self.np_random, self._rooms, self._samples)

    def step(self, action):
        if self._ended is None:
            raise ValueError("step: call reset() first")
        if self._ended:
            raise ValueError(f"step: the episode has ended ({self._ended}); call reset()")
        index = _core.action_index(action) if isinstance(action, str) else action
        if not isinstance(index, (int, np.integer)):
            raise ValueError(f"action: must be an index 0..7 or an action name, got {action!r}")
        success, collided, failed = self._sim.step(int(index))
        self._t += 1
        obs = self._observation()
        reward, terminated = -self.cost_weight, False
        if self._detector is not None:
            box = self._detector(obs)
            reward, terminated = self._score(box)
        truncated = not terminated and self._t >= self.max_steps
        if truncated and self._detector is not None:
            reward -= 1.0
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
        info = self._info(success, collided, failed)
        return obs, float(reward), bool(terminated), bool(truncated), info

    def reward(self, predicted_box):
        """Paper Eq. (1)-(2) for a box predicted at the current step (None: nothing found):
        -cost_weight, plus IoU / 0.5 + 0.5 if IoU > 0.25, plus -1 at max_steps otherwise."""
        r, found = self._score(predicted_box)
        if not found and self._t >= self.max_steps:
            r -= 1.0
        return r

    def render(self):
        """The current RGB frame (a copy) with render_mode "rgb_array"; None without a render mode."""
        if self.render_mode is None:
            return None
        return np.array(self._sim.rgb())

    def close(self):
        pass

    # -- helpers ------------------------------------------------------------------------
    @property
    def steps(self):
        return self._t

    def _score(self, box):
        if box is None:
            return -self.cost_weight, False
        value = _core.iou(box, self._sim.target_box_array(), "fast")
        if value > SUCCESS_IOU:
            return -self.cost_weight + value / 0.5 + 0.5, True
        return -self.cost_weight, False

    def _observation(self):
        rgb, depth = self._sim.rgb(), self._sim.depth()
        if self.copy:
            rgb, depth = rgb.copy(), depth.copy()
        p = self._sim.pose()
        return {"rgb": rgb, "depth": depth, "pose": np.array([p.x, p.z, p.yaw_deg, float(p.horizon_deg)]),
                "intrinsics": self._sim.intrinsics(), "camera_pose": self._sim.camera_pose(),
                "target": self._sim.target()}

    def _info(self, success, collided, failed):
        info = {"success": bool(success), "collided": bool(collided), "failed": bool(failed), "step": self._t}
        if self.ground_truth:
            instance = self._sim.instance()
            info["instance"] = instance.copy() if self.copy else instance
            info["target_box"] = self._sim.target_box_array()
        return info


class VectorEnv:
    """num_envs simulators stepped together in C++ threads, Gymnasium 1.x's vector API.

    VectorEnv(num_envs, width=300, height=300, hfov_deg=90, threads=None, split="train",
              detector=None, max_steps=100, cost_weight=1e-3, ground_truth=False, copy=False)

    - reset(*, seed=None, options=None) -> (obs, infos): every sub-environment draws a random
      episode from split= (as aos.Env does) with its own generator; seed=S seeds
      sub-environment i with S + i (a list gives one seed each). options={"reset_mask":
      (N,) bool} resets only those.
    - step(actions) -> (obs, rewards, terminated, truncated, infos), arrays of num_envs.
      Autoreset is Gymnasium's next-step mode: a sub-environment that ended at one step is
      reset by the next step() call (its action ignored; reward 0, not terminated nor
      truncated), and steps normally after that.
    obs: "rgb" (N, H, W, 3) uint8 and "depth" (N, H, W) float32 (read-only views of the
    native batch buffers, overwritten by the next step() unless copy=True), "pose" (N, 4),
    "intrinsics" (N, 3, 3), "camera_pose" (N, 4, 4), "target" (a tuple of N names). infos:
    "success", "collided", "failed", "step" (N,) arrays, each with its "_<key>" mask, and
    at reset "room", "scene_seed" and "target"; with ground_truth=True also "instance"
    (N, H, W) and "target_box" (N, 7). world= as aos.Env's (split=Benchmark gives its world).
    The GIL is released while the environments step;
    results do not depend on threads (default: os.cpu_count()).

    detector=: a callable obs -> box or None, or an aos.Detector, called on each
    sub-environment's observation after every step; rewards are then the paper's Eq. 1-2
    as aos.Env computes them (success ends the episode, -1 more at max_steps).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": "NextStep"}

    def __init__(self, num_envs, width=300, height=300, hfov_deg=90.0, threads=None, split="train", detector=None,
                 max_steps=100, cost_weight=1e-3, ground_truth=False, copy=False, world=None):
        if max_steps < 1:
            raise ValueError(f"max_steps: must be >= 1, got {max_steps}")
        bench_world = split.world if isinstance(split, Benchmark) else None
        world = (bench_world or 1) if world is None else world
        if world not in (1, 2):
            raise ValueError(f"world: must be 1 or 2, got {world!r}")
        if bench_world is not None and world != bench_world:
            raise ValueError(f"world: {world}, but the benchmark {split.dir} is world {bench_world}")
        self.world = int(world)
        threads = (os.cpu_count() or 1) if threads is None else threads
        self._batch = _core.SimulatorBatch(int(num_envs), width, height, hfov_deg, int(threads), bool(ground_truth),
                                           self.world)
        self.num_envs, self.width, self.height = int(num_envs), width, height
        self.max_steps, self.cost_weight = int(max_steps), float(cost_weight)
        self.ground_truth, self.copy = bool(ground_truth), bool(copy)
        self._detector = _box_detector(detector)
        self._rooms, self._samples = _episode_source(split)
        self.single_action_space, self.single_observation_space = spaces(width, height)
        self.action_space = _multi_discrete(self.num_envs)
        self.render_mode = "rgb_array"
        self._rngs = [None] * self.num_envs
        self._t = np.zeros(self.num_envs, np.int64)
        self._ended = np.zeros(self.num_envs, bool)
        self._started = False
        self._intrinsics = np.broadcast_to(self._batch.intrinsics(), (self.num_envs, 3, 3))

    @property
    def threads(self):
        return self._batch.threads

    def _rng(self, i):
        if self._rngs[i] is None:
            self._rngs[i] = np.random.default_rng()
        return self._rngs[i]

    def _reset_some(self, which):
        episodes = [_draw_episode(self._rng(i), self._rooms, self._samples) for i in which]
        self._batch.reset(list(which), [e[0] for e in episodes], [int(e[1]) for e in episodes],
                          [e[2] for e in episodes], [e[3] for e in episodes])
        self._t[which] = 0
        return episodes

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected one int or {self.num_envs} seeds, got {len(seeds)}")
            self._rngs = [np.random.default_rng(s) for s in seeds]
        options = dict(options or {})
        unknown = set(options) - {"reset_mask"}
        if unknown:
            raise ValueError(f"options: unknown key(s) {sorted(unknown)} (reset_mask)")
        mask = np.ones(self.num_envs, bool) if "reset_mask" not in options else np.asarray(options["reset_mask"], bool)
        if mask.shape != (self.num_envs,):
            raise ValueError(f"options: reset_mask must have shape ({self.num_envs},)")
        if not self._started and not mask.all():
            raise ValueError("options: the first reset must reset every sub-environment")
        which = np.flatnonzero(mask)
        episodes = self._reset_some(which)
        self._ended[which] = False
        self._started = True
        infos = self._infos(np.ones(self.num_envs, bool), np.zeros(self.num_envs, bool),
                            np.zeros(self.num_envs, bool), mask)
        for key, column in (("room", 0), ("scene_seed", 1), ("target", 2)):
            values = np.zeros(self.num_envs, np.int64) if column < 2 else np.array([""] * self.num_envs, object)
            values[which] = [e[column] for e in episodes]
            infos[key], infos["_" + key] = values, mask.copy()
        return self._observation(), infos

    def step(self, actions):
        if not self._started:
            raise ValueError("step: call reset() first")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or actions.dtype.kind not in "iu":
            raise ValueError(f"actions: expected {self.num_envs} integer actions 0..7, got {actions!r}")
        # Kept lean (a few microseconds a call): small NumPy operations dominate the Python
        # side of a batch step. The native step checks the range of every action.
        resetting = self._ended
        success, collided, failed = self._batch.step(actions, resetting)
        if resetting.any():
            self._reset_some(np.flatnonzero(resetting))
            success |= resetting
            self._t[~resetting] += 1
            rewards = np.where(resetting, 0.0, -self.cost_weight)
        else:
            self._t += 1
            rewards = np.full(self.num_envs, -self.cost_weight)
        obs = self._observation()
        terminated = np.zeros(self.num_envs, bool)
        truncated = self._t >= self.max_steps  # 0 just after a reset, so never then
        if self._detector is not None:
            live = np.flatnonzero(~resetting)
            boxes = [self._detector(self._single(obs, i)) for i in live]
            targets = self._batch.target_boxes()
            for i, box in zip(live, boxes):
                if box is not None:
                    value = _core.iou(box, targets[i], "fast")
                    if value > SUCCESS_IOU:
                        rewards[i] += value / 0.5 + 0.5
                        terminated[i] = True
            truncated &= ~terminated
            rewards[truncated] -= 1.0
        self._ended = terminated | truncated
        infos = self._infos(success, collided, failed, np.ones(self.num_envs, bool))
        return obs, rewards, terminated, truncated, infos

    def close(self):
        pass

    def render(self):
        """The sub-environments' current RGB frames, (N, H, W, 3) uint8 (a copy)."""
        return np.array(self._batch.rgb())

    def _observation(self):
        rgb, depth = self._batch.rgb(), self._batch.depth()
        if self.copy:
            rgb, depth = rgb.copy(), depth.copy()
        return {"rgb": rgb, "depth": depth, "pose": self._batch.poses(), "intrinsics": self._intrinsics.copy(),
                "camera_pose": self._batch.camera_poses(), "target": tuple(self._batch.targets())}

    @staticmethod
    def _single(obs, i):
        return {"rgb": obs["rgb"][i], "depth": obs["depth"][i], "pose": obs["pose"][i],
                "intrinsics": obs["intrinsics"][i], "camera_pose": obs["camera_pose"][i], "target": obs["target"][i]}

    def _infos(self, success, collided, failed, mask):
        infos = {}
        for key, value in (("success", success), ("collided", collided), ("failed", failed),
                           ("step", self._t.copy())):
            infos[key], infos["_" + key] = np.asarray(value), mask.copy()
        if self.ground_truth:
            instance = self._batch.instance()
            infos["instance"], infos["_instance"] = (instance.copy() if self.copy else instance), mask.copy()
            infos["target_box"], infos["_target_box"] = self._batch.target_boxes(), mask.copy()
        return infos


class _MultiDiscrete:
    """A plain stand-in for gymnasium.spaces.MultiDiscrete([8] * n)."""

    def __init__(self, n):
        self.nvec = np.full(n, len(ACTIONS), np.int64)
        self.shape, self.dtype = (n,), np.dtype(np.int64)
        self._rng = None

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self, mask=None):
        if self._rng is None:
            self._rng = np.random.default_rng()
        return self._rng.integers(0, self.nvec, dtype=np.int64)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and np.issubdtype(x.dtype, np.integer) and bool(((x >= 0) & (x < self.nvec)).all())

    def __contains__(self, x):
        return self.contains(x)


def _multi_discrete(n):
    if _gymnasium is not None:
        return _gymnasium.spaces.MultiDiscrete([len(ACTIONS)] * n)
    return _MultiDiscrete(n)

if _gymnasium is not None and "AOS-v0" not in _gymnasium.registry:
    _gymnasium.register(id="AOS-v0", entry_point="aos:Env")
