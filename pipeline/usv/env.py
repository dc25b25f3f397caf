"""A small USV simulator: constant speed, heading steered by the action, one stationary pole.

World (all lengths in metres, angles in radians inside the code, degrees at the action API):

* The pole sits at the origin. A start lies ``d`` metres from it at bearing ``beta``; the vessel
  starts facing the pole (optionally with heading noise); the goal lies on the far side of the
  pole, ``goal_distance`` (220 m) from the start along the start->pole line, optionally shifted
  sideways so that the pole is not always exactly on the straight path.
* Kinematics, one step of ``dt`` seconds: the action ``u`` is a commanded heading adjustment in
  degrees, clipped to (-30, +30). The heading follows it with a first-order lag of time constant
  ``tau``: within one step the heading moves by ``k * u`` with ``k = 1 - exp(-dt / tau)``
  (``dt = 1 s``, ``tau = 0.5 s`` gives ``k = 0.865``). The vessel then moves ``speed * dt`` metres
  along the mean of the old and the new heading (midpoint rule).
* Optional yaw-rate inertia (``yaw_time_constant = T > 0``, off by default): the command sets a
  desired yaw rate ``r_c = k * u / dt`` (the default model's turn per step, reached in steady
  state), and the yaw rate follows it as a first-order Nomoto model, ``T dr/dt + r = r_c``,
  integrated exactly over the step: ``r' = r_c + (r - r_c) e^(-dt/T)``, heading change
  ``r_c dt + (r - r_c) T (1 - e^(-dt/T))``; ``max_yaw_rate_deg`` (> 0) caps ``|r|`` (a minimum turning
  radius of ``speed / r_max``). The yaw rate starts at 0 and is not observed.
* Optional current (``current = (cx, cy)`` m/s, off by default): a uniform drift added to every
  step's displacement, the same in training and validation.
* Ending rules, checked on the straight segment travelled in the step (so a 5 m step cannot jump
  over the goal or the pole): *goal* -- the segment passes within ``goal_radius`` (10 m) of the
  goal: terminated; *collision* -- within ``collision_radius`` (3 m) of the pole: terminated;
  *out of bounds* -- further than ``bounds_radius`` (250 m) from the pole: terminated; *step cap*
  -- ``max_steps`` steps without any of the above: truncated.

Observation (flat ``Box`` of float32, documented layout; ``x = [I, r_goal, phi_goal]``):

* ``radar``: ``N*N`` pixels of the radar image ``I`` (row-major, ``N = radar_size``), then
  ``[r_goal / 100, sin(phi_goal), cos(phi_goal)]``. ``phi_goal`` is the goal's bearing relative
  to the heading (positive to port / left); it is given as (sin, cos) so that it has no jump at
  +-180 deg. The image is centred on the vessel and aligned with the heading: row 0 is
  ``radar_range`` metres ahead, the last row is ``radar_range`` metres astern, column 0 is
  ``radar_range`` metres to port. Each obstacle paints a Gaussian blob of width ``radar_blob``
  metres, intensity in [0, 1]; nothing beyond ``radar_range`` (Euclidean) is shown.
* ``positional``: ``[r_goal / 100, sin(phi_goal), cos(phi_goal), r_obs / 100, sin(phi_obs),
  cos(phi_obs)]``, the pole's relative polar position replacing the image.

:class:`USVBatch` steps ``n`` vessels at once in numpy (used for training); :class:`USVEnv` is the
gymnasium interface over a batch of one.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Literal, NamedTuple, get_args

import gymnasium as gym
import numpy as np

from pipeline.common.params import ConfigError

ObsKind = Literal["positional", "radar"]
ActionType = Literal["gaussian", "categorical"]
OBS_KINDS: tuple[str, ...] = get_args(ObsKind)
ACTION_TYPES: tuple[str, ...] = get_args(ActionType)
MAX_ADJUST_DEG = 30.0
N_BINS = 40
# End codes stored per episode: 0 running / truncated by the step cap.
END_NONE, END_GOAL, END_COLLISION, END_BOUNDS = 0, 1, 2, 3
END_NAMES = {END_NONE: "timeout", END_GOAL: "goal", END_COLLISION: "collision", END_BOUNDS: "out_of_bounds"}
OBS_HIGH = 10.0  # upper bound of every observation entry: distances are in units of 100 m
MIN_RADAR_SIZE = 7  # the policy's 7x7 stride-4 convolution needs at least 7 pixels


class SetupError(ConfigError):
    """An unknown setup, observation kind, action type, or an unusable option value."""


class ActionError(ValueError):
    """An action or a reset the simulator cannot take: not finite, the wrong shape, not a bin."""


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Simulator constants. Defaults are the documented values of the module docstring."""
    RANGES: ClassVar[dict[str, str]] = {
        "dt": ">0", "speed": ">0", "tau": ">0", "goal_distance": ">0", "goal_radius": ">0", "collision_radius": ">=0",
        "bounds_radius": ">0", "max_steps": ">=1", "start_min": ">0", "start_max": ">0", "heading_noise_deg": ">=0",
        "goal_offset": ">=0", "radar_size": ">=1", "radar_range": ">0", "radar_blob": ">0", "yaw_time_constant": ">=0",
        "max_yaw_rate_deg": ">=0"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""

    dt: float = 1.0  # seconds per step
    speed: float = 5.0  # m/s, constant (about 10 knots)
    tau: float = 0.5  # s, first-order heading response time constant
    goal_distance: float = 220.0  # m from the start to the goal
    goal_radius: float = 10.0  # m; reaching it ends the episode (success)
    collision_radius: float = 3.0  # m; closer to the pole ends the episode (collision)
    bounds_radius: float = 250.0  # m from the pole; further ends the episode
    max_steps: int = 100  # step cap (truncation); a straight run needs ~42 steps
    start_min: float = 50.0  # m, training starts are this far from the pole or more
    start_max: float = 100.0  # m, and at most this far
    heading_noise_deg: float = 0.0  # std of the start heading around "facing the pole"
    goal_offset: float = 0.0  # m, max |sideways shift| of the goal at training starts
    obs_kind: ObsKind = "radar"  # "radar" or "positional"
    radar_size: int = 32  # N, image is N x N
    radar_range: float = 100.0  # m, half-width of the image and maximum detection range
    radar_blob: float = 6.0  # m, std of the Gaussian blob painted for the pole
    yaw_time_constant: float = 0.0  # s, Nomoto T of the yaw rate's response; 0: no yaw inertia (default)
    max_yaw_rate_deg: float = 0.0  # deg/s cap on |yaw rate| with yaw inertia; 0: none
    current: tuple[float, float] = (0.0, 0.0)  # m/s, uniform drift (x, y); (0, 0): none (default)

    def __post_init__(self) -> None:
        if self.obs_kind not in OBS_KINDS:
            raise SetupError(f"unknown obs_kind '{self.obs_kind}'; valid: {', '.join(OBS_KINDS)}")
        if self.obs_kind == "radar" and self.radar_size < MIN_RADAR_SIZE:
            raise SetupError(
                f"radar_size={self.radar_size} is too small: the policy's 7x7 stride-4 convolution "
                f"needs radar_size >= {MIN_RADAR_SIZE} (its output would be empty)"
            )
        if not (math.isfinite(self.yaw_time_constant) and self.yaw_time_constant >= 0
                and math.isfinite(self.max_yaw_rate_deg) and self.max_yaw_rate_deg >= 0):
            raise SetupError(f"usv.env: yaw_time_constant {self.yaw_time_constant} and max_yaw_rate_deg "
                             f"{self.max_yaw_rate_deg} must be finite and >= 0")
        if len(self.current) != 2 or not all(math.isfinite(float(c)) for c in self.current):
            raise SetupError(f"usv.env.current: {self.current!r}; expected two finite numbers (m/s east, north)")
        if not 0 < self.start_min <= self.start_max < self.bounds_radius:
            raise SetupError(f"need 0 < start_min <= start_max < bounds_radius, got {self.start_min}, "
                             f"{self.start_max}, {self.bounds_radius}")
        # the observation declares distances / 100 <= OBS_HIGH: the farthest a goal can be from a
        # vessel still inside the bounds must fit (otherwise observations leave the declared space)
        farthest = self.bounds_radius + self.start_max + self.goal_distance + self.goal_offset
        if farthest / 100.0 > OBS_HIGH:
            raise SetupError(f"goal_distance {self.goal_distance} m: a goal can be {farthest:.0f} m from a vessel "
                             f"inside bounds_radius {self.bounds_radius} m, beyond the {100 * OBS_HIGH:.0f} m the "
                             "observation space declares; use a smaller goal_distance, start_max or bounds_radius")

    @property
    def gain(self) -> float:
        """Fraction of the commanded heading adjustment reached within one step."""
        return 1.0 - math.exp(-self.dt / self.tau)

    @property
    def obs_dim(self) -> int:
        return self.radar_size**2 + 3 if self.obs_kind == "radar" else 6

    @property
    def image_shape(self) -> tuple[int, int] | None:
        return (self.radar_size, self.radar_size) if self.obs_kind == "radar" else None


class Scenario(NamedTuple):
    """Initial conditions of a batch of episodes (pole at the origin)."""

    start: np.ndarray  # (n, 2) m
    heading: np.ndarray  # (n,) rad
    goal: np.ndarray  # (n, 2) m


def scenario_from_polar(cfg: EnvConfig, distance: np.ndarray, bearing: np.ndarray,
                        heading_offset: np.ndarray | None = None,
                        goal_shift: np.ndarray | None = None) -> Scenario:
    """Starts ``distance`` m from the pole at ``bearing`` rad, facing it; goal beyond the pole."""
    distance = np.asarray(distance, dtype=np.float64)
    bearing = np.asarray(bearing, dtype=np.float64)
    start = np.stack([distance * np.cos(bearing), distance * np.sin(bearing)], axis=-1)
    facing = bearing + math.pi  # direction from the start towards the pole
    direction = np.stack([np.cos(facing), np.sin(facing)], axis=-1)
    normal = np.stack([-direction[:, 1], direction[:, 0]], axis=-1)
    goal = start + cfg.goal_distance * direction
    if goal_shift is not None:
        goal = goal + np.asarray(goal_shift)[:, None] * normal
    heading = facing if heading_offset is None else facing + np.asarray(heading_offset)
    return Scenario(start=start, heading=wrap(heading), goal=goal)


def random_scenario(cfg: EnvConfig, n: int, rng: np.random.Generator) -> Scenario:
    """Training starts: uniform distance in [start_min, start_max], uniform bearing."""
    distance = rng.uniform(cfg.start_min, cfg.start_max, n)
    bearing = rng.uniform(0.0, 2 * math.pi, n)
    offset = rng.normal(0.0, math.radians(cfg.heading_noise_deg), n) if cfg.heading_noise_deg else None
    shift = rng.uniform(-cfg.goal_offset, cfg.goal_offset, n) if cfg.goal_offset else None
    return scenario_from_polar(cfg, distance, bearing, offset, shift)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def segment_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from point(s) ``p`` to the segment(s) ``a -> b``; all (n, 2)."""
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / denom, 0.0, 1.0)
    closest = a + t[:, None] * ab
    return np.linalg.norm(p - closest, axis=1)


class USVBatch:
    """``n`` independent vessels stepped together; the pole is at the origin for all of them."""

    def __init__(self, cfg: EnvConfig, n: int):
        self.cfg = cfg
        self.n = n
        self.pos = np.zeros((n, 2))
        self.heading = np.zeros(n)
        self.yaw_rate = np.zeros(n)  # rad/s, used with yaw inertia only
        self.goal = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.min_pole = np.full(n, np.inf)  # closest approach to the pole so far (m)
        if cfg.obs_kind == "radar":
            size = cfg.radar_size
            cell = 2 * cfg.radar_range / size
            # cell centres: forward coordinate per row (row 0 ahead), left coordinate per column
            self._fwd = cfg.radar_range - cell * (np.arange(size) + 0.5)
            self._left = cfg.radar_range - cell * (np.arange(size) + 0.5)
        self._obs = np.zeros((n, cfg.obs_dim), dtype=np.float32)

    def reset(self, scenario: Scenario, index: np.ndarray | None = None) -> None:
        """Place vessels ``index`` (all when None) at the scenario's starts (len(scenario)==len(index))."""
        idx = np.arange(self.n) if index is None else np.asarray(index)
        for name in ("start", "heading", "goal"):
            value = np.asarray(getattr(scenario, name), dtype=np.float64)
            want = (len(idx), 2) if name != "heading" else (len(idx),)
            if value.shape != want or not np.isfinite(value).all():
                raise ActionError(f"reset: scenario {name} {value.tolist()!r}; expected finite numbers of shape {want}")
        self.pos[idx] = scenario.start
        self.heading[idx] = scenario.heading
        self.yaw_rate[idx] = 0.0
        self.goal[idx] = scenario.goal
        self.steps[idx] = 0
        self.min_pole[idx] = np.linalg.norm(scenario.start, axis=1)

    def observe(self) -> np.ndarray:
        """Observation of every vessel, (n, obs_dim) float32 (a view that the next call overwrites)."""
        cfg = self.cfg
        obs = self._obs
        cos_h, sin_h = np.cos(self.heading), np.sin(self.heading)
        rel_g = self.goal - self.pos
        r_goal = np.linalg.norm(rel_g, axis=1)
        phi_goal = np.arctan2(rel_g[:, 1], rel_g[:, 0]) - self.heading
        vec = np.stack([r_goal / 100.0, np.sin(phi_goal), np.cos(phi_goal)], axis=1)
        if cfg.obs_kind == "positional":
            rel_o = -self.pos
            r_obs = np.linalg.norm(rel_o, axis=1)
            phi_obs = np.arctan2(rel_o[:, 1], rel_o[:, 0]) - self.heading
            obs[:, :3] = vec
            obs[:, 3:] = np.stack([r_obs / 100.0, np.sin(phi_obs), np.cos(phi_obs)], axis=1)
            return obs
        # pole in the vessel frame: forward / left components
        rel_o = -self.pos
        fwd = rel_o[:, 0] * cos_h + rel_o[:, 1] * sin_h
        left = -rel_o[:, 0] * sin_h + rel_o[:, 1] * cos_h
        visible = (fwd**2 + left**2) <= cfg.radar_range**2
        inv = -0.5 / cfg.radar_blob**2
        # a Gaussian blob is separable: image = outer(row profile, column profile)
        rows = np.exp(inv * (self._fwd[None, :] - fwd[:, None]) ** 2) * visible[:, None]
        cols = np.exp(inv * (self._left[None, :] - left[:, None]) ** 2)
        size = cfg.radar_size
        obs[:, : size * size] = np.einsum("ni,nj->nij", rows, cols).reshape(self.n, -1)
        obs[:, size * size:] = vec
        return obs

    def step(self, action_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance every vessel by one step.

        Returns ``(end_code, terminated, truncated)``; positions after the step stay in ``pos``
        (an ended vessel is not moved again until it is reset).
        """
        cfg = self.cfg
        deg = np.asarray(action_deg, dtype=np.float64)
        if deg.size != self.n or not np.isfinite(deg).all():
            raise ActionError(f"step: action {np.asarray(action_deg).tolist()!r}; expected {self.n} finite heading "
                              "adjustment(s) in degrees (values beyond +-30 are clipped)")
        u = np.radians(np.clip(deg.reshape(self.n), -MAX_ADJUST_DEG, MAX_ADJUST_DEG))
        if cfg.yaw_time_constant > 0:
            turn = self._yaw_inertia(cfg.gain * u / cfg.dt)
        else:
            turn = cfg.gain * u
        new_heading = self.heading + turn
        mean_heading = self.heading + 0.5 * turn
        old = self.pos.copy()
        self.pos += cfg.speed * cfg.dt * np.stack([np.cos(mean_heading), np.sin(mean_heading)], axis=1)
        if cfg.current[0] or cfg.current[1]:
            self.pos += cfg.dt * np.asarray(cfg.current, dtype=np.float64)
        self.heading = wrap(new_heading)
        self.steps += 1
        d_pole = segment_distance(old, self.pos, np.zeros_like(old))
        self.min_pole = np.minimum(self.min_pole, d_pole)
        d_goal = segment_distance(old, self.pos, self.goal)
        end = np.zeros(self.n, dtype=np.int64)
        end[np.linalg.norm(self.pos, axis=1) > cfg.bounds_radius] = END_BOUNDS
        end[d_goal <= cfg.goal_radius] = END_GOAL
        end[d_pole <= cfg.collision_radius] = END_COLLISION  # a collision overrides all else
        terminated = end != END_NONE
        truncated = (~terminated) & (self.steps >= cfg.max_steps)
        return end, terminated, truncated


    def _yaw_inertia(self, r_c: np.ndarray) -> np.ndarray:
        """Heading change over one step of the Nomoto yaw-rate model (module docstring); updates
        the yaw rate."""
        cfg = self.cfg
        if cfg.max_yaw_rate_deg > 0:
            r_c = np.clip(r_c, -math.radians(cfg.max_yaw_rate_deg), math.radians(cfg.max_yaw_rate_deg))
        decay = math.exp(-cfg.dt / cfg.yaw_time_constant)
        turn = r_c * cfg.dt + (self.yaw_rate - r_c) * cfg.yaw_time_constant * (1.0 - decay)
        self.yaw_rate = r_c + (self.yaw_rate - r_c) * decay
        return turn


def gaussian(x: np.ndarray, sigma: float, normalised: bool) -> np.ndarray:
    """G(x; sigma, 0); with ``normalised`` the 1/(sigma sqrt(2 pi)) factor is applied."""
    g = np.exp(-0.5 * (np.asarray(x) / sigma) ** 2)
    return g / (sigma * math.sqrt(2 * math.pi)) if normalised else g


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """Hand-made reward of the pure-RL baseline: r = -2 G(|pU-pO|; sO) - 1 + G(|pU-pG|; sG)."""
    RANGES: ClassVar[dict[str, str]] = {"sigma_obstacle": ">0", "sigma_goal": ">0", "obstacle_weight": ">=0"}
    """the range of each number (:func:`pipeline.common.params.check_range`)"""

    sigma_obstacle: float = 5.0  # m
    sigma_goal: float = 100.0  # m
    obstacle_weight: float = 2.0
    # apply 1/(sigma sqrt(2 pi)) as equations 3-4 of the study write G; False drops it (G then peaks
    # at 1; the normalised peaks, 0.080 and 0.004, are in [0, 1] too)
    normalised: bool = True
    # RL's terminal values: a goal enters an absorbing state worth r_max = 0 per step, a failure one
    # worth r_min / (1 - gamma) in all (-300 unnormalised, -116 normalised). The study does not
    # describe this; False bootstraps 0 at every termination, as plain TRPO does.
    absorbing: bool = True

    def __call__(self, pos: np.ndarray, goal: np.ndarray) -> np.ndarray:
        d_obs = np.linalg.norm(pos, axis=-1)  # pole at the origin
        d_goal = np.linalg.norm(pos - goal, axis=-1)
        r_o = -self.obstacle_weight * gaussian(d_obs, self.sigma_obstacle, self.normalised)
        r_g = -1.0 + gaussian(d_goal, self.sigma_goal, self.normalised)
        return r_o + r_g

    @property
    def r_min(self) -> float:
        """A lower bound of the per-step reward (on the pole, infinitely far from the goal)."""
        return float(-self.obstacle_weight * gaussian(0.0, self.sigma_obstacle, self.normalised) - 1.0)

    @property
    def r_max(self) -> float:
        """An upper bound: r_O <= 0 and r_G <= 0 because G <= 1 in both forms."""
        return 0.0


class USVEnv(gym.Env):
    """Gymnasium view of one vessel. Action: Box(-30, 30, (1,)) degrees, or Discrete(40) bins.

    Reward is the pure-RL hand-made reward (:class:`RewardConfig`); ``info`` carries
    ``end`` (goal / collision / out_of_bounds / timeout when ended), ``min_pole_distance``.
    """

    metadata = {"render_modes": []}

    def __init__(self, cfg: EnvConfig = EnvConfig(), action_type: str = "gaussian",
                 reward: RewardConfig = RewardConfig()):
        if action_type not in ACTION_TYPES:
            raise SetupError(f"unknown action_type '{action_type}'; valid: {', '.join(ACTION_TYPES)}")
        self.cfg, self.action_type, self.reward_cfg = cfg, action_type, reward
        self.batch = USVBatch(cfg, 1)
        # image pixels in [0, 1]; r/100 <= OBS_HIGH (checked by EnvConfig); sin, cos in [-1, 1]
        high = np.full(cfg.obs_dim, OBS_HIGH, dtype=np.float32)
        low = -np.ones(cfg.obs_dim, dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        if action_type == "gaussian":
            self.action_space = gym.spaces.Box(-MAX_ADJUST_DEG, MAX_ADJUST_DEG, (1,), dtype=np.float32)
        else:
            self.action_space = gym.spaces.Discrete(N_BINS)
        self._rng = np.random.default_rng()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        scen = options.get("scenario") if options else None
        self.batch.reset(scen if scen is not None else random_scenario(self.cfg, 1, self._rng))
        return self.batch.observe()[0].copy(), {}

    def step(self, action):
        if self.action_type == "categorical":
            index = np.asarray(action)  # an int, a numpy integer or a one-element integer array
            if index.size != 1 or index.dtype.kind not in "iu" or not 0 <= int(index) < N_BINS:
                raise ActionError(f"step: categorical action {action!r}; expected an integer bin in 0..{N_BINS - 1}")
            deg = bin_to_degrees(index.reshape(1))
        else:
            deg = np.asarray(action, dtype=np.float64)  # None becomes nan and is refused by the batch
        end, term, trunc = self.batch.step(deg)
        reward = float(self.reward_cfg(self.batch.pos, self.batch.goal)[0])
        info = {"min_pole_distance": float(self.batch.min_pole[0])}
        if term[0] or trunc[0]:
            info["end"] = END_NAMES[int(end[0])]
        return self.batch.observe()[0].copy(), reward, bool(term[0]), bool(trunc[0]), info


def bin_to_degrees(index: np.ndarray) -> np.ndarray:
    """Centre of categorical bin ``index`` (0..39) in degrees: -29.25, -27.75, ..., +29.25."""
    width = 2 * MAX_ADJUST_DEG / N_BINS
    return -MAX_ADJUST_DEG + width * (np.asarray(index, dtype=np.float64) + 0.5)


def degrees_to_bin(deg: np.ndarray) -> np.ndarray:
    """Index of the bin that contains ``deg`` (clipped to the action range)."""
    width = 2 * MAX_ADJUST_DEG / N_BINS
    idx = np.floor((np.clip(deg, -MAX_ADJUST_DEG, MAX_ADJUST_DEG) + MAX_ADJUST_DEG) / width)
    return np.clip(idx, 0, N_BINS - 1).astype(np.int64)


class USVVecEnv:
    """``n`` vessels with automatic reset to fresh random training starts (for training).

    ``step(action_deg)`` returns ``(obs, reward, terminated, truncated, info)``; ``obs`` already
    holds the new episode's first observation where an episode ended, and ``info`` carries
    ``final_obs`` (n, D) (the true last observation, valid where ended), ``end`` (n,) end codes,
    ``pos`` (n, 2) positions after the step and ``min_pole`` (n,) closest approaches.
    """

    def __init__(self, cfg: EnvConfig, n: int, rng: np.random.Generator,
                 reward: RewardConfig = RewardConfig()):
        self.cfg, self.n, self.rng, self.reward_cfg = cfg, n, rng, reward
        self.batch = USVBatch(cfg, n)
        self.obs_dim = cfg.obs_dim

    def reset(self) -> np.ndarray:
        self.batch.reset(random_scenario(self.cfg, self.n, self.rng))
        return self.batch.observe().copy()

    def step(self, action_deg: np.ndarray):
        b = self.batch
        end, term, trunc = b.step(action_deg)
        reward = self.reward_cfg(b.pos, b.goal)
        final_obs = b.observe().copy()
        info = {"final_obs": final_obs, "end": end, "pos": b.pos.copy(), "min_pole": b.min_pole.copy()}
        done = term | trunc
        if done.any():
            idx = np.flatnonzero(done)
            b.reset(random_scenario(self.cfg, len(idx), self.rng), idx)
            obs = b.observe().copy()
        else:
            obs = final_obs
        return obs, reward, term, trunc, info


SETUPS = {
    "gaussian_positional": ("gaussian", "positional"),
    "categorical_positional": ("categorical", "positional"),
    "gaussian_radar": ("gaussian", "radar"),
    "categorical_radar": ("categorical", "radar"),
}


def parse_setup(setup: str) -> tuple[str, str]:
    """``'gaussian_radar'`` -> ``('gaussian', 'radar')``; raises naming the valid setups."""
    if setup not in SETUPS:
        raise SetupError(f"unknown setup '{setup}'; valid: {', '.join(SETUPS)}")
    return SETUPS[setup]


def make_env(setup: str, reward: RewardConfig = RewardConfig(), **env_options: Any) -> USVEnv:
    """The gymnasium environment of one of the study's :data:`SETUPS`; ``env_options`` are
    :class:`EnvConfig` fields (checked there)."""
    action_type, obs_kind = parse_setup(setup)
    return USVEnv(EnvConfig(obs_kind=obs_kind, **env_options), action_type, reward)


def env_id(setup: str) -> str:
    """``gymnasium.make(env_id("gaussian_radar"))`` builds that setup (registered on import)."""
    return f"pipeline/USV-{setup}-v0"


for _setup in SETUPS:
    if env_id(_setup) not in gym.registry:
        gym.register(env_id(_setup), entry_point=make_env, kwargs={"setup": _setup},
                     max_episode_steps=None, disable_env_checker=False)
