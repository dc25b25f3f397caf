"""The training monitor: fixed-episode probes against hand-checkable cases, the random-walk
reference, and its records inside a schedule run (points, phase ends, resume)."""

import math

import numpy as np
import torch

from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.quality import (
    AccuracyProbe,
    Monitor,
    MonitorConfig,
    ProbeScene,
    QualityProbe,
    summarise,
    training_target_probe,
)
from pipeline.nav.train import run_schedule
from tests.nav.test_train import sched, tiny_cfg, tiny_setup


def _forward_model(ss, action=0, scale=50.0):
    """A real network whose policy head is rigged to prefer ``action`` overwhelmingly."""
    model = SiameseActorCritic(ss.feature_dim, ss.names, 16, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        for head in model.heads:
            head.policy.weight.zero_()
            head.policy.bias.zero_()
            head.policy.bias[action] = scale
    return model


def test_probe_ratio_of_a_policy_that_walks_the_corridor():
    # corridor: forward (action 0) moves +1; target 4; start s needs 4 - s forward steps (the shortest path)
    ss, _ = tiny_setup()
    corridor = ss.scenes[1]
    starts = np.array([0, 1, 2, 3])
    probe = QualityProbe((ProbeScene("corridor", 1, corridor.features, corridor.graph, np.full(4, 4), starts,
                                     4 - starts),), max_steps=50)
    out = probe(_forward_model(ss, action=0))["corridor"]
    assert out == {"length": 2.5, "shortest": 2.5, "ratio": 1.0, "success": 1.0}
    back = probe(_forward_model(ss, action=3))["corridor"]  # always backward: never arrives, every episode at the cap
    assert back["success"] == 0.0 and back["length"] == 50.0 and math.isclose(back["ratio"], 20.0)


def test_probe_is_repeatable_and_random_walk_is_worse_than_shortest():
    ss, _ = tiny_setup()
    probe = training_target_probe(ss, starts_per_target=5, max_steps=200, seed=3)
    assert probe.episodes == 5 * (3 + 2)
    model = SiameseActorCritic(ss.feature_dim, ss.names, 16, generator=torch.Generator().manual_seed(1))
    assert probe(model) == probe(model)  # a fresh generator of the probe's seed per call
    rw = summarise(probe.random_walk())
    assert rw["ratio"] > 1.5 and all(s.shortest.min() > 0 for s in probe.scenes)


def test_training_target_probe_keeps_its_draw_at_or_below_the_target_cap():
    ss, _ = tiny_setup()  # 3 and 2 training targets
    plain = training_target_probe(ss, starts_per_target=5, max_steps=200, seed=3)
    at_cap = training_target_probe(ss, starts_per_target=5, max_steps=200, seed=3, max_targets=3)
    for a, b in zip(plain.scenes, at_cap.scenes):
        assert np.array_equal(a.targets, b.targets) and np.array_equal(a.starts, b.starts)
    one = training_target_probe(ss, starts_per_target=5, max_steps=200, seed=3, max_targets=1)
    for sc, probe in zip(ss.scenes, one.scenes):
        (target,) = set(probe.targets.tolist())
        assert target in set(np.asarray(sc.train_targets).tolist()) and len(probe.targets) == 5
    assert [p.targets.tolist() for p in one.scenes] == \
        [p.targets.tolist() for p in training_target_probe(ss, starts_per_target=5, max_steps=200, seed=3,
                                                           max_targets=1).scenes]


def test_accuracy_probe_matches_hand_count():
    ss, data = tiny_setup()
    model = _forward_model(ss, action=0)
    acc = AccuracyProbe(ss, (None, data[1]))(model)
    # every corridor sample's target is reachable; forward is optimal exactly where the target lies ahead
    d = data[1]
    expected = float(np.mean((d.optimal & 1) > 0))
    assert list(acc) == ["corridor"] and math.isclose(acc["corridor"], expected)


def test_monitor_records_points_and_phase_ends():
    ss, data = tiny_setup()
    cfg = tiny_cfg(monitor=MonitorConfig(points=3, starts_per_target=2, max_steps=40))
    monitor = Monitor({"train": training_target_probe(ss, starts_per_target=2, max_steps=40, seed=0)},
                      {"bc_train": AccuracyProbe(ss, tuple(data))})
    s = sched([{"algorithm": "bc", "budget": {"frames": 96}}, {"algorithm": "drl", "budget": {"frames": 200}}])
    res = run_schedule(s, ss, data, cfg, seed=0, monitor=monitor)
    assert len(res.quality) == 1 + 3 * 2  # before training, then 3 points per phase
    assert [r["phase"] for r in res.quality] == [0, 0, 0, 0, 1, 1, 1]
    frames = [r["frames"] for r in res.quality]
    assert frames == sorted(frames) and frames[0] == 0 and frames[-1] == res.phases[-1]["end_frames"]
    secs = [r["seconds"] for r in res.quality]
    assert secs == sorted(secs)
    for ph in res.phases:  # the last measurement of each phase is its end
        last = [r for r in res.quality if r["phase"] == ph["phase"]][-1]
        assert last["frames"] == ph["end_frames"]
        assert ph["final_episode_length"] == last["train/length"] and ph["final_accuracy"] == last["bc_train/accuracy"]
    # the monitor does not change training: same weights as a run without it
    plain = run_schedule(s, ss, data, tiny_cfg(), seed=0)
    assert all(torch.equal(a, b) for a, b in zip(res.model.state_dict().values(), plain.model.state_dict().values()))


def test_monitor_survives_resume(tmp_path):
    from pipeline.nav.train import Interrupted

    ss, data = tiny_setup()
    cfg = tiny_cfg(monitor=MonitorConfig(points=2, starts_per_target=2, max_steps=40), checkpoint_every_updates=1)
    monitor = Monitor({"train": training_target_probe(ss, starts_per_target=2, max_steps=40, seed=0)}, {})
    s = sched([{"algorithm": "drl", "budget": {"frames": 400}}])
    ck = tmp_path / "ck.pt"
    try:
        run_schedule(s, ss, data, cfg, seed=0, resume_path=ck, monitor=monitor, interrupt_after_updates=6)
    except Interrupted:
        pass
    resumed = run_schedule(s, ss, data, cfg, seed=0, resume_path=ck, monitor=monitor)
    full = run_schedule(s, ss, data, cfg, seed=0, monitor=monitor)
    strip = lambda q: [{k: v for k, v in r.items() if k != "seconds"} for r in q]  # noqa: E731
    assert resumed.resumed and strip(resumed.quality) == strip(full.quality) and len(full.quality) == 3
