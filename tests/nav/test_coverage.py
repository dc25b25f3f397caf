"""The coverage ladder: rung splits, the nearest training target, the table by hand, the stages on
tiny scenes (a rung of every state retrains and rescores exactly what train@ and evaluate@ did)."""

import json

import numpy as np
import pandas as pd
import pytest

from pipeline.common.io import write_json
from pipeline.common.params import ConfigError
from pipeline.nav.coverage import check_coverage, nearest_training_target, parse_rung, rung_dir, rung_label, rung_split
from pipeline.nav.ladder import ladder_markdown, ladder_table
from pipeline.nav.evaluation import load_scenes
from pipeline.nav.splits import Split, make_split
from pipeline.scenes.contract import write_scene
from pipeline.scenes.experts import compute_experts, write_table
from pipeline.stages import coverage as coverage_stage
from pipeline.stages import coverage_report as coverage_report_stage
from pipeline.stages import datasets as datasets_stage
from pipeline.stages import evaluate as evaluate_stage
from pipeline.stages import train as train_stage
from tests.nav.conftest import corridor_scene, grid_scene


def _split(n=12, eval_targets=(3, 7)):
    return Split(scene="s", seed=0, train_targets=[0], eval_targets=list(eval_targets),
                 eval_starts={str(t): [0, 1] for t in eval_targets})


def test_rungs_keep_the_evaluation_trials_and_nest_their_training_targets():
    base = _split()
    rungs = {r: rung_split(base, 12, r, seed=4) for r in (2, 5, 0.5, None)}
    for s in rungs.values():
        assert s.eval_targets == [3, 7] and s.eval_starts == base.eval_starts
        assert not set(s.train_targets) & {3, 7}
    assert [len(rungs[r].train_targets) for r in (2, 5, 0.5, None)] == [2, 5, 5, 10]
    assert set(rungs[2].train_targets) < set(rungs[5].train_targets) < set(rungs[None].train_targets)
    assert rungs[None].train_targets == [0, 1, 2, 4, 5, 6, 8, 9, 10, 11]
    assert rung_split(base, 12, 5, seed=4) == rungs[5]  # seeded
    assert rung_split(base, 12, 5, seed=5).train_targets != rungs[5].train_targets
    with pytest.raises(ConfigError, match="coverage.rungs: 11 training targets for scene s, which has 10 states "
                                          "that are not evaluation targets; expected a whole number 1..10"):
        rung_split(base, 12, 11, seed=4)


def test_parse_rung_and_labels():
    assert [parse_rung(x) for x in ("5", 5, "0.25", "None", "null", "all", None)] == [5, 5, 0.25, None, None, None, None]
    assert [rung_label(r) for r in (5, 0.25, None)] == ["5", "0.25", "all"]
    for bad in ("0", "1.5", "-3", "many", True):
        with pytest.raises(ConfigError, match="coverage.rungs"):
            parse_rung(bad)
    assert rung_dir(0, None, "il1").as_posix() == "data/coverage/seed0/TNone/il1"  # as DVC renders a null


def _params(**cov):
    return {"train": {"seeds": [0, 1]}, "evaluation": {"max_steps": 1000},
            "schedules": {"il1": {"phases": []}, "drl1": {"phases": []}, "own": {"phases": [], "scenes": ["a"]}},
            "coverage": {"seeds": [0], "rungs": [5, None], "schedules": ["il1"], "short_cap": 500, **cov}}


@pytest.mark.parametrize("cov, message", [
    ({"seeds": [2]}, r"coverage.seeds: \[2\] not in train.seeds \[0, 1\]"),
    ({"seeds": "0"}, "coverage.seeds: '0'; expected a list"),
    ({"rungs": []}, "coverage.rungs: \\[\\]; expected a non-empty list"),
    ({"rungs": [None, "all"]}, "a rung is listed twice"),
    ({"rungs": [5, 0]}, "coverage.rungs: 0; expected a whole number >= 1"),
    ({"schedules": ["nope"]}, "coverage.schedules: 'nope' in \\['nope'\\]; valid: drl1, il1, own"),
    ({"schedules": ["own"]}, "name their own scenes"),
    ({"short_cap": 2000}, "coverage.short_cap: 2000; expected a whole number of steps in 1..1000"),
])
def test_bad_coverage_settings_are_refused_in_one_line(cov, message):
    with pytest.raises(ConfigError, match=message):
        check_coverage(_params(**cov))


