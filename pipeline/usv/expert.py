"""Scripted expert and the :class:`Demonstrations` container.

The study recorded 35 manually driven trajectories on a real USV; here a scripted helmsman stands
in for them. It heads for the goal until the pole is within its look-ahead distance and the line
of sight to the goal passes closer to the pole than its chosen clearance; it then aims along the
tangent of a circle of that clearance around the pole, and once the goal line is clear again it
turns back to the goal.

Human-like variability, drawn once per trajectory unless said otherwise:

* clearance ``U(clearance_min, clearance_max)`` metres (default 15-30 m);
* look-ahead ``U(lookahead_min, lookahead_max)`` metres before it reacts (default 40-80 m);
* side: port or starboard, 50/50 (the pole lies on the straight path);
* proportional helm gain ``U(gain_min, gain_max)``: fraction of the heading error corrected per
  step (default 0.4-0.9);
* helm noise: AR(1) in degrees, ``e_t = 0.8 e_{t-1} + N(0, noise_deg)``, redrawn every step.

Only trajectories that reach the goal without coming within 10 m of the pole are kept.

A *demonstration gap* (:class:`DemoGapConfig`, all off by default) makes the recordings differ
from the training simulator as the study's did (a physical vessel and a real radar, trained on
simulated images): another heading lag or speed for the recording vessel, more helm noise,
speckle and clutter on the recorded radar images, and failed runs kept.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import ClassVar

import numpy as np

from pipeline.common.errors import InputError
from pipeline.usv.env import END_GOAL, MAX_ADJUST_DEG, EnvConfig, SetupError, USVBatch, random_scenario, wrap

SUCCESS_CLEARANCE = 10.0  # m, a demonstration (and a validation episode) must stay this far off


class DemonstrationError(InputError):
    """A demonstration array or file has the wrong shape or content; the message names it."""


@dataclasses.dataclass(frozen=True)
class ExpertConfig:
    """Variability of the scripted expert (see the module docstring)."""
    RANGES: ClassVar[dict[str, str]] = {
        "n_trajectories": ">=1", "clearance_min": ">0", "clearance_max": ">0", "lookahead_min": ">0", "lookahead_max":
        ">0", "gain_min": ">0", "gain_max": ">0", "noise_deg": ">=0"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""

    n_trajectories: int = 35
    clearance_min: float = 15.0
    clearance_max: float = 30.0
    lookahead_min: float = 40.0
    lookahead_max: float = 80.0
    gain_min: float = 0.4
    gain_max: float = 0.9
    noise_deg: float = 2.0


@dataclasses.dataclass(frozen=True)
class DemoGapConfig:
    """How the recordings differ from the training simulator; the defaults are no difference."""

    tau: float | None = None  # s, the recording vessel's heading lag (None: the simulator's)
    speed: float | None = None  # m/s, the recording vessel's speed (None: the simulator's)
    helm_noise_deg: float | None = None  # replaces the expert's noise_deg while recording
    radar_speckle: float = 0.0  # recorded radar pixels times (1 + N(0, radar_speckle))
    radar_clutter: float = 0.0  # plus |N(0, radar_clutter)| on every pixel (sea clutter), clipped to [0, 1]
    keep_failures: bool = False  # keep every recorded run, not only the successful ones

    def __post_init__(self) -> None:
        for name in ("tau", "speed", "helm_noise_deg"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > (0 if name != "helm_noise_deg" else -1e-12)):
                raise SetupError(f"usv.demo_gap.{name}: {v}; expected a positive number or null")
        for name in ("radar_speckle", "radar_clutter"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise SetupError(f"usv.demo_gap.{name}: {v}; expected a number >= 0")

    @property
    def active(self) -> bool:
        return self != DemoGapConfig()


def _recorded_radar(obs: np.ndarray, size: int, gap: DemoGapConfig, rng: np.random.Generator) -> np.ndarray:
    """Speckle and clutter on the image part of radar observations (the goal features untouched)."""
    img = obs[:, : size * size]
    if gap.radar_speckle:
        img = img * (1.0 + rng.normal(0.0, gap.radar_speckle, img.shape))
    if gap.radar_clutter:
        img = img + np.abs(rng.normal(0.0, gap.radar_clutter, img.shape))
    out = obs.copy()
    out[:, : size * size] = np.clip(img, 0.0, 1.0)
    return out


@dataclasses.dataclass(frozen=True)
class Demonstrations:
    """Expert (observation, action) pairs of ``E`` episodes with ``T`` steps in all.

    Fields and shapes (checked at construction):
      obs:             (T, D) float32, D = radar_size**2 + 3 (radar) or 6 (positional)
      actions:         (T,) float64, heading adjustment in degrees, within [-30, 30]
      positions:       (T + E, 2) float64, every visited position incl. each episode's last one
      goals:           (E, 2) float64
      episode_lengths: (E,) int64, >= 1, summing to T
      ends:            (E,) int64, end code of each episode (1 = goal)
      obs_kind:        "radar" or "positional";  radar_size: N (ignored when positional)
    """

    obs: np.ndarray
    actions: np.ndarray
    positions: np.ndarray
    goals: np.ndarray
    episode_lengths: np.ndarray
    ends: np.ndarray
    obs_kind: str
    radar_size: int

    def __post_init__(self) -> None:
        t = int(np.sum(self.episode_lengths)) if np.ndim(self.episode_lengths) == 1 else -1
        e = len(self.episode_lengths) if np.ndim(self.episode_lengths) == 1 else -1
        dim = self.radar_size**2 + 3 if self.obs_kind == "radar" else 6
        checks = [
            (self.obs_kind in ("radar", "positional"), f"obs_kind '{self.obs_kind}' not radar/positional"),
            (np.ndim(self.episode_lengths) == 1 and e >= 1, "episode_lengths must be 1-D, non-empty"),
            (e < 1 or np.all(np.asarray(self.episode_lengths) >= 1), "episode_lengths must be >= 1"),
            (np.shape(self.obs) == (t, dim), f"obs shape {np.shape(self.obs)} != (T={t}, D={dim})"),
            (np.shape(self.actions) == (t,), f"actions shape {np.shape(self.actions)} != ({t},)"),
            (np.shape(self.positions) == (t + e, 2), f"positions shape {np.shape(self.positions)} != ({t + e}, 2)"),
            (np.shape(self.goals) == (e, 2), f"goals shape {np.shape(self.goals)} != ({e}, 2)"),
            (np.shape(self.ends) == (e,), f"ends shape {np.shape(self.ends)} != ({e},)"),
        ]
        for ok, msg in checks:
            if not ok:
                raise DemonstrationError(f"Demonstrations: {msg}")
        if np.any(np.abs(self.actions) > MAX_ADJUST_DEG + 1e-9):
            raise DemonstrationError("Demonstrations: actions must lie within [-30, 30] degrees")

    @property
    def n_episodes(self) -> int:
        return len(self.episode_lengths)

    def episode_paths(self) -> list[np.ndarray]:
        """Visited positions of each episode, a list of (len+1, 2) arrays."""
        cuts = np.cumsum(self.episode_lengths + 1)[:-1]
        return np.split(self.positions, cuts)

    def last_step_mask(self) -> np.ndarray:
        """(T,) bool, True at each episode's final transition."""
        mask = np.zeros(len(self.actions), dtype=bool)
        mask[np.cumsum(self.episode_lengths) - 1] = True
        return mask

    def save(self, path: str | os.PathLike) -> None:
        """Write to ``path`` (an .npz; written to an open file so the name is kept as given)."""
        with open(path, "wb") as fh:
            np.savez_compressed(fh, obs=self.obs, actions=self.actions, positions=self.positions,
                                goals=self.goals, episode_lengths=self.episode_lengths, ends=self.ends,
                                obs_kind=np.array(self.obs_kind), radar_size=np.array(self.radar_size))

    @classmethod
    def load(cls, path: str | os.PathLike, cfg: EnvConfig | None = None) -> "Demonstrations":
        """Read ``path``; with ``cfg`` also check that it fits that environment's observations."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                demo = cls(obs=z["obs"], actions=z["actions"], positions=z["positions"], goals=z["goals"],
                           episode_lengths=z["episode_lengths"], ends=z["ends"],
                           obs_kind=str(z["obs_kind"]), radar_size=int(z["radar_size"]))
        except (KeyError, DemonstrationError, ValueError, OSError) as exc:
            raise DemonstrationError(f"{path}: not a valid demonstration file: {exc}") from exc
        if cfg is not None and demo.obs.shape[1] != cfg.obs_dim:
            raise DemonstrationError(
                f"{path}: observations have {demo.obs.shape[1]} features but the '{cfg.obs_kind}' "
                f"environment (radar_size={cfg.radar_size}) expects {cfg.obs_dim}"
            )
        return demo


def expert_actions(batch: USVBatch, params: dict[str, np.ndarray], noise: np.ndarray) -> np.ndarray:
    """Helm commands (degrees) of the scripted expert for every vessel of ``batch``."""
    pos, heading, goal = batch.pos, batch.heading, batch.goal
    to_goal = goal - pos
    brg_goal = np.arctan2(to_goal[:, 1], to_goal[:, 0])
    d_pole = np.linalg.norm(pos, axis=1)
    brg_pole = np.arctan2(-pos[:, 1], -pos[:, 0])
    # does the straight line to the goal pass the pole closer than the clearance, pole ahead?
    ahead = np.cos(brg_pole - brg_goal) > 0
    lateral = d_pole * np.abs(np.sin(brg_pole - brg_goal))
    blocked = ahead & (lateral < params["clearance"]) & (d_pole < params["lookahead"])
    tangent = brg_pole + params["side"] * np.arcsin(np.clip(params["clearance"] / np.maximum(d_pole, 1e-6), 0, 1))
    desired = np.where(blocked, tangent, brg_goal)
    error = np.degrees(wrap(desired - heading))
    command = params["gain"] * error / batch.cfg.gain + noise
    return np.clip(command, -MAX_ADJUST_DEG, MAX_ADJUST_DEG)


def collect_demonstrations(env_cfgs: dict[str, EnvConfig], expert: ExpertConfig,
                           rng: np.random.Generator, max_rounds: int = 20,
                           gap: DemoGapConfig | None = None) -> dict[str, Demonstrations]:
    """Drive the expert until ``expert.n_trajectories`` successful episodes exist (any episodes,
    with ``gap.keep_failures``).

    ``env_cfgs`` maps a name to an environment configuration that differ only in the observation
    (e.g. radar and positional); the same trajectories are recorded once per configuration, under
    the recording conditions of ``gap``.
    """
    gap = gap or DemoGapConfig()
    cfgs = list(env_cfgs.values())
    base = cfgs[0]
    for c in cfgs[1:]:
        if dataclasses.replace(c, obs_kind=base.obs_kind, radar_size=base.radar_size) != base:
            raise SetupError("collect_demonstrations: configurations may differ only in observations")
    recording = {name: dataclasses.replace(c, **{k: getattr(gap, k) for k in ("tau", "speed")
                                                 if getattr(gap, k) is not None})
                 for name, c in env_cfgs.items()}
    if gap.helm_noise_deg is not None:
        expert = dataclasses.replace(expert, noise_deg=gap.helm_noise_deg)
    batches = {name: USVBatch(c, expert.n_trajectories) for name, c in recording.items()}
    kept: list[dict] = []
    for _ in range(max_rounds):
        n = expert.n_trajectories
        params = {
            "clearance": rng.uniform(expert.clearance_min, expert.clearance_max, n),
            "lookahead": rng.uniform(expert.lookahead_min, expert.lookahead_max, n),
            "side": rng.choice([-1.0, 1.0], n),
            "gain": rng.uniform(expert.gain_min, expert.gain_max, n),
        }
        scen = random_scenario(base, n, rng)
        for b in batches.values():
            b.reset(scen)
        lead = next(iter(batches.values()))
        rec = {name: [] for name in batches}
        acts, posl = [], [lead.pos.copy()]
        noise = np.zeros(n)
        alive = np.ones(n, dtype=bool)
        ends = np.zeros(n, dtype=np.int64)
        lengths = np.zeros(n, dtype=np.int64)
        min_pole = np.zeros(n)
        while alive.any():
            for name, b in batches.items():
                rec[name].append(b.observe().copy())
            noise = 0.8 * noise + rng.normal(0.0, expert.noise_deg, n)
            u = expert_actions(lead, params, noise)
            acts.append(u)
            out = [b.step(u) for b in batches.values()]
            end, term, trunc = out[0]
            posl.append(lead.pos.copy())
            lengths[alive] += 1
            done_now = alive & (term | trunc)
            ends[done_now] = end[done_now]
            min_pole[done_now] = lead.min_pole[done_now]
            alive &= ~done_now
        # keep successes only
        for i in range(n):
            if len(kept) >= expert.n_trajectories:
                break
            if not gap.keep_failures and (ends[i] != END_GOAL or min_pole[i] < SUCCESS_CLEARANCE):
                continue
            L = lengths[i]
            kept.append({
                "obs": {name: np.stack([o[i] for o in rec[name][:L]]) for name in batches},
                "actions": np.array([a[i] for a in acts[:L]]),
                "positions": np.array([p[i] for p in posl[: L + 1]]),
                "goal": scen.goal[i], "end": ends[i], "length": L,
            })
        if len(kept) >= expert.n_trajectories:
            break
    if len(kept) < expert.n_trajectories:
        raise RuntimeError(f"expert succeeded only {len(kept)} times in {max_rounds} rounds")
    out = {}
    for name, c in env_cfgs.items():
        obs = np.concatenate([k["obs"][name] for k in kept]).astype(np.float32)
        if c.obs_kind == "radar" and (gap.radar_speckle or gap.radar_clutter):
            obs = _recorded_radar(obs, c.radar_size, gap, rng).astype(np.float32)
        out[name] = Demonstrations(
            obs=obs,
            actions=np.concatenate([k["actions"] for k in kept]),
            positions=np.concatenate([k["positions"] for k in kept]),
            goals=np.stack([k["goal"] for k in kept]),
            episode_lengths=np.array([k["length"] for k in kept], dtype=np.int64),
            ends=np.array([k["end"] for k in kept], dtype=np.int64),
            obs_kind=c.obs_kind, radar_size=c.radar_size,
        )
    return out
