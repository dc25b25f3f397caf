"""The datasets and train stage shells on tiny scene files: outputs, numbers, early errors."""

import json

import h5py
import numpy as np
import pytest

from pipeline.common.io import write_json
from pipeline.common.params import ConfigError
from pipeline.nav.datasets import read_bc_dataset
from pipeline.nav.inputs import load_scene_set
from pipeline.nav.model import load_model
from pipeline.scenes.contract import write_scene
from pipeline.scenes.graph import distances_to, optimal_action_mask, pack_mask
from pipeline.stages import datasets as datasets_stage
from pipeline.stages import train as train_stage
from tests.nav.conftest import corridor_scene, grid_scene


def _build(root):
    for sc, train, ev, starts in ((grid_scene(dim=8, name="g"), [0, 9, 20, 30], [5], [1, 2, 3]),
                                  (corridor_scene(dim=8, name="c"), [0, 4], [2], [0, 1, 3])):
        write_scene(root / "data/scenes" / f"{sc.name}.h5", sc)
        write_json(root / "data/splits/seed0" / f"{sc.name}.json", {"scene": sc.name, "seed": 0, "train_targets": train,
                                                              "eval_targets": ev, "eval_starts": {str(ev[0]): starts}})
        targets = np.array(sorted(train + ev))
        dist = distances_to(sc.graph, targets)
        with h5py.File(root / "data/experts" / f"{sc.name}.h5", "w") as fh:
            fh["targets"], fh["distance"] = targets, dist
            fh["optimal_actions"] = pack_mask(optimal_action_mask(sc.graph, dist))
        datasets_stage.run(sc.name, root / "data/scenes" / f"{sc.name}.h5", root / "data/experts" / f"{sc.name}.h5",
                           root / "data/splits/seed0" / f"{sc.name}.json", 0,
                           root / "data/datasets/seed0" / f"{sc.name}.npz", root / "data/datasets/seed0" / f"{sc.name}.json")


def _params(**schedules):
    return {"scenes": {"names": ["g", "c"]},
            "train": {"seeds": [0], "frames_per_unit": 200, "samples_per_unit": 200, "hidden": 16, "progress": False, "log_every_updates": 1,
                      "env": {"max_episode_steps": 30}, "drl": {"num_envs_per_scene": 4}, "bc": {"batch_size": 32}},
            "schedules": schedules}


def test_datasets_and_train_stage_outputs(tmp_path):
    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    ds = read_bc_dataset(tmp_path / "data/datasets/seed0/g.npz")
    assert set(np.unique(ds.target)) == {0, 9, 20, 30}
    assert json.loads((tmp_path / "data/datasets/seed0/g.json").read_text())["samples"] == len(ds)
    params = _params(il1_drl1={"phases": [{"algorithm": "il", "budget": {"units": 1}},
                                          {"algorithm": "drl", "budget": {"units": 1}}]})
    train_stage.run("il1_drl1", 0, params, root=tmp_path)
    out = tmp_path / "models/nav/il1_drl1/seed0"
    ph = json.loads((out / "phases.json").read_text())
    assert [p["algorithm"] for p in ph["phases"]] == ["bc", "drl"]
    assert ph["phases"][0]["frames"] >= 200 and ph["phases"][1]["frames"] == 200  # 5 updates x 8 agents x 5 steps
    assert all(p["wall_seconds"] > 0 for p in ph["phases"])
    # the unit sizes are a record of params.yaml's values (the phases' frames are what training read)
    assert (ph["frames_per_unit"], ph["samples_per_unit"]) == (200, 200)
    metrics = json.loads((out / "dvclive/metrics.json").read_text())
    assert metrics["frames"] == ph["phases"][1]["end_frames"]
    assert (out / "dvclive/plots/metrics/bc/loss.tsv").exists() and (out / "dvclive/plots/metrics/drl/loss.tsv").exists()
    assert (out / "curves.png").read_bytes()[:4] == b"\x89PNG"
    # the monitor: before training and at 10 points per phase (at most one per update), on training and
    # unseen targets, BC on both
    q = json.loads((out / "quality.json").read_text())
    assert len(q["records"]) == 1 + sum(min(10, p["updates"]) for p in ph["phases"])
    assert q["records"][-1]["frames"] == ph["phases"][1]["end_frames"]
    assert {"train/ratio", "unseen/ratio", "bc_train/accuracy", "bc_heldout/accuracy"} <= set(q["records"][-1])
    assert q["random_walk"]["unseen/ratio"] > 1.0 and "unseen/ratio/c" in q["random_walk"]
    last_bc = [r for r in q["records"] if r["phase"] == 0][-1]
    assert ph["phases"][0]["final_accuracy"] == last_bc["bc_train/accuracy"]
    assert (out / "dvclive/plots/metrics/quality/unseen_ratio.tsv").exists() and "train_ratio" in metrics["quality"]
    model = load_model(out / "model.pt")
    assert model.scene_names == ["g", "c"] and model.hidden == 16
    assert not (tmp_path / "models/nav/.resume/il1_drl1/seed0.pt").exists()


