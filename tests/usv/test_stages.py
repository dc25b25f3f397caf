import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from pipeline import usv as usvlib
from pipeline.common import layout
from pipeline.common.params import ConfigError
from pipeline.stages import usv_ablation, usv_demos, usv_evaluate, usv_report, usv_train
from pipeline.usv.env import SetupError
from pipeline.usv.expert import DemonstrationError
from pipeline.usv.variants import merged, variant_config

CONF = Path(__file__).resolve().parents[2] / "conf" / "usv"


def composed(name: str) -> dict:
    """The ``usv`` section as Hydra composes it for ``usv=<name>`` (smoke.yaml extends default.yaml)."""
    from pipeline.config import compose

    return compose([f"usv={name}"])["usv"]


def smoke() -> dict:
    return composed("smoke")


@pytest.mark.parametrize("name", ["default", "smoke"])
def test_every_config_builds_its_dataclasses(name):
    usv = composed(name)
    for kind in ("radar", "positional"):
        usvlib.env_config(usv, kind)
    usvlib.reward_config(usv), usvlib.expert_config(usv), usvlib.trpo_config(usv), usvlib.gail_config(usv)
    assert set(usv) == set(yaml.safe_load((CONF / "default.yaml").read_text()))


def test_whole_usv_part_on_smoke_config(tmp_path):
    usv = smoke()
    demos = usv_demos.run(usv, tmp_path / "demos")
    assert demos["radar"].n_episodes == usv["expert"]["n_trajectories"] == 5
    assert (tmp_path / "demos" / "demos_radar.npz").exists()
    for setup in usv["setups"]:
        for method in usv["methods"]:
            res = usv_train.run(setup, method, 0, usv, tmp_path / "demos",
                                layout.usv_model_dir(tmp_path / "models", setup, method, 0), progress=False)
            assert res["log"][-1]["steps"] == usv["train"]["total_steps"][method]
    ev = usv_evaluate.run(usv, tmp_path / "models", tmp_path / "evaluation.json")
    assert len(ev["runs"]) == 4 * len(usv["methods"]) and all(len(r["success"]) == 15 for r in ev["runs"])
    assert "bc" in usv["methods"]  # beyond the study, trained and validated like the others
    assert sum(ev["expert"]["success"]) == 15  # the scripted expert solves every validation start
    for r in ev["runs"]:
        assert len(r["sampled"]["success"]) == 15 and len(r["extended"]["success_first_pass"]) == 20
        assert len(r["shifted"]["pass_distance"]) == 20
        # first pass is the stricter rule: it never counts an episode the lenient rule fails
        assert all(s or not f for s, f in zip(r["success"], r["success_first_pass"]))
    abl = [usv_ablation.run(usv, name, tmp_path / "demos", tmp_path / f"{name}.json")
           for name in ("gail_demo_gap", "trpo_no_absorbing")]
    assert abl[0]["own_demonstrations"] is True and abl[1]["own_demonstrations"] is False
    assert all(len(r["success_first_pass"]) == 15 and len(r["extended"]["success"]) == 20 for a in abl for r in a["runs"])
    rows = usv_report.run(json.loads((tmp_path / "evaluation.json").read_text()), usv["report"], tmp_path / "rep",
                          usv, abl)
    ablations = (tmp_path / "rep" / "ablations.md").read_text()
    assert "| gail_demo_gap | IL | categorical_radar |" in ablations and "| trpo_no_absorbing | RL |" in ablations
    assert len(rows) == 12  # 4 setups x (GAIL, TRPO, BC)
    study = [r for r in rows if r["method"] != "bc"]
    assert {r["verdict"] for r in study} <= {"reproduced", "not reproduced", "inconclusive"}
    assert {r["verdict"] for r in rows if r["method"] == "bc"} == {"beyond the study"}
    assert all(r["n"] == 15 and 0 <= r["ci_low"] <= r["success"] <= r["ci_high"] <= 100 for r in rows)
    metrics = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert metrics["expert_success"] == 100.0 and metrics["reward_normalised"] is True
    assert metrics["gaussian_radar_IL"]["paper"] == 53.3
    table = (tmp_path / "rep" / "table.md").read_text()
    main_table, curve_table = table.split("## Learning curves")
    assert "normalised, G = exp" in table and main_table.count("| gaussian_radar |") == 3
    assert "| gaussian_radar | BC |" in main_table
    # one learning-curve row per setup and method, budgets as configured
    assert curve_table.count("| gaussian_radar |") == 3 and "| categorical_radar | IL | 512 |" in curve_table
    assert (tmp_path / "rep" / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Fisher" in table and "scripted helmsman" in table and "5 runs" in table
    assert (tmp_path / "rep" / "paths.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((tmp_path / "rep" / "table.csv").read_text().splitlines()) == 13
    assert metrics["gaussian_radar_BC"]["paper"] is None and metrics["gaussian_radar_BC"]["fisher_p"] is None


def test_same_config_and_seed_give_identical_records(tmp_path):
    usv = smoke()
    usv_demos.run(usv, tmp_path / "demos")
    a = usv_train.run("categorical_radar", "gail", 3, usv, tmp_path / "demos", progress=False)
    b = usv_train.run("categorical_radar", "gail", 3, usv, tmp_path / "demos", progress=False)
    c = usv_train.run("categorical_radar", "gail", 4, usv, tmp_path / "demos", progress=False)
    assert a["log"] == b["log"] and a["log"] != c["log"]
    assert all(torch.equal(x, y) for x, y in zip(a["actor"].state_dict().values(), b["actor"].state_dict().values()))


@pytest.mark.parametrize("method", ["gail", "bc"])
def test_a_learning_curve_measures_without_changing_the_training(tmp_path, method):
    usv = smoke()
    usv_demos.run(usv, tmp_path / "demos")
    plain = {**usv, "train": {**usv["train"], "curve_points": 0}}
    curved = {**usv, "train": {**usv["train"], "curve_points": 3}}
    a = usv_train.run("categorical_radar", method, 0, plain, tmp_path / "demos", progress=False)
    b = usv_train.run("categorical_radar", method, 0, curved, tmp_path / "demos", tmp_path / "m", progress=False)
    assert a["log"] == b["log"] and a["curve"] == []
    assert all(torch.equal(x, y) for x, y in zip(a["actor"].state_dict().values(), b["actor"].state_dict().values()))
    total = usv["train"]["total_steps"][method]
    steps = [p["steps"] for p in b["curve"]]
    # at 0, then at the first record past each third of the budget (smoke GAIL: 256 steps an iteration)
    assert steps[0] == 0 and steps[-1] == total and steps == sorted(set(steps)) and 2 <= len(steps) <= 4
    assert json.loads((tmp_path / "m" / "curve.json").read_text()) == b["curve"]
    # the last point is what the evaluation stage measures on the same starts
    env = usvlib.env_config(usv, "radar")
    from pipeline.usv.evaluate import evaluate_policy
    assert b["curve"][-1]["validation"] == np.mean(evaluate_policy(b["actor"], env, 15)["success_first_pass"])
    ext = usvlib.start_set(usv, "extended").scenario(env)
    assert b["curve"][-1]["extended"] == np.mean(evaluate_policy(b["actor"], env, scenario=ext)["success_first_pass"])
    with pytest.raises(SetupError, match=r"usv.train.curve_points: -1; expected a whole number >= 0"):
        usv_train.run("categorical_radar", method, 0, {**usv, "train": {**usv["train"], "curve_points": -1}},
                      tmp_path / "demos")


def test_gail_can_start_from_cloning_the_demonstrations(tmp_path, monkeypatch):
    """``gail.bc_init: N``: the first GAIL update starts from exactly the policy N BC updates give."""
    from pipeline.usv import train as usvtrain

    usv = smoke()
    usv_demos.run(usv, tmp_path / "demos")
    started = []
    real_start = usvtrain.LearningCurve.start
    monkeypatch.setattr(usvtrain.LearningCurve, "start", lambda self: (started.append(
        {k: v.clone() for k, v in self.actor.state_dict().items()}), real_start(self)))
    bc_only = {**usv, "train": {**usv["train"], "total_steps": {**usv["train"]["total_steps"], "bc": 20}}}
    cloned = usv_train.run("categorical_radar", "bc", 0, bc_only, tmp_path / "demos", progress=False)
    gail_bc = {**usv, "gail": {**usv["gail"], "bc_init": 20}}
    usv_train.run("categorical_radar", "gail", 0, gail_bc, tmp_path / "demos", progress=False)
    scratch = {**usv, "gail": {**usv["gail"], "bc_init": 0}}
    usv_train.run("categorical_radar", "gail", 0, scratch, tmp_path / "demos", progress=False)
    after_bc = cloned["actor"].state_dict()
    assert all(torch.equal(after_bc[k], started[1][k]) for k in after_bc)  # GAIL began where BC ended
    assert not all(torch.equal(started[0][k], started[1][k]) for k in after_bc)  # BC had moved it
    assert all(torch.equal(started[0][k], started[2][k]) for k in after_bc)  # without bc_init: untouched
    with pytest.raises(ConfigError, match=r"usv.gail.bc_init"):
        usv_train.run("categorical_radar", "gail", 0, {**usv, "gail": {**usv["gail"], "bc_init": -1}},
                      tmp_path / "demos")


def test_bad_inputs_fail_before_training(tmp_path):
    usv = smoke()
    with pytest.raises(SetupError, match="unknown setup 'gaussian_sonar'"):
        usv_train.run("gaussian_sonar", "gail", 0, usv, tmp_path)
    with pytest.raises(SetupError, match="unknown method 'ppo'"):
        usv_train.run("gaussian_radar", "ppo", 0, usv, tmp_path)
    bad = {**usv, "env": {**usv["env"], "radar_size": 5}}
    with pytest.raises(SetupError, match="radar_size=5"):
        usv_train.run("gaussian_radar", "trpo", 0, bad, tmp_path)
    typo = {**usv, "trpo": {**usv["trpo"], "max_kll": 0.1}}
    with pytest.raises(ConfigError, match="usv.trpo: unknown key .max_kll"):
        usv_train.run("gaussian_radar", "trpo", 0, typo, tmp_path)
    # demonstrations recorded with a 16x16 radar, training asks for 20x20
    usv_demos.run(usv, tmp_path / "demos")
    wider = {**usv, "env": {**usv["env"], "radar_size": 20}}
    with pytest.raises(DemonstrationError, match=r"demos_radar\.npz: observations have 259 features.*expects 403"):
        usv_train.run("gaussian_radar", "gail", 0, wider, tmp_path / "demos")
    # a demonstration file whose arrays do not agree
    broken = tmp_path / "broken"
    broken.mkdir()
    np.savez(broken / "demos_positional.npz", obs=np.zeros((4, 6)), actions=np.zeros(5),
             positions=np.zeros((6, 2)), goals=np.zeros((1, 2)), episode_lengths=np.array([5]),
             ends=np.array([1]), obs_kind="positional", radar_size=16)
    with pytest.raises(DemonstrationError, match=r"demos_positional\.npz.*obs shape \(4, 6\) != \(T=5, D=6\)"):
        usv_train.run("gaussian_positional", "gail", 0, usv, broken)


def test_an_ablation_changes_only_what_it_names_and_refuses_misspellings():
    usv = smoke()
    method, cfg = variant_config(usv, "gail_outcome_absorbing")
    assert method == "gail" and cfg["gail"]["absorbing"] == "outcome"
    assert {k: v for k, v in cfg.items() if k != "gail"} == {k: v for k, v in usv.items() if k not in ("gail", "ablations")}
    assert cfg["gail"]["d_lr"] == usv["gail"]["d_lr"]
    with pytest.raises(SetupError, match="usv.gail.absorbng: unknown key"):
        merged(usv, {"gail": {"absorbng": "none"}})
    with pytest.raises(SetupError, match="no variant 'nope'"):
        variant_config(usv, "nope")
    bad = dict(usv, ablations=dict(usv["ablations"], variants={"x": {"method": "ppo", "set": {}}}))
    with pytest.raises(SetupError, match="method: 'ppo'; valid: gail, trpo"):
        variant_config(bad, "x")


def test_usv_stage_errors_are_one_line(tmp_path, capsys):
    """A bad setup or option in a USV stage's command is one line on stderr and exit status 2."""
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"usv": smoke()}))
    assert usv_train.main(["--setup", "gaussian_sonar", "--method", "trpo", "--seed", "0",
                           "--params", str(params), "--out-root", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown setup 'gaussian_sonar'" in err[0] and "gaussian_radar" in err[0]
    bad = smoke()
    bad["trpo"]["max_kll"] = 0.1
    params.write_text(yaml.safe_dump({"usv": bad}))
    assert usv_ablation.main(["--variant", "trpo_no_absorbing", "--params", str(params),
                              "--out-dir", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "usv.trpo: unknown key 'max_kll'" in err[-1] and not (tmp_path / "a").exists()