def test_no_seeds_is_off_whatever_the_rungs():
    assert check_coverage(_params(seeds=[], rungs=[])) == []
    assert check_coverage(_params()) == [5, None]


def test_nearest_training_target_counts_steps_to_the_unseen_target():
    c = corridor_scene(n=6)  # forward +1, backward -1
    s = Split(scene="c", seed=0, train_targets=[0, 1], eval_targets=[4, 2], eval_starts={"4": [0], "2": [0]})
    assert nearest_training_target(c.graph, s) == {4: 3, 2: 1}
    g = c.graph.copy()
    g[3, 0] = -1  # 3 -> 4 blocked: no training target reaches 4 any more
    assert nearest_training_target(g, s) == {4: -1, 2: 1}


def test_ladder_table_by_hand():
    rows = []
    # rung 5: target A (nearest 1): steps 2, 4 of shortest 2 (both succeed; median ratio 1.5, within
    # 2x); target B (nearest 7): one success in 10 of shortest 5, one failure at the cap (median 11)
    for target, near, trials in ((0, 1, [(2, True), (4, True)]), (1, 7, [(10, True), (100, False)])):
        for start, (steps, ok) in enumerate(trials):
            rows.append({"rung": "5", "schedule": "il1", "seed": 0, "scene": "s", "target": target, "start": start,
                         "steps": steps, "success": ok, "shortest": 2 if target == 0 else 5, "nearest": near,
                         "train_targets": 5})
    t = ladder_table(pd.DataFrame(rows), cap=100, short_cap=8)
    [r] = t.to_dict(orient="records")
    assert r["success"] == 0.75 and r["within 8"] == 0.5
    assert r["steps / shortest"] == pytest.approx((1 + 2 + 2 + 20) / 4)
    assert r["SPL"] == pytest.approx((1 + 0.5 + 0.5 + 0) / 4)
    assert r["pairs <= 2x"] == 0.5
    assert r["success, nearest 1-2"] == 1.0 and r["pairs, nearest 1-2"] == 1
    assert np.isnan(r["success, nearest 3-5"]) and r["pairs, nearest 3-5"] == 0
    assert r["success, nearest 6+"] == 0.5 and r["pairs, nearest 6+"] == 1
    md = ladder_markdown(t, cap=100, short_cap=8, seconds={"5/il1": 12.4}, heldout={"5/il1": 0.8125})
    assert "| 5 | il1 | 5-5 | 75.0 % | 50.0 % | 6.2 | 0.500 | 50.0 % | 100.0 % (1) | - | 50.0 % (1) | 81.2 % | 12 |" in md


SCHEDULES = {"il1_drl1": {"phases": [{"algorithm": "il", "budget": {"units": 1}},
                                     {"algorithm": "drl", "budget": {"units": 1}}]}}


def _stage_root(root):
    """Two tiny scenes with every pair in the expert table, split 0 training on every
    non-evaluation state (as the default split does), and its BC samples."""
    for sc in (grid_scene(w=3, h=2, dim=8, name="g"), corridor_scene(n=8, dim=8, name="c")):
        write_scene(root / "data/scenes" / f"{sc.name}.h5", sc)
        split = make_split(sc.graph, scene=sc.name, seed=3, num_eval_targets=2, num_starts=4, num_train_targets=None)
        write_json(root / "data/splits/seed0" / f"{sc.name}.json", split.to_dict())
        write_table(root / "data/experts" / f"{sc.name}.h5", compute_experts(sc), {})  # every pair, as the stage
        datasets_stage.run(sc.name, root / "data/scenes" / f"{sc.name}.h5", root / "data/experts" / f"{sc.name}.h5",
                           root / "data/splits/seed0" / f"{sc.name}.json", 0,
                           root / "data/datasets/seed0" / f"{sc.name}.npz", root / "data/datasets/seed0" / f"{sc.name}.json")
    return {"scenes": {"names": ["g", "c"]},
            "train": {"seeds": [0], "datasets_seed": 0, "frames_per_unit": 160, "samples_per_unit": 160, "hidden": 16,
                      "progress": False, "log_every_updates": 1, "monitor": {"points": 2, "starts_per_target": 2},
                      "env": {"max_episode_steps": 30}, "drl": {"num_envs_per_scene": 4}, "bc": {"batch_size": 32}},
            "evaluation": {"seed": 0, "max_steps": 60},
            "schedules": SCHEDULES,
            "coverage": {"seeds": [0], "rungs": [3, None], "schedules": ["il1_drl1"], "short_cap": 20}}


