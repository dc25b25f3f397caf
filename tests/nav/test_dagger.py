"""DAgger: the aggregate holds the learner's own states, labelled as the expert would, and at
equal trained samples it navigates at least as well as BC; a killed DAgger phase resumes exactly."""

import numpy as np
import pytest
import torch

from pipeline.nav.algorithms.a2c import A2CConfig
from pipeline.nav.algorithms.bc import BCConfig
from pipeline.nav.algorithms.dagger import DAgger, DAggerConfig, expert_mask
from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from pipeline.nav.evaluation import run_episodes
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.schedule import TrainConfig, parse_schedule
from pipeline.nav.train import Interrupted, run_schedule
from pipeline.scenes.graph import distances_to
from tests.nav.conftest import grid_scene
from tests.nav.test_datasets_bc import dataset

TARGETS = [0, 37, 66, 99]


def setup(seed=3):
    g = grid_scene(w=5, h=5, dim=16, seed=seed)
    return g, SceneSet([NavScene.from_scene(g, TARGETS)]), [dataset(g, TARGETS)]


def cfg(**kw):
    return TrainConfig(frames_per_unit=40000, hidden=32, progress=False, log_every_updates=5,
                       bc=BCConfig(batch_size=64),
                       dagger=DAggerConfig(batch_size=64, num_envs_per_scene=16, rollout_steps=10, updates_per_round=8),
                       **kw)


def test_expert_mask_is_the_shortest_path_actions():
    g, ss, _ = setup()
    env = NavEnv(ss, 8, EnvConfig(), torch.Generator().manual_seed(0))
    mask = expert_mask(ss, env).numpy()
    d = distances_to(g.graph, np.array(TARGETS))
    for b in range(env.num_envs):
        row, s = int(env.pair[b]), int(env.state[b])
        nxt = g.graph[s]
        want = [(n >= 0) and d[row, n] == d[row, s] - 1 for n in nxt]
        assert mask[b].tolist() == want and any(want)


def _off_path(hist: np.ndarray, target: np.ndarray, d: np.ndarray, row_of: dict) -> np.ndarray:
    """Samples whose history holds a move that is not a shortest-path step to their target
    (a repeated state, the "current" form's padding, counts as none)."""
    rows = np.array([row_of[int(t)] for t in target])
    a, b = hist[:, :-1], hist[:, 1:]
    moved = a != b
    worse = d[rows[:, None], b] != d[rows[:, None], a] - 1
    return (moved & worse).any(1)


def test_aggregate_covers_states_off_the_expert_paths():
    g, ss, data = setup()
    model = SiameseActorCritic(ss.feature_dim, ss.names, 32, generator=torch.Generator().manual_seed(0))
    dc = DAggerConfig(batch_size=64, num_envs_per_scene=16, rollout_steps=10, updates_per_round=4, beta_decay=0.0)
    tr = DAgger(model, ss, data, dc, np.random.default_rng(0), torch.Generator().manual_seed(0))
    n0 = len(tr.target[0])
    d = distances_to(g.graph, np.array(TARGETS))
    row_of = {t: i for i, t in enumerate(TARGETS)}
    assert not _off_path(tr.hist[0].numpy(), tr.target[0].numpy(), d, row_of).any()  # the BC seed: expert paths only
    for _ in range(8):  # round 0 (beta 1) follows the expert; rounds 1 (beta 0) the untrained learner
        stats = tr.update(1e-3)
    assert stats["round"] == 2 and len(tr.target[0]) == n0 + 2 * 16 * 10
    new_h, new_t, new_o = tr.hist[0][n0:].numpy(), tr.target[0][n0:].numpy(), tr.optimal[0][n0:].numpy()
    round0, round1 = slice(0, 160), slice(160, 320)
    assert not _off_path(new_h[round0], new_t[round0], d, row_of).any()  # the expert's own rollouts
    assert _off_path(new_h[round1], new_t[round1], d, row_of).mean() > 0.3  # the learner wanders
    # every sample, on or off the paths, carries the expert's label for its current state
    cur = new_h[:, -1]
    rows = np.array([row_of[int(t)] for t in new_t])
    nxt = g.graph[cur]
    want = (nxt >= 0) & (d[rows[:, None], np.where(nxt >= 0, nxt, 0)] == d[rows, cur][:, None] - 1)
    assert np.array_equal(new_o, want)


def _closed_loop(model, g):
    d = distances_to(g.graph, np.array(TARGETS))
    rows, starts = np.nonzero(d > 0)
    b = run_episodes(model, 0, g.features(0), g.graph, np.array(TARGETS)[rows], starts, max_steps=100,
                     generator=torch.Generator().manual_seed(0))
    return b.success.mean(), b.steps.mean() / d[rows, starts].mean()


