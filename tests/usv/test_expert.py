import numpy as np
import pytest

from pipeline.usv.env import END_GOAL, EnvConfig, SetupError
from pipeline.usv.expert import DemonstrationError, Demonstrations, ExpertConfig, collect_demonstrations


def _tiny(**over):
    fields = dict(obs=np.zeros((5, 6), np.float32), actions=np.zeros(5), positions=np.zeros((7, 2)),
                  goals=np.zeros((2, 2)), episode_lengths=np.array([2, 3]), ends=np.array([1, 1]),
                  obs_kind="positional", radar_size=32)
    fields.update(over)
    return Demonstrations(**fields)


def test_accepts_consistent_shapes():
    d = _tiny()
    assert d.n_episodes == 2 and d.last_step_mask().tolist() == [False, True, False, False, True]
    assert [len(p) for p in d.episode_paths()] == [3, 4]


@pytest.mark.parametrize("field,value,msg", [
    ("obs", np.zeros((4, 6), np.float32), "obs shape"),
    ("obs", np.zeros((5, 7), np.float32), "obs shape"),
    ("actions", np.zeros(6), "actions shape"),
    ("positions", np.zeros((5, 2)), "positions shape"),
    ("goals", np.zeros((3, 2)), "goals shape"),
    ("ends", np.zeros(1), "ends shape"),
    ("episode_lengths", np.array([5, 0]), "episode_lengths must be >= 1"),
    ("actions", np.full(5, 31.0), "within"),
])
def test_rejects_mismatched_shapes(field, value, msg):
    with pytest.raises(DemonstrationError, match=msg):
        _tiny(**{field: value})


def test_save_load_roundtrip_and_wrong_file(tmp_path):
    d = _tiny()
    path = tmp_path / "d.npz"
    d.save(path)
    back = Demonstrations.load(path, EnvConfig(obs_kind="positional"))
    assert np.array_equal(back.obs, d.obs) and back.obs_kind == "positional"
    with pytest.raises(DemonstrationError, match=r"d\.npz: observations have 6 features.*expects 259"):
        Demonstrations.load(path, EnvConfig(obs_kind="radar", radar_size=16))
    bad = tmp_path / "bad.npz"
    np.savez(bad, obs=np.zeros((3, 6)), actions=np.zeros(4))
    with pytest.raises(DemonstrationError, match="bad.npz: not a valid demonstration file"):
        Demonstrations.load(bad)


def test_expert_demonstrations_are_35_clean_successes():
    cfgs = {"radar": EnvConfig(obs_kind="radar", radar_size=16), "positional": EnvConfig(obs_kind="positional")}
    demos = collect_demonstrations(cfgs, ExpertConfig(), np.random.default_rng(0))
    r, p = demos["radar"], demos["positional"]
    assert r.n_episodes == p.n_episodes == 35
    assert np.array_equal(r.actions, p.actions) and np.all(r.ends == END_GOAL)
    closest = min(np.linalg.norm(path, axis=1).min() for path in r.episode_paths())
    assert closest >= 10.0
    # variability: the passing side differs between trajectories, and so does the length
    def side(path):
        a, b = path[-1] - path[0], path[len(path) // 2] - path[0]
        return np.sign(a[0] * b[1] - a[1] * b[0])
    sides = [side(path) for path in r.episode_paths()]
    assert len(set(sides)) == 2 and len(set(r.episode_lengths.tolist())) > 1
    again = collect_demonstrations(cfgs, ExpertConfig(), np.random.default_rng(0))["radar"]
    assert np.array_equal(again.obs, r.obs)


def test_a_demonstration_gap_changes_the_recordings_and_none_changes_nothing():
    import dataclasses

    from pipeline.usv.env import EnvConfig
    from pipeline.usv.expert import DemoGapConfig, ExpertConfig, collect_demonstrations

    cfgs = {"radar": EnvConfig(obs_kind="radar", radar_size=16), "positional": EnvConfig(obs_kind="positional")}
    ex = ExpertConfig(n_trajectories=4)
    plain = collect_demonstrations(cfgs, ex, np.random.default_rng(3))
    neutral = collect_demonstrations(cfgs, ex, np.random.default_rng(3), gap=DemoGapConfig())
    assert np.array_equal(plain["radar"].obs, neutral["radar"].obs) and not DemoGapConfig().active
    noisy = collect_demonstrations(cfgs, ex, np.random.default_rng(3), gap=DemoGapConfig(radar_speckle=0.3,
                                                                                          radar_clutter=0.05))
    # the same runs (same positions), only the recorded radar images differ, within [0, 1]
    assert np.array_equal(plain["radar"].positions, noisy["radar"].positions)
    img = 16 * 16
    assert not np.array_equal(plain["radar"].obs[:, :img], noisy["radar"].obs[:, :img])
    assert np.array_equal(plain["radar"].obs[:, img:], noisy["radar"].obs[:, img:])
    assert 0.0 <= noisy["radar"].obs[:, :img].min() and noisy["radar"].obs[:, :img].max() <= 1.0
    assert np.array_equal(plain["positional"].obs, noisy["positional"].obs)
    slow = collect_demonstrations(cfgs, ex, np.random.default_rng(3), gap=DemoGapConfig(tau=2.0, helm_noise_deg=6.0))
    assert not np.array_equal(plain["radar"].positions[:10], slow["radar"].positions[:10])
    assert dataclasses.replace(DemoGapConfig(), keep_failures=True).active
    with pytest.raises(SetupError, match="usv.demo_gap.tau: -1"):
        DemoGapConfig(tau=-1.0)