def test_a_rung_of_every_state_retrains_and_rescores_what_train_and_evaluate_did(tmp_path):
    params = _stage_root(tmp_path)
    summary = coverage_stage.run(0, "None", "il1_drl1", params, root=tmp_path)
    out = rung_dir(0, "None", "il1_drl1", tmp_path)
    ep = pd.read_csv(out / "episodes.csv")
    # the same network and trials as the pipeline's own stages (whose monitor does not change training)
    train_stage.run("il1_drl1", 0, params, root=tmp_path)
    ref = evaluate_stage.run("il1_drl1", 0, load_scenes(["g", "c"], tmp_path / "data/scenes", tmp_path / "data/splits/seed0"),
                             model_path=tmp_path / "models/nav/il1_drl1/seed0/model.pt", max_steps=60, eval_seed=0)
    cols = ["scene", "target", "start", "steps", "success", "shortest"]
    pd.testing.assert_frame_equal(ep[cols], ref[cols], check_dtype=False)
    for n in ("g", "c"):
        base = json.loads((tmp_path / "data/splits/seed0" / f"{n}.json").read_text())
        assert json.loads((out / "splits" / f"{n}.json").read_text())["train_targets"] == base["train_targets"]
    assert (ep["rung"] == "all").all() and (ep["nearest"] >= 1).all()
    assert summary["train_targets"] == {n: len(json.loads((tmp_path / "data/splits/seed0" / f"{n}.json").read_text())
                                               ["train_targets"]) for n in ("g", "c")}
    assert set(summary["heldout_accuracy"]) == {"g", "c"} and [p["algorithm"] for p in summary["phases"]] == ["bc", "drl"]
    assert not (tmp_path / "models/nav/.resume/coverage-TNone-il1_drl1/seed0.pt").exists()


def test_a_smaller_rung_trains_on_fewer_targets_and_the_report_draws_the_ladder(tmp_path):
    params = _stage_root(tmp_path)
    for rung in ("3", "None"):
        coverage_stage.run(0, rung, "il1_drl1", params, root=tmp_path)
    small = pd.read_csv(rung_dir(0, "3", "il1_drl1", tmp_path) / "episodes.csv")
    assert set(small["train_targets"]) == {3} and (small["rung"].astype(str) == "3").all()
    for n in ("g", "c"):
        few = json.loads((rung_dir(0, "3", "il1_drl1", tmp_path) / "splits" / f"{n}.json").read_text())
        every = json.loads((rung_dir(0, "None", "il1_drl1", tmp_path) / "splits" / f"{n}.json").read_text())
        assert set(few["train_targets"]) < set(every["train_targets"]) and few["eval_targets"] == every["eval_targets"]
    scenes = load_scenes(["g", "c"], tmp_path / "data/scenes", tmp_path / "data/splits/seed0")
    evaluate_stage.write_records(tmp_path / "evaluations/random/seed0",
                                 evaluate_stage.run("random", 0, scenes, model_path=None, max_steps=60, eval_seed=0), {})
    table = coverage_report_stage.run(0, params, tmp_path / "reports/coverage/seed0", root=tmp_path)
    assert list(table["T"]) == ["3", "all", "-"] and list(table["schedule"]) == ["il1_drl1", "il1_drl1", "random walk"]
    md = (tmp_path / "reports/coverage/seed0/ladder.md").read_text()
    assert "| 3 | il1_drl1 | 3-3 |" in md and "| - | random walk | - |" in md
    assert (tmp_path / "reports/coverage/seed0/ladder.png").read_bytes()[:4] == b"\x89PNG"


def test_the_stage_refuses_a_rung_or_schedule_the_config_does_not_list(tmp_path):
    params = _stage_root(tmp_path)
    with pytest.raises(ConfigError, match=r"--rung 7: not one of coverage.rungs \[3, None\]"):
        coverage_stage.run(0, "7", "il1_drl1", params, root=tmp_path)
    with pytest.raises(ConfigError, match="--schedule il1: not one of coverage.schedules"):
        coverage_stage.run(0, "3", "il1", params, root=tmp_path)
    params["coverage"]["rungs"] = [3, 100]  # more than the grid g has (24 states, 2 of them evaluation targets)
    with pytest.raises(ConfigError, match="coverage.rungs: 100 training targets for scene g, which has 22 states"):
        coverage_stage.run(0, "100", "il1_drl1", params, root=tmp_path)
    assert not (tmp_path / "data/coverage").exists()