def test_train_stage_rejects_before_loading(tmp_path):
    (tmp_path / "data/scenes").mkdir(parents=True)
    with pytest.raises(ConfigError, match="unknown schedule 'nope': not in train_plan.settings .*planned: a"):
        train_stage.run("nope", 0, _params(a={"phases": [{"algorithm": "drl", "budget": {"units": 1}}]}), root=tmp_path)
    bad = _params(a={"phases": [{"algorithm": "drl", "budget": {"units": 1}}], "scenes": ["g"]})
    with pytest.raises(ConfigError, match="scene 'g' is not built; run `dvc repro`"):
        train_stage.run("a", 0, bad, root=tmp_path)


def test_the_monitor_probes_a_fixed_draw_of_training_targets_above_its_cap(tmp_path):
    from pipeline.nav.quality import monitored_targets
    from pipeline.nav.schedule import train_config

    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    scenes = load_scene_set(["g", "c"], tmp_path / "data/scenes", tmp_path / "data/splits/seed0",
                            tmp_path / "data/experts")
    bc = [read_bc_dataset(tmp_path / f"data/datasets/seed0/{n}.npz") for n in ("g", "c")]

    def monitor(cap):
        cfg = train_config({**_params()["train"], "monitor": {"max_train_targets": cap, "starts_per_target": 3}})
        return train_stage.build_monitor(scenes, bc, cfg, tmp_path / "data/splits/seed0", tmp_path / "data/experts")

    capped, full = monitor(2), monitor(4)  # g trains 4 targets, c 2
    g_probe, c_probe = capped.episodes["train"].scenes
    kept = np.asarray(scenes.scenes[0].train_targets)[monitored_targets(scenes.scenes[0].train_targets, 2, 0, "g")]
    assert len(kept) == 2 and set(g_probe.targets) == set(kept) and len(g_probe.targets) == 2 * 3
    g_bc, c_bc = capped.accuracy["bc_train"].data
    assert set(np.unique(g_bc.target)) == set(kept) and len(g_bc) == int(np.isin(bc[0].target, kept).sum())
    # at or below the cap nothing changes: the same episodes and every sample
    assert set(full.episodes["train"].scenes[0].targets) == {0, 9, 20, 30}
    assert len(full.accuracy["bc_train"].data[0]) == len(bc[0].select_forms(["current", "path"]))
    for a, b in ((c_probe, full.episodes["train"].scenes[1]), (c_bc, full.accuracy["bc_train"].data[1])):
        assert all(np.array_equal(x, y) for x, y in zip(vars(a).values(), vars(b).values())
                   if isinstance(x, np.ndarray))
    # the unseen-target probes do not depend on the cap
    assert np.array_equal(capped.episodes["unseen"].scenes[0].starts, full.episodes["unseen"].scenes[0].starts)


