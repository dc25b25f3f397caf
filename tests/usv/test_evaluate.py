import math

import numpy as np
import pytest

from pipeline.usv.env import EnvConfig
from pipeline.usv.evaluate import bootstrap_success, rollout_paths, validation_scenario


def test_validation_starts_follow_the_protocol():
    cfg = EnvConfig(obs_kind="positional")
    s = validation_scenario(cfg, 15)
    d = np.linalg.norm(s.start, axis=1)
    assert sorted(d.round(6).tolist()) == pytest.approx(np.linspace(50, 100, 15).tolist())
    bearings = np.degrees(np.arctan2(s.start[:, 1], s.start[:, 0])) % 360
    assert bearings == pytest.approx(np.arange(15) * 24.0)
    assert np.linalg.norm(s.goal - s.start, axis=1) == pytest.approx(np.full(15, 220.0))
    # the pole (origin) lies on the start-goal segment, and the vessel faces it
    u = (s.goal - s.start) / 220.0
    assert np.abs(u[:, 0] * s.start[:, 1] - u[:, 1] * s.start[:, 0]) == pytest.approx(np.zeros(15), abs=1e-9)
    assert np.cos(s.heading) == pytest.approx(u[:, 0]) and np.sin(s.heading) == pytest.approx(u[:, 1])


def test_straight_ahead_hits_the_pole_and_a_fixed_detour_succeeds():
    cfg = EnvConfig(obs_kind="positional")
    scen = validation_scenario(cfg, 3)
    straight = rollout_paths(cfg, scen, lambda b: np.zeros(b.n))
    assert straight["end"] == ["collision"] * 3 and not any(straight["success"])

    def detour(b):  # steer 60 deg off the pole line when it is closer than 50 m and ahead, else to goal
        to_goal = np.arctan2(b.goal[:, 1] - b.pos[:, 1], b.goal[:, 0] - b.pos[:, 0])
        to_pole = np.arctan2(-b.pos[:, 1], -b.pos[:, 0])
        d = np.linalg.norm(b.pos, axis=1)
        ahead = np.cos(to_pole - b.heading) > 0.5
        want = np.where((d < 50) & ahead, to_pole + math.radians(60), to_goal)
        err = (want - b.heading + math.pi) % (2 * math.pi) - math.pi
        return np.clip(np.degrees(err) / cfg.gain, -30, 30)
    res = rollout_paths(cfg, scen, detour)
    assert all(res["success"]), res["min_pole"]
    assert all(m >= 10 for m in res["min_pole"]) and all(g <= 10 for g in res["final_goal_distance"])


def test_bootstrap_interval():
    rng = np.random.default_rng(0)
    assert bootstrap_success(np.ones((3, 15)), rng) == (1.0, 1.0, 1.0)
    s = np.zeros((3, 15))
    s[:, :9] = 1  # 60 % in every seed: seed resampling adds nothing, start resampling is binomial
    mean, lo, hi = bootstrap_success(s, rng, n_boot=4000)
    assert mean == pytest.approx(0.6)
    # sd of the mean of 15 Bernoulli(0.6) = sqrt(0.24 / 15) = 0.1265 -> ~ +-0.25
    assert 0.30 <= lo <= 0.40 and 0.80 <= hi <= 0.87
    with pytest.raises(ValueError, match="seeds, episodes"):
        bootstrap_success(np.ones(5), rng)


def test_path_figure_never_shows_one_episode_twice():
    """A failure panel whose setup never failed borrows another setup's failure, not one shown."""
    from pipeline.usv import report

    def run(setup, successes):
        return {"method": "gail", "setup": setup, "seed": 0, "success": successes}

    evaluation = {"setups": ["gaussian_positional", "gaussian_radar"],
                  "runs": [run("gaussian_positional", [True, False, False]), run("gaussian_radar", [True, True])]}
    first = report._pick(evaluation, "gail", "gaussian_positional", False)
    assert first[1] == 1
    second = report._pick(evaluation, "gail", "gaussian_positional", False, {first[2]})
    assert second[1] == 2
    assert report._pick(evaluation, "gail", "gaussian_positional", False, {first[2], second[2]}) is None
    assert report._pick(evaluation, "gail", "gaussian_radar", False) is None
