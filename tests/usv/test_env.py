import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from pipeline.usv.env import (
    END_COLLISION,
    END_GOAL,
    EnvConfig,
    RewardConfig,
    SetupError,
    USVBatch,
    USVEnv,
    USVVecEnv,
    bin_to_degrees,
    degrees_to_bin,
    parse_setup,
    scenario_from_polar,
)


@pytest.mark.parametrize("kind,action", [("radar", "gaussian"), ("positional", "categorical")])
def test_passes_gymnasium_checker(kind, action):
    check_env(USVEnv(EnvConfig(obs_kind=kind, radar_size=16), action), skip_render_check=True)


def test_deterministic_under_seed():
    def run(seed):
        env = USVEnv(EnvConfig(obs_kind="radar", radar_size=16))
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(60):
            obs, r, term, trunc, _ = env.step(rng.uniform(-30, 30, 1).astype(np.float32))
            out.append(np.append(obs, r))
            if term or trunc:
                out.append(env.reset()[0])
        return np.concatenate(out)
    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_first_order_heading_response_by_hand():
    # dt = 1, tau = 0.5: k = 1 - e^-2 = 0.864665; u = 20 deg -> heading + 17.2933 deg,
    # displacement 5 m along the mean heading (+8.6466 deg).
    cfg = EnvConfig(obs_kind="positional")
    b = USVBatch(cfg, 1)
    b.reset(scenario_from_polar(cfg, np.array([80.0]), np.array([math.pi])))  # start (-80, 0), facing +x
    b.step(np.array([20.0]))
    assert math.degrees(b.heading[0]) == pytest.approx(17.29330, abs=1e-4)
    mean = math.radians(8.646647)
    assert b.pos[0] == pytest.approx([-80 + 5 * math.cos(mean), 5 * math.sin(mean)], abs=1e-5)



def test_yaw_inertia_and_current_by_hand():
    # T = 2 s, dt = 1: e^-0.5 = 0.606531. u = 20 deg -> r_c = 17.2933 deg/s. From rest the first
    # turn is r_c (1 - 2 (1 - 0.606531)) = 0.213061 r_c = 3.684532 deg, and the rate becomes
    # r_c (1 - 0.606531) = 6.804381 deg/s; the second step turns r_c - (r_c - 6.804381) 0.786939.
    cfg = EnvConfig(obs_kind="positional", yaw_time_constant=2.0, current=(0.0, 0.5))
    b = USVBatch(cfg, 1)
    b.reset(scenario_from_polar(cfg, np.array([80.0]), np.array([math.pi])))
    b.step(np.array([20.0]))
    assert math.degrees(b.heading[0]) == pytest.approx(3.684532, abs=1e-5)
    assert math.degrees(b.yaw_rate[0]) == pytest.approx(6.804381, abs=1e-5)
    mean = math.radians(3.684532 / 2)
    assert b.pos[0] == pytest.approx([-80 + 5 * math.cos(mean), 5 * math.sin(mean) + 0.5], abs=1e-5)
    b.step(np.array([20.0]))
    second = 17.293295 - (17.293295 - 6.804381) * 2 * (1 - math.exp(-0.5))
    assert math.degrees(b.heading[0]) == pytest.approx(3.684532 + second, abs=1e-4)
    # a capped rate: never more than max_yaw_rate_deg per second, however long the command lasts
    capped = USVBatch(EnvConfig(obs_kind="positional", yaw_time_constant=2.0, max_yaw_rate_deg=5.0), 1)
    capped.reset(scenario_from_polar(cfg, np.array([80.0]), np.array([math.pi])))
    for _ in range(20):
        capped.step(np.array([30.0]))
        assert abs(math.degrees(capped.yaw_rate[0])) <= 5.0 + 1e-9
    assert math.degrees(capped.yaw_rate[0]) == pytest.approx(5.0, abs=1e-3)
    # a reset stops the turn
    capped.reset(scenario_from_polar(cfg, np.array([80.0]), np.array([math.pi])))
    assert capped.yaw_rate[0] == 0.0


def test_default_dynamics_have_no_inertia_or_current():
    cfg = EnvConfig(obs_kind="positional")
    assert cfg.yaw_time_constant == 0.0 and cfg.current == (0.0, 0.0)
    with pytest.raises(SetupError, match="yaw_time_constant"):
        EnvConfig(yaw_time_constant=-1.0)
    with pytest.raises(SetupError, match="current"):
        EnvConfig(current=(0.0, float("nan")))

def test_radar_shows_pole_ahead_in_centre_columns():
    cfg = EnvConfig(obs_kind="radar", radar_size=32, radar_range=100.0)
    b = USVBatch(cfg, 1)
    b.reset(scenario_from_polar(cfg, np.array([50.0]), np.array([0.3])))  # pole 50 m dead ahead
    img = b.observe()[0, :1024].reshape(32, 32)
    row, col = np.unravel_index(img.argmax(), img.shape)
    # 6.25 m cells: 50 m ahead is row 7 (centre 53.1 m) or 8 (46.9 m); dead ahead is columns 15/16
    assert row in (7, 8) and col in (15, 16)
    assert img.max() == pytest.approx(math.exp(-0.5 * (3.125 / 6) ** 2) ** 2, rel=1e-4)
    obs = b.observe()[0, 1024:]
    assert obs == pytest.approx([2.2, 0.0, 1.0], abs=1e-5)  # goal 220 m ahead


def test_nothing_beyond_radar_range():
    cfg = EnvConfig(obs_kind="radar", radar_size=16, radar_range=40.0)
    b = USVBatch(cfg, 1)
    b.reset(scenario_from_polar(cfg, np.array([60.0]), np.array([1.0])))
    assert b.observe()[0, :256].max() == 0.0