def test_a_schedule_started_from_its_prefix_writes_the_outputs_of_training_it_whole(tmp_path):
    """The stage's --end-state / --start-from: IL 1 + DRL 1 continued from IL 1's end state writes
    the model bytes, phase records and monitor records (the real monitor) of training it whole."""
    from tests.e2e.outputs import masked

    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    il = [{"algorithm": "il", "budget": {"units": 1}}]
    params = _params(il1={"phases": il}, il1_drl1={"phases": [*il, {"algorithm": "drl", "budget": {"units": 1}}]})
    out = tmp_path / "models/nav/il1_drl1/seed0"

    def outputs():
        return (out / "model.pt").read_bytes(), *(masked(json.loads((out / f).read_text()))
                                                  for f in ("phases.json", "quality.json"))

    train_stage.run("il1_drl1", 0, params, root=tmp_path)
    whole = outputs()
    end = tmp_path / "il1-0.pt"
    train_stage.run("il1", 0, params, root=tmp_path, end_state=end)
    result = train_stage.run("il1_drl1", 0, params, root=tmp_path, start_from=end)
    assert result.continued_from == str(end)
    assert outputs() == whole


def test_the_train_stages_continue_from_the_longest_listed_prefix_and_match_training_whole(tmp_path):
    """dvc.yaml's pair: train_prefix (--prefix-stage: only the end state) and train
    (--continue-prefix). Every schedule's outputs equal training it whole: one the prefix begins
    (one phase left), the prefix itself (none left), and one it does not begin (from scratch)."""
    from pipeline.common.layout import end_state_file
    from tests.e2e.outputs import masked

    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    il = {"algorithm": "il", "budget": {"units": 1}}
    drl = {"algorithm": "drl", "budget": {"units": 1}}
    params = _params(il1={"phases": [il]}, il1_drl1={"phases": [il, drl]}, drl1={"phases": [drl]})
    params["train"]["prefixes"] = ["il1"]

    def outputs(name):
        out = tmp_path / "models/nav" / name / "seed0"
        return (out / "model.pt").read_bytes(), *(masked(json.loads((out / f).read_text()))
                                                  for f in ("phases.json", "quality.json"))

    whole = {}
    for name in ("il1", "il1_drl1", "drl1"):
        train_stage.run(name, 0, params, root=tmp_path)
        whole[name] = outputs(name)
    for name in whole:
        (tmp_path / "models/nav" / name).rename(tmp_path / f"whole-{name}")
    train_stage.run("il1", 0, params, root=tmp_path, end_state=end_state_file("il1", 0, tmp_path), outputs=False)
    assert end_state_file("il1", 0, tmp_path).is_file() and not (tmp_path / "models/nav/il1").exists()
    for name, continued in (("il1_drl1", "il1"), ("il1", "il1"), ("drl1", None)):
        result = train_stage.run(name, 0, params, root=tmp_path, continue_prefix=True)
        assert result.continued_from == (str(end_state_file(continued, 0, tmp_path)) if continued else None), name
        assert outputs(name) == whole[name], name
    # a changed prefix schedule is refused by name, not silently continued from
    params["schedules"]["il1"] = {"phases": [{"algorithm": "il", "budget": {"units": 2}}]}
    params["schedules"]["il1_drl1"] = {"phases": [params["schedules"]["il1"]["phases"][0], drl]}
    with pytest.raises(Exception, match="il1.pt: written after 1 phases that are not the first 1"):
        train_stage.run("il1_drl1", 0, params, root=tmp_path, continue_prefix=True)


@pytest.mark.parametrize("algorithm", ["drl", "bc", "dagger", "gail"])
def test_each_algorithm_trains_on_its_planned_settings_alone(tmp_path, algorithm):
    """The train stage builds its config from the schedule's settings in train_plan; every other
    section refuses to be read. A phase of each registered algorithm, with the quality monitor,
    runs so: what its registry entry declares (`config`, `reads`) is all it reads, so DVC tracks
    every setting the stage uses."""
    from pipeline.nav.algorithms.registry import ALGORITHMS
    from pipeline.nav.plan import Unlisted, scoped_config, train_plan

    assert set(ALGORITHMS) == {"drl", "bc", "dagger", "gail"}
    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    params = _params(one={"phases": [{"algorithm": algorithm, "budget": {"units": 1}}]})
    params["train"]["dagger"] = {"batch_size": 32, "num_envs_per_scene": 4, "rollout_steps": 5, "updates_per_round": 2}
    params["train"]["monitor"] = {"points": 2, "starts_per_target": 2, "max_steps": 30}
    params["train_plan"] = train_plan(params)
    settings = params["train_plan"]["settings"]["one"]
    cfg = scoped_config(settings["train"], [algorithm], params["train"])
    unlisted = {s for s in ("env", "drl", "bc", "dagger", "gail") if isinstance(getattr(cfg, s), Unlisted)}
    assert unlisted == {"env", "drl", "bc", "dagger", "gail"} - {ALGORITHMS[algorithm].config, *ALGORITHMS[algorithm].reads}
    result = train_stage.run("one", 0, params, root=tmp_path)
    assert [p["algorithm"] for p in result.phases] == [algorithm] and result.phases[0]["frames"] >= 200
    assert json.loads((tmp_path / "models/nav/one/seed0/quality.json").read_text())["records"]


