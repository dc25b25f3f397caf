import math

import numpy as np
import pytest

from pipeline.usv.env import EnvConfig
from pipeline.usv.evaluate import (
    extended_scenario,
    first_pass,
    rollout_paths,
    validation_scenario,
)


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


def test_first_pass_counts_a_miss_that_loops_back_as_a_failure():
    goal = np.array([160.0, 0.0])  # start (-60, 0), pole at the origin, goal 220 m away behind it
    miss = np.array([[-60, 0], [-30, 0], [0, 20], [50, 20], [100, 20], [160, 20], [200, 20], [160, 0]], float)
    assert first_pass(miss, goal, 10.0, 10.0) == (False, pytest.approx(20.0))  # abeam 20 m off
    hit = np.array([[-60, 0], [-30, 0], [0, 20], [50, 20], [100, 10], [165, 5]], float)
    ok, d = first_pass(hit, goal, 10.0, 10.0)
    # closest point of the segment (100, 10) -> (165, 5) to the goal: t = 3950 / 4250, 5.369 m away
    assert ok and d == pytest.approx(5.369, abs=1e-3)
    close = np.array([[-60, 0], [-30, 0], [0, 5], [50, 5], [160, 5]], float)  # 5 m from the pole
    assert first_pass(close, goal, 10.0, 10.0)[0] is False


def test_extended_and_shifted_starts():
    cfg = EnvConfig(obs_kind="positional")
    base = extended_scenario(cfg, 200, np.random.default_rng(1))
    assert np.linalg.norm(base.start, axis=1).min() == pytest.approx(50) and len(base.start) == 200
    assert np.linalg.norm(base.goal - base.start, axis=1) == pytest.approx(np.full(200, 220.0))
    shifted = extended_scenario(cfg, 200, np.random.default_rng(2), heading_noise_deg=10, goal_offset=15)
    assert shifted.start == pytest.approx(base.start)
    off = np.linalg.norm(shifted.goal - base.goal, axis=1)
    assert 0 < off.max() <= 15 and off.std() > 0
    dh = np.degrees((shifted.heading - base.heading + np.pi) % (2 * np.pi) - np.pi)
    assert 5 < dh.std() < 15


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
