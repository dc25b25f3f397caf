"""The unseen-scene test: a fresh head, the records on a scene the network never saw, the summary,
the checks, and the stage end to end on two tiny scenes."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch

from pipeline.common.params import ConfigError
from pipeline.nav.model import SiameseActorCritic, load_model
from pipeline.nav.splits import Split
from pipeline.nav.unseen_scene import (FRESH, RANDOM, check_unseen_scene, head_policy, unseen_scene_records,
                                       unseen_scene_summary, with_fresh_head)
from pipeline.stages import unseen_scene as stage
from tests.nav.conftest import corridor_scene, grid_scene
from tests.nav.test_stages import _build, _params


def _model(names=("a", "b"), dim=8, seed=0):
    torch.manual_seed(seed)
    return SiameseActorCritic(dim, list(names), hidden=16)


def test_a_fresh_head_is_seeded_and_leaves_the_model_and_the_global_rng_alone():
    model = _model()
    before = [p.clone() for p in model.parameters()]
    torch.manual_seed(123)
    expected_next = torch.rand(3)
    torch.manual_seed(123)
    one, i = with_fresh_head(model, seed=7)
    assert torch.equal(torch.rand(3), expected_next)  # the global generator did not move
    assert i == 2 and len(one.heads) == 3 and len(model.heads) == 2
    assert all(torch.equal(a, b) for a, b in zip(before, model.parameters()))
    two, _ = with_fresh_head(model, seed=7)
    other, _ = with_fresh_head(model, seed=8)
    assert torch.equal(one.heads[2].fc.weight, two.heads[2].fc.weight)
    assert not torch.equal(one.heads[2].fc.weight, other.heads[2].fc.weight)
    bound = 1 / np.sqrt(16)  # uniform in +-1/sqrt(fan_in), as every head is
    assert float(one.heads[2].fc.weight.detach().abs().max()) <= bound


def _split(scene, targets, starts):
    return Split(scene=scene.name, seed=0, train_targets=[], eval_targets=list(targets),
                 eval_starts={str(t): list(starts) for t in targets})


def test_records_cover_every_head_a_fresh_head_and_the_random_walk_at_every_cap():
    scene = grid_scene(dim=8, name="held")
    split = _split(scene, [5, 20], [0, 1, 2, 30])
    model = _model()
    rec = unseen_scene_records(model, scene, split, caps=[10_000, 3], seed=0)
    assert list(dict.fromkeys(rec.policy)) == [head_policy("a"), head_policy("b"), FRESH, RANDOM]
    assert (rec.groupby("policy", sort=False).size() == 8).all()
    assert (rec.scene == "held").all()
    assert (rec.success_10000 == rec.success).all()
    assert (rec.success_3 == (rec.success & (rec.steps <= 3))).all()
    assert (rec.steps[~rec.success] == 10_000).all()  # a failure runs to the longest cap
    assert (rec.final_distance[rec.success] == 0).all() and (rec.shortest > 0).all()
    again = unseen_scene_records(model, scene, split, caps=[3, 10_000], seed=0)
    pd.testing.assert_frame_equal(rec, again)
    assert not unseen_scene_records(model, scene, split, caps=[3, 10_000], seed=1).equals(rec)


def test_records_refuse_a_scene_the_network_has_a_head_for():
    scene = grid_scene(dim=8, name="a")
    with pytest.raises(ValueError, match="not trained on 'a'; this one has its head"):
        unseen_scene_records(_model(), scene, _split(scene, [5], [0]), caps=[10], seed=0)
    with pytest.raises(ValueError, match="positive step caps"):
        unseen_scene_records(_model(), grid_scene(dim=8, name="x"), _split(scene, [5], [0]), caps=[], seed=0)


def test_summary_by_hand():
    rec = pd.DataFrame({
        "policy": ["p", "p", "p", "q"], "target": [1, 1, 2, 1], "steps": [4, 100, 100, 2],
        "success": [True, False, False, True], "final_distance": [0, 3, 7, 0],
        "success_10": [True, False, False, True], "success_100": [True, False, False, True]})
    s = unseen_scene_summary(rec)
    assert list(s.index) == ["p", "q"]
    assert s.loc["p", "success_10"] == pytest.approx(1 / 3) and s.loc["p", "mean_steps"] == pytest.approx(68)
    assert s.loc["p", "targets_reached"] == 1 and s.loc["p", "targets"] == 2
    assert s.loc["p", "failed_median_distance"] == 5 and np.isnan(s.loc["q", "failed_median_distance"])


def _check_params(**unseen):
    return {"scenes": {"names": ["a", "b", "c"]}, "schedules": {"il1": {"phases": []}, "own": {"scenes": ["a"]}},
            "unseen_scene": {"scene": None, "schedule": "il1", "caps": [10, 100], **unseen}}


def test_check_unseen_scene():
    assert check_unseen_scene(_check_params()) == ("c", ["a", "b"])  # null: the last scene
    assert check_unseen_scene(_check_params(scene="a")) == ("a", ["b", "c"])
    one = _check_params()
    one["scenes"]["names"] = ["a"]
    assert check_unseen_scene(one) == ("a", [])  # nothing to train on: the stage says so
    for bad, msg in ((dict(scene="z"), "unseen_scene.scene: 'z'; must be one of scenes.names (a, b, c)"),
                     (dict(schedule="drl9"), "unseen_scene.schedule: 'drl9'; valid: il1, own"),
                     (dict(schedule="own"), "schedules.own names its own scenes"),
                     (dict(caps=[0]), "unseen_scene.caps: [0]"), (dict(caps=[]), "unseen_scene.caps: []"),
                     (dict(caps=[True]), "unseen_scene.caps: [True]")):
        with pytest.raises(ConfigError, match=msg.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")
                           .replace("]", r"\]")):
            check_unseen_scene(_check_params(**bad))


def test_the_stage_trains_without_the_held_out_scene_and_runs_on_it(tmp_path):
    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)  # scenes g (grid) and c (corridor), split 0, experts, datasets
    params = _params(il1={"phases": [{"algorithm": "il", "budget": {"units": 1}}]})
    params["unseen_scene"] = {"scene": "c", "schedule": "il1", "caps": [5, 50], "seed": 0}
    r = stage.run(0, params, root=tmp_path)
    out = tmp_path / "evaluations/unseen_scene/seed0"
    model = load_model(out / "model.pt")
    assert model.scene_names == ["g"]  # trained without c
    rec = pd.read_csv(out / "episodes.csv")
    assert list(dict.fromkeys(rec.policy)) == [head_policy("g"), FRESH, RANDOM]
    assert (rec.scene == "c").all() and (rec.groupby("policy").size() == 3).all()  # c: 1 target x 3 starts
    summary = json.loads((out / "summary.json").read_text())
    assert summary["held_out"] == "c" and summary["trained_on"] == ["g"] and summary["caps"] == [5, 50]
    assert set(summary["policies"]) == {head_policy("g"), FRESH, RANDOM}
    assert summary["policies"][RANDOM]["success_50"] == pytest.approx(rec[rec.policy == RANDOM].success_50.mean())
    assert r["summary"].loc[FRESH, "trials"] == 3
    assert not (tmp_path / "models/nav/.resume/unseen_scene/seed0.pt").exists()
    # one scene: nothing to train on, and the summary says so
    params["scenes"]["names"] = ["c"]
    assert "no other scene" in stage.run(0, params, root=tmp_path)["skipped"]
    assert "skipped" in json.loads((out / "summary.json").read_text()) and not (out / "model.pt").exists()
    # a missing input is named before anything trains
    params["scenes"]["names"] = ["g", "c", "nowhere"]
    params["unseen_scene"]["scene"] = "nowhere"
    with pytest.raises(ConfigError, match="nowhere.h5: not found"):
        stage.run(0, params, root=tmp_path)


def test_the_table_by_hand():
    from pipeline.nav.unseen_scene import unseen_scene_markdown

    unseen = pd.DataFrame({
        "seed": 0, "scene": "c", "policy": [head_policy("g"), head_policy("g"), FRESH, FRESH, RANDOM, RANDOM],
        "target": [2, 2, 2, 2, 2, 2], "start": [0, 1] * 3, "steps": [50, 50, 50, 3, 20, 40],
        "success": [False, False, False, True, True, True], "shortest": 2, "final_distance": [4, 6, 1, 0, 0, 0],
        "success_5": [False, False, False, True, False, False], "success_50": [False, False, False, True, True, True]})
    lines = unseen_scene_markdown(unseen, "c").splitlines()
    assert lines[0].startswith("| policy on c | success within 5 steps | success within 50 steps | mean steps (a failure at 50)")
    assert lines[2] == "| head of g | 0.0% | 0.0% | 50 | 0 of 1 | 5 | 1 |"
    assert lines[3] == "| fresh head | 50.0% | 50.0% | 26 | 1 of 1 | 1 | 1 |"
    assert lines[4] == "| random walk | 0.0% | 100.0% | 30 | 1 of 1 | - | 1 |"
    assert len(lines) == 5
    assert unseen_scene_markdown(pd.DataFrame(), "c", skipped="one scene") == "Not run: one scene.\n"


def test_the_schedule_trained_with_the_scene_joins_the_table_by_hand():
    from pipeline.nav.unseen_scene import unseen_scene_markdown, with_scene_rows

    unseen = pd.DataFrame({
        "seed": 0, "scene": "c", "policy": [RANDOM, RANDOM], "target": [2, 2], "start": [0, 1], "steps": [20, 40],
        "success": [True, True], "shortest": 2, "final_distance": [0, 0], "success_5": [False, False],
        "success_50": [True, True]})
    # the evaluate stage's trials of the schedule on c (cap 50): 3 steps, 30 steps, a failure at 50
    own = pd.DataFrame({"schedule": "il1", "seed": 0, "scene": "c", "target": 2, "start": [0, 1, 2],
                        "steps": [3, 30, 50], "success": [True, True, False], "shortest": 2})
    rows = with_scene_rows(own, "IL 1 with c", [5, 50], eval_cap=50)
    assert rows["success_5"].tolist() == [True, False, False] and rows["success_50"].tolist() == [True, True, False]
    lines = unseen_scene_markdown(pd.concat([unseen, rows], ignore_index=True), "c").splitlines()
    assert lines[-1] == "| IL 1 with c | 33.3% | 66.7% | 28 | 1 of 1 | - | 1 |"
    # a cap beyond the evaluation's own is not scored: shown as "-", not as a failure
    late = with_scene_rows(own, "IL 1 with c", [5, 500], eval_cap=50)
    assert late["success_500"].isna().all()
    assert unseen_scene_markdown(late, "c").splitlines()[-1] == "| IL 1 with c | 33.3% | - | 28 | 1 of 1 | - | 1 |"


def test_the_report_stage_reads_every_seed_and_says_when_the_test_could_not_run(tmp_path):
    from pipeline.stages import unseen_scene_report

    params = {"scenes": {"names": ["g", "c"]}, "schedules": {"il1": {"phases": []}}, "train": {"seeds": [0, 1]},
              "unseen_scene": {"scene": None, "schedule": "il1", "caps": [5, 50], "seed": 0}}
    for seed in (0, 1):
        d = tmp_path / f"evaluations/unseen_scene/seed{seed}"
        d.mkdir(parents=True)
        pd.DataFrame({"scene": "c", "policy": [RANDOM], "target": [2], "start": [seed], "steps": [10 * (seed + 1)],
                      "success": [True], "shortest": [2], "final_distance": [0], "success_5": [False],
                      "success_50": [True]}).to_csv(d / "episodes.csv", index=False)
        (d / "summary.json").write_text("{}")
    md = unseen_scene_report.run(params, tmp_path)
    assert "held out: c" in md and "`il1` on g" in md
    assert "| random walk | 0.0% | 100.0% | 15 | 1 of 1 | - | 2 |" in md  # both seeds' trials
    (tmp_path / "evaluations/unseen_scene/seed1/summary.json").write_text('{"skipped": "one scene"}')
    (tmp_path / "evaluations/unseen_scene/seed0/summary.json").write_text('{"skipped": "one scene"}')
    assert "Not run: one scene." in unseen_scene_report.run(params, tmp_path)
    (tmp_path / "evaluations/unseen_scene/seed1/summary.json").unlink()
    with pytest.raises(FileNotFoundError, match="seed1/summary.json: missing"):
        unseen_scene_report.run(params, tmp_path)