def test_dagger_navigates_at_least_as_well_as_bc_at_equal_samples():
    """From every start to every training target (where BC's compounding errors show), with the
    stochastic policy, after 60,000 trained samples each; means over three seeds.
    Measured: success BC 0.84 / 0.98 / 0.76, DAgger 1.00 / 0.99 / 0.93."""
    g, ss, data = setup()
    res = {}
    for algo in ("bc", "dagger"):
        s = parse_schedule("x", {"phases": [{"algorithm": algo, "budget": {"frames": 60000}}]},
                           frames_per_unit=40000, all_scenes=["grid"])
        res[algo] = np.mean([_closed_loop(run_schedule(s, ss, data, cfg(), seed=k).model.eval(), g)
                             for k in range(3)], axis=0)
    assert res["dagger"][0] >= res["bc"][0] and res["dagger"][1] <= res["bc"][1], res


def test_killed_dagger_phase_resumes_to_the_same_weights(tmp_path):
    _, ss, data = setup()
    s = parse_schedule("x", {"phases": [{"algorithm": "il", "budget": {"frames": 640}},
                                        {"algorithm": "dagger", "budget": {"frames": 2560}}]},
                       frames_per_unit=40000, all_scenes=["grid"])
    c = cfg(checkpoint_every_updates=3)
    full = run_schedule(s, ss, data, c, seed=5)
    ck = tmp_path / "resume.pt"
    for stop in (18, 9, 7):  # per call; inside the DAgger phase: at a round boundary (update 18), then mid-round
        with pytest.raises(Interrupted):
            run_schedule(s, ss, data, c, seed=5, resume_path=ck, interrupt_after_updates=stop)
    done = run_schedule(s, ss, data, c, seed=5, resume_path=ck)
    assert done.resumed
    assert all(torch.equal(a, b) for a, b in zip(done.model.state_dict().values(), full.model.state_dict().values()))
    from tests.e2e.outputs import masked

    assert masked(done.phases) == masked(full.phases) and done.phases[-1]["frames"] == full.phases[-1]["frames"]


def test_the_training_log_carries_dagger_rounds_mixing_and_aggregate_size():
    _, ss, data = setup()
    s = parse_schedule("x", {"phases": [{"algorithm": "dagger", "budget": {"frames": 2560}}]},
                       frames_per_unit=40000, all_scenes=["grid"])
    rows = run_schedule(s, ss, data, cfg(), seed=1).history
    assert rows and all(k in rows[-1] for k in ("dataset_size", "round"))
    sizes = [r["dataset_size"] for r in rows]
    assert sizes == sorted(sizes) and sizes[-1] > sizes[0]  # the aggregate only grows, round by round
    betas = [r["beta"] for r in rows if "beta" in r]
    assert betas and betas[0] == 1.0 and min(betas) < 1.0  # round 0 follows the expert, then beta decays


@pytest.mark.parametrize("bad,needle", [({"rollout_steps": 0}, "train.dagger.rollout_steps: 0"),
                                        ({"beta0": 1.5}, "must lie in \\[0, 1\\]")])
def test_bad_dagger_settings_are_named(bad, needle):
    _, ss, data = setup()
    model = SiameseActorCritic(ss.feature_dim, ss.names, 8, generator=torch.Generator().manual_seed(0))
    with pytest.raises(ValueError, match=needle):
        DAgger(model, ss, data, DAggerConfig(**bad), np.random.default_rng(0), torch.Generator())


@pytest.mark.parametrize("name", ["drl", "bc", "dagger", "gail"])
def test_every_registered_algorithm_trains_a_phase(name):
    """Each registry entry is reachable from a schedule and runs: one short phase, a record of it,
    and the weights move."""
    from pipeline.nav.algorithms.registry import ALGORITHMS

    assert set(ALGORITHMS) == {"drl", "bc", "dagger", "gail"}
    _, ss, data = setup()
    s = parse_schedule("x", {"phases": [{"algorithm": name, "budget": {"frames": 256}}]}, frames_per_unit=40000,
                       all_scenes=["grid"])
    c = TrainConfig(frames_per_unit=40000, hidden=16, progress=False, log_every_updates=1,
                    env=EnvConfig(max_episode_steps=30), drl=A2CConfig(num_envs_per_scene=8),
                    bc=BCConfig(batch_size=64),
                    dagger=DAggerConfig(batch_size=64, num_envs_per_scene=4, rollout_steps=5, updates_per_round=2))
    init = SiameseActorCritic(ss.feature_dim, ss.names, 16, generator=torch.Generator().manual_seed(0)).state_dict()
    res = run_schedule(s, ss, data, c, seed=0)
    assert [p["algorithm"] for p in res.phases] == [name] and res.phases[0]["frames"] >= 256
    assert any(not torch.equal(init[k], v) for k, v in res.model.state_dict().items() if k in init)