def test_goal_and_collision_end_episodes():
    cfg = EnvConfig(obs_kind="positional")
    b = USVBatch(cfg, 2)
    scen = scenario_from_polar(cfg, np.array([50.0, 50.0]), np.array([0.0, 0.0]))
    b.reset(scen)
    b.goal[0] = b.pos[0] + [-12.0, 0.0]  # 12 m ahead: the 5 m segment ends 7 m away -> goal
    b.pos[1] = [6.0, 0.0]  # heading -x, towards the pole 6 m ahead -> collision in this step
    end, term, trunc = b.step(np.zeros(2))
    assert end.tolist() == [END_GOAL, END_COLLISION] and term.all() and not trunc.any()


def test_rl_reward_by_hand_both_gaussian_forms():
    pos, goal = np.array([[3.0, 4.0]]), np.array([[3.0, 104.0]])  # 5 m from pole, 100 m from goal
    plain = RewardConfig(normalised=False)
    # -2 exp(-0.5) - 1 + exp(-0.5) = -1 - exp(-0.5) = -1.6065307
    assert plain(pos, goal)[0] == pytest.approx(-1.6065307, abs=1e-6)
    norm = RewardConfig(normalised=True)
    # -2 e^-0.5 / (5 sqrt(2pi)) - 1 + e^-0.5 / (100 sqrt(2pi)) = -0.0967883 - 1 + 0.0024197
    assert norm(pos, goal)[0] == pytest.approx(-1.0943686, abs=1e-6)
    assert plain.r_min == pytest.approx(-3.0) and plain.r_max == 0.0
    assert norm.r_min == pytest.approx(-1 - 2 / (5 * math.sqrt(2 * math.pi)))


def test_vec_env_resets_and_keeps_final_obs():
    cfg = EnvConfig(obs_kind="positional", max_steps=3)
    venv = USVVecEnv(cfg, 2, np.random.default_rng(0))
    venv.reset()
    for _ in range(2):
        venv.step(np.zeros(2))
    obs, r, term, trunc, info = venv.step(np.zeros(2))
    assert trunc.all() and not term.any()
    assert not np.allclose(obs, info["final_obs"])  # new episode vs. true last state
    assert np.all(venv.batch.steps == 0)


def test_categorical_bins():
    assert bin_to_degrees(np.array([0, 39])).tolist() == [-29.25, 29.25]
    assert degrees_to_bin(np.array([-30.0, 0.1, 30.0])).tolist() == [0, 20, 39]


def test_bad_options_are_named():
    with pytest.raises(SetupError, match="unknown setup 'gaussian_lidar'"):
        parse_setup("gaussian_lidar")
    with pytest.raises(SetupError, match="unknown action_type 'beta'"):
        USVEnv(EnvConfig(), "beta")
    with pytest.raises(SetupError, match="radar_size=6.*>= 7"):
        EnvConfig(radar_size=6)
    with pytest.raises(SetupError, match="unknown obs_kind 'lidar'"):
        EnvConfig(obs_kind="lidar")


@pytest.mark.parametrize("setup", ["gaussian_positional", "categorical_positional", "gaussian_radar",
                                   "categorical_radar"])
def test_gymnasium_make_builds_each_setup_and_it_passes_the_checker(setup):
    import gymnasium as gym

    from pipeline.usv.env import env_id

    env = gym.make(env_id(setup), radar_size=16)
    assert (env.unwrapped.action_type, env.unwrapped.cfg.obs_kind) == parse_setup(setup)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("action", [40, -1, 3.7, np.float64(3.0), True, None, "3", np.array([1, 2])])
def test_a_categorical_action_must_be_one_integer_bin(action):
    from pipeline.usv.env import ActionError

    env = USVEnv(EnvConfig(obs_kind="positional"), "categorical")
    env.reset(seed=0)
    with pytest.raises(ActionError, match="expected an integer bin in 0..39"):
        env.step(action)
    env.step(np.int64(39))  # the last bin is fine, and so is a numpy integer
    env.step(0)


@pytest.mark.parametrize("action", [np.array([np.nan]), None, np.array([np.inf]), [1.0, 2.0]])
def test_a_non_finite_or_missing_gaussian_action_is_refused_and_the_state_kept(action):
    from pipeline.usv.env import ActionError

    env = USVEnv(EnvConfig(obs_kind="positional"), "gaussian")
    env.reset(seed=0)
    heading = env.batch.heading.copy()
    with pytest.raises(ActionError, match="finite heading adjustment"):
        env.step(action)
    assert np.array_equal(env.batch.heading, heading) and np.isfinite(env.batch.heading).all()
    env.step(np.array([45.0]))  # beyond the range is clipped to +-30 degrees, as a Box action space allows
    assert np.isfinite(env.batch.heading).all()


@pytest.mark.parametrize("field", ["start", "heading", "goal"])
def test_a_reset_to_a_non_finite_scenario_is_refused(field):
    from pipeline.usv.env import ActionError

    env = USVEnv(EnvConfig(obs_kind="positional"), "gaussian")
    scen = scenario_from_polar(EnvConfig(), np.array([80.0]), np.array([0.0]))
    bad = scen._replace(**{field: np.full_like(getattr(scen, field), np.nan)})
    with pytest.raises(ActionError, match=f"scenario {field}"):
        env.reset(seed=0, options={"scenario": bad})


def test_a_goal_beyond_the_declared_observation_space_is_refused():
    with pytest.raises(SetupError, match="observation space declares"):
        EnvConfig(goal_distance=900.0)
    with pytest.raises(SetupError, match="start_max < bounds_radius"):
        EnvConfig(bounds_radius=90.0)
