"""train_plan: the train stages dvc.yaml generates and the settings each reads, derived while conf/
is composed. What a change to one algorithm's settings moves, and that DVC's own composition
(`dvc exp run -S`, in a fresh interpreter) derives the same plan."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import yaml

from pipeline.common.errors import ConfigError
from pipeline.config import ROOT, check_params, compose

DRL = {"drl1", "drl2", "drl1_il1", "il1_drl1"}
BC = {"il1", "il2", "drl1_il1", "il1_drl1", "il1_dagger1"}
DAGGER = {"dagger1", "dagger2", "il1_dagger1"}


def _moved(override: str) -> set[str]:
    base, other = compose([])["train_plan"]["settings"], compose([override])["train_plan"]["settings"]
    assert set(base) == set(other)
    return {name for name in base if base[name] != other[name]}


@pytest.mark.parametrize("override, moved", [
    ("train.drl.lr=5e-4", DRL),
    ("train.frames_per_unit=12902400", DRL),  # units are resolved into each phase's frames
    ("train.samples_per_unit=1500000", BC | DAGGER),
    ("train.env.progress_reward=0.1", DRL),  # the environment's reward: read by DRL (and GAIL) only
    ("train.bc.lr=3e-4", BC),
    ("train.dagger.beta0=0.5", DAGGER),
    ("train.gail.d_lr=1e-4", set()),  # no default schedule runs GAIL
    ("train.bc.forms=[current]", DRL | BC | DAGGER),  # the monitor's BC probes read it in every run
    ("train.hidden=256", DRL | BC | DAGGER),
])
def test_a_change_moves_the_settings_of_exactly_the_schedules_that_read_it(override, moved):
    assert _moved(override) == moved


def test_the_plan_lists_each_stage_and_the_end_state_it_continues():
    plan = compose(["train.seeds=[0,3]"])["train_plan"]
    assert set(plan["prefix"]) == {f"{p}-{s}" for p in ("drl1", "il1", "dagger1") for s in (0, 3)}
    assert plan["train"]["il1_drl1-3"] == {"schedule": "il1_drl1", "seed": 3, "start": "il1",
                                           "start_file": "models/nav/.end/seed3/il1.pt"}
    assert plan["train"]["drl2-0"]["start"] == "drl1" and plan["train"]["il1-0"]["start"] == "il1"
    # a schedule no prefix begins trains from scratch; its start file is the stamp every stage reads
    scratch = compose(["train.prefixes=[il1]"])["train_plan"]["train"]["drl1-0"]
    assert scratch["start"] is None and scratch["start_file"] == "data/params_checked"
    il1 = plan["settings"]["il1"]
    assert il1["phases"] == [{"algorithm": "bc", "frames": 3_000_000, "seconds": None, "lr": None}]
    # a phase's own lr is part of its schedule's settings (IL 1 + DRL 1's DRL phase steps at 3e-4)
    assert [p["lr"] for p in plan["settings"]["il1_drl1"]["phases"]] == [None, 3e-4]
    assert set(il1["train"]) == {"hidden", "matmul_dtype", "log_every_updates", "monitor", "bc"}


def test_a_hand_edited_plan_is_refused_by_name():
    params = compose([])
    check_params(params)
    edited = copy.deepcopy(params)
    edited["train_plan"]["settings"]["il1"]["train"]["bc"]["lr"] = 1.0
    with pytest.raises(ConfigError, match="train_plan: does not match train and schedules"):
        check_params(edited)


def test_dvc_composes_the_plan_in_a_fresh_interpreter(tmp_path):
    """`dvc exp run -S` composes conf/ in DVC's process: the resolver must come from the Hydra
    plugin module that .dvc/config's hydra.plugins_path points DVC at, not from an import here."""
    import configparser

    cfg = configparser.ConfigParser()
    cfg.read(ROOT / ".dvc" / "config")
    plugins = str(ROOT / cfg["hydra"]["plugins_path"])
    out = tmp_path / "params.yaml"
    code = ("from dvc.utils.hydra import compose_and_dump; import sys; "
            "compose_and_dump(sys.argv[1], sys.argv[2], None, 'config', sys.argv[3], ['train.drl.lr=5e-4'])")
    subprocess.run([sys.executable, "-c", code, str(out), str(ROOT / "conf"), plugins], check=True, cwd=tmp_path)
    assert yaml.safe_load(out.read_text()) == compose(["train.drl.lr=5e-4"])


def test_every_train_setting_is_in_exactly_one_scope():
    """A TrainConfig field the plan forgot would take its default in every train stage unseen:
    each is shared, an algorithm's section, a unit size (resolved into the phases), or runtime."""
    import dataclasses

    from pipeline.nav.algorithms.registry import ALGORITHMS
    from pipeline.nav.plan import RUNTIME, SHARED, UNITS
    from pipeline.nav.schedule import TrainConfig

    sections = {s for a in ALGORITHMS.values() for s in (a.config, *a.reads)}
    scopes = [set(SHARED), sections, set(UNITS), set(RUNTIME)]
    for f in dataclasses.fields(TrainConfig):
        assert sum(f.name in s for s in scopes) == 1, f.name