def test_a_section_the_settings_do_not_list_refuses_to_be_read():
    from pipeline.config import compose
    from pipeline.nav.plan import scoped_config

    settings = compose([])["train_plan"]["settings"]
    drl = scoped_config(settings["drl1"]["train"], ["drl"])
    assert drl.drl.lr == 1e-3 and drl.env.goal_reward == 10.0 and tuple(drl.bc.forms) == ("current", "path")
    with pytest.raises(ConfigError, match=r"train\.bc\.lr: read by a run whose schedule's settings do not list train\.bc"):
        drl.bc.lr
    with pytest.raises(ConfigError, match=r"train\.dagger\.beta0"):
        scoped_config(settings["il1"]["train"], ["bc"]).dagger.beta0


def test_an_algorithm_defined_in_this_test_trains_through_the_train_stage(tmp_path, monkeypatch):
    """The trainer protocol, proved on an algorithm the pipeline does not know: its class (here,
    in the test) and one registry entry are all it takes when it reads an existing config section;
    the schedule parser, the plan's settings, the runner's lr, log and checkpoints, the curves and
    the outputs follow from the entry. Its update is a real optimiser step on a toy objective
    (weight decay toward zero), logging one statistic of its own."""
    import torch

    from pipeline.nav.algorithms.registry import ALGORITHMS, Algorithm
    from pipeline.nav.plan import SHARED, train_plan

    class Shrink:
        def __init__(self, model, cfg):
            self.params = [p for p in model.parameters() if p.requires_grad]
            self.opt = torch.optim.SGD(self.params, lr=cfg.lr)

        def update(self, lr):
            for group in self.opt.param_groups:
                group["lr"] = lr
            loss = sum((p ** 2).sum() for p in self.params)
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            value = float(loss.detach())
            return {"frames": 64, "loss": value, "shrink_norm": value ** 0.5}

        def state_dict(self):
            return {"opt": self.opt.state_dict()}

        def load_state_dict(self, state):
            self.opt.load_state_dict(state["opt"])

    monkeypatch.setitem(ALGORITHMS, "shrink", Algorithm(
        label="Shrink", colour="tab:gray", unit="samples", episodes=False, config="bc",
        make=lambda model, scenes, bc_data, cfg, gen, rng: Shrink(model, cfg.bc), logged=("shrink_norm",)))
    (tmp_path / "data/experts").mkdir(parents=True)
    _build(tmp_path)
    params = _params(shrink1={"phases": [{"algorithm": "shrink", "budget": {"frames": 640}}]})
    params["train_plan"] = train_plan(params)
    assert set(params["train_plan"]["settings"]["shrink1"]["train"]) <= {*SHARED, "bc"}
    result = train_stage.run("shrink1", 0, params, root=tmp_path)
    assert [(p["algorithm"], p["frames"], p["updates"]) for p in result.phases] == [("shrink", 640, 10)]
    norms = [h["shrink_norm"] for h in result.history]
    assert len(norms) == 10 and norms[-1] < norms[0]
    out = tmp_path / "models/nav/shrink1/seed0"
    assert (out / "dvclive/plots/metrics/shrink/shrink_norm.tsv").exists() and (out / "curves.png").exists()
    assert load_model(out / "model.pt").hidden == 16
