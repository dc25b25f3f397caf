"""conf/schedule/*.yaml and conf/train/*.yaml compose (with the defaults lines the pipeline's
config.yaml uses) into params keys schedules.<name> and train, and every schedule validates."""

import shutil
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from pipeline.nav.schedule import parse_schedule, train_config

CONF = Path(__file__).resolve().parents[2] / "conf"
NAMES = ["drl1", "il1", "drl2", "il2", "drl1_il1", "il1_drl1", "dagger1", "dagger2", "il1_dagger1"]
DEFAULTS = ["train: default"] + [f"schedule@schedules.{n}: {n}" for n in NAMES]


def _compose(tmp_path, overrides=()):
    for group in ("train", "schedule"):
        shutil.copytree(CONF / group, tmp_path / group)
    (tmp_path / "config.yaml").write_text("defaults:\n" + "".join(f"  - {d}\n" for d in DEFAULTS) + "  - _self_\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base=None):
        return OmegaConf.to_container(compose("config", overrides=list(overrides)), resolve=True)


def test_study_schedules_compose_and_validate(tmp_path):
    cfg = _compose(tmp_path)
    assert sorted(cfg["schedules"]) == sorted(NAMES) and cfg["train"]["schedule_names"] == NAMES
    tc = train_config(cfg["train"])
    scenes = ["a", "b"]
    units = {}
    for n in NAMES:
        s = parse_schedule(n, cfg["schedules"][n], frames_per_unit=tc.frames_per_unit,
                           samples_per_unit=tc.samples_per_unit, all_scenes=scenes)
        units[n] = [(p.algorithm, p.frames // (tc.samples_per_unit if p.algorithm != "drl" else tc.frames_per_unit))
                    for p in s.phases]
    assert units == {"drl1": [("drl", 1)], "il1": [("bc", 1)], "drl2": [("drl", 1), ("drl", 1)], "il2": [("bc", 1), ("bc", 1)],
                     "drl1_il1": [("drl", 1), ("bc", 1)], "il1_drl1": [("bc", 1), ("drl", 1)],
                     "dagger1": [("dagger", 1)], "dagger2": [("dagger", 1), ("dagger", 1)], "il1_dagger1": [("bc", 1), ("dagger", 1)]}
    assert tc.drl.t_max == 5 and tc.drl.gamma == 0.99 and tc.env.max_episode_steps == 5000
    assert tc.drl.rmsprop.init_square_avg == 0.0 and not tc.drl.rmsprop.eps_inside_sqrt  # torch-style RMSProp


def test_zhu_flag_set_composes_to_the_original_settings(tmp_path):
    tc = train_config(_compose(tmp_path, ["train=zhu"])["train"])
    d = tc.drl
    assert (d.value_coef, d.grad_clip, d.grad_clip_norm, d.loss_reduction, d.optimizer) == \
        (0.25, "per_variable", 40.0, "agent_mean", "rmsprop")
    assert (d.lr, d.anneal_lr, d.t_max, d.gamma, d.entropy_beta) == (7e-4, True, 5, 0.99, 0.01)
    r = d.rmsprop
    assert (r.decay, r.epsilon, r.eps_inside_sqrt, r.init_square_avg, r.momentum) == (0.99, 0.1, True, 1.0, 0.0)


def test_smoke_train_config_and_override(tmp_path):
    cfg = _compose(tmp_path, ["train=smoke", "+schedules.mine.phases=[{algorithm: il, budget: {frames: 10}}]"])
    tc = train_config(cfg["train"])
    assert tc.frames_per_unit == 2000 and tc.drl.num_envs_per_scene == 16 and tc.drl.t_max == 5
    s = parse_schedule("mine", cfg["schedules"]["mine"], frames_per_unit=tc.frames_per_unit, all_scenes=["a"])
    assert s.phases[0].frames == 10


def _disagreements(built, default, where):
    import dataclasses

    out = []
    for f in dataclasses.fields(built):
        a, b = getattr(built, f.name), getattr(default, f.name)
        if dataclasses.is_dataclass(a):
            out += _disagreements(a, b, f"{where}.{f.name}")
        elif a != b:
            out.append(f"{where}.{f.name}: conf {a!r}, dataclass default {b!r}")
    return out


def test_the_dataclass_defaults_are_the_shipped_conf():
    """One set of defaults: a config dataclass built with no keys (as a unit test or a benchmark
    builds one) is the one the pipeline runs with the shipped conf. Were they to differ, tests
    would test an algorithm the pipeline never runs."""
    import pipeline.usv as usv
    from pipeline.config import compose
    from pipeline.nav.schedule import TrainConfig

    params = compose()
    wrong = _disagreements(train_config(params["train"]), TrainConfig(), "train")
    for name in ("reward", "expert", "demo_gap", "trpo", "bc", "gail"):
        built = getattr(usv, f"{name}_config")(params["usv"])
        wrong += _disagreements(built, type(built)(), f"usv.{name}")
    env = usv.env_config(params["usv"], "positional")
    wrong += _disagreements(env, type(env)(obs_kind="positional"), "usv.env")
    assert not wrong, "\n".join(wrong)


def test_a_null_samples_per_unit_means_frames_per_unit():
    tc = train_config({"samples_per_unit": None, "frames_per_unit": 1000})
    s = parse_schedule("x", {"phases": [{"algorithm": "bc", "budget": {"units": 2}}]}, frames_per_unit=tc.frames_per_unit,
                       samples_per_unit=tc.samples_per_unit, all_scenes=["a"])
    assert tc.samples_per_unit is None and s.phases[0].frames == 2000
