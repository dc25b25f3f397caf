"""conf/ is the single source of truth: params.yaml is current, every option composes."""

import pytest
import yaml

from pipeline.common.params import ConfigError, choose, get, load_params
from pipeline.config import CONF_DIR, ROOT, compose, dump, is_stale


def test_committed_params_yaml_is_current():
    assert not is_stale(ROOT / "params.yaml"), "params.yaml is stale: run `python -m pipeline.config`"


def test_stale_params_yaml_is_detected(tmp_path):
    params = compose()
    params["splits"]["seed"] += 1
    path = tmp_path / "params.yaml"
    path.write_text(dump(params))
    assert is_stale(path)


def _selectable_groups():
    """Groups chosen by name in conf/config.yaml's defaults (``group: option``)."""
    defaults = yaml.safe_load((CONF_DIR / "config.yaml").read_text())["defaults"]
    for entry in defaults:
        if isinstance(entry, dict):
            (key,) = entry
            key = key.replace("optional ", "")
            if "@" not in key and (CONF_DIR / key).is_dir():
                yield key


def _options():
    for group in sorted(set(_selectable_groups())):
        for option in sorted((CONF_DIR / group).glob("*.yaml")):
            yield f"{group}={option.stem}"


@pytest.mark.parametrize("override", list(_options()))
def test_every_option_composes(override):
    params = compose([override])
    assert params["scenes"]["names"], override
    yaml.safe_load(dump(params))  # round-trips through YAML


def test_smoke_profile_shrinks():
    default, smoke = compose(), compose(["profile=smoke"])
    assert smoke["scenes"]["source"] == "grid"
    assert smoke["splits"]["num_starts"] < default["splits"]["num_starts"]


def test_param_errors_name_the_key(tmp_path):
    with pytest.raises(ConfigError, match="missing key 'splits.seedx'"):
        get({"splits": {"seed": 1}}, "splits.seedx")
    with pytest.raises(ConfigError, match="valid: a, b"):
        choose("c", ["b", "a"], key="thing")
    with pytest.raises(ConfigError, match="not found"):
        load_params(tmp_path / "params.yaml")


def test_dvc_exp_run_composes_the_same_params(tmp_path):
    """`dvc exp run -S ...` (DVC's Hydra integration, enabled in .dvc/config) writes the same
    params.yaml content as `python -m pipeline.config ...`, so either path may be used."""
    import configparser

    from dvc.utils.hydra import compose_and_dump

    dvc_cfg = configparser.ConfigParser()
    dvc_cfg.read(ROOT / ".dvc" / "config")
    assert dvc_cfg["hydra"]["enabled"] == "true" and dvc_cfg["core"]["analytics"] == "false"
    overrides = ["profile=smoke", "splits.num_starts=7"]
    out = tmp_path / "params.yaml"
    compose_and_dump(out, str(ROOT / dvc_cfg["hydra"]["config_dir"]), None, dvc_cfg["hydra"]["config_name"],
                     str(ROOT), overrides)
    assert yaml.safe_load(out.read_text()) == compose(overrides)


@pytest.mark.parametrize("override, message", [
    ("train.drl.lrr=1", "train.drl.lrr: no such key in conf/ (keys under train.drl: adam_eps"),
    ("+train.foo=1", "unknown key(s) train.foo"),
    ("splits.num_eval_targetz=3", "splits.num_eval_targetz: no such key"),
    ("profile=smok", "profile=smok: no option conf/profile/smok.yaml; valid: smoke"),
    ("train.drl.lr=abc", "train.drl.lr: 'abc'; expected a finite number"),
    ("usv.env.dt=nan", "usv.env.dt: nan; expected a finite number"),
    ("schedules.il1.phases=[{algorithm: ppo, budget: {units: 1}}]", "unknown algorithm 'ppo'"),
    ("schedules.il1.phases=[]", "schedules.il1.phases: expected a non-empty list"),
    ("schedules.drl1.phases=[{algorithm: drl, budget: {units: -1}}]", "budget.units: must be a finite positive number"),
    ("report.interval=percentile", "report.interval: 'percentile'; valid: t, bootstrap"),
    ("usv.gail.absorbing=maybe", "usv.gail.absorbing: 'maybe'; valid: single, outcome, none"),
    # numbers out of their declared range (tests/foundation/test_ranges.py sets every one)
    ("train.frames_per_unit=-2000", "train.frames_per_unit: -2000"),  # not a schedule's budget
    ("train.hidden=0", "train.hidden: 0"),
    ("train.drl.num_envs_per_scene=0", "train.drl.num_envs_per_scene: 0"),
    ("train.drl.lr=-0.1", "train.drl.lr: -0.1"),
    ("train.drl.gamma=1.5", "train.drl.gamma: 1.5; must be a finite number in [0, 1]"),
    ("splits.num_starts=2.5", "splits.num_starts: 2.5; expected a whole number"),
    ("usv.env.max_steps=0", "usv.env.max_steps: 0"),
    ("usv.train.total_steps.gail=0", "usv.train.total_steps.gail: 0"),
    ("usv.env.goal_distance=1e9", "beyond the 1000 m the observation space declares"),
    ("usv.report.ci_level=1.5", "usv.report.ci_level: 1.5"),
    ("schedules.il1.phases=[{algorithm: il, budget: {units: inf}}]", "schedules.il1.phases[0].budget.units"),
    ("encoder=resnet50", "encoder.options.weights: data/weights/resnet50.pth not found"),
    ("usv.ablations.variants.trpo_inertia_current.set.env.yaw_time_constant=-1",
     "usv.ablations.variants.trpo_inertia_current.set: usv.env.yaw_time_constant: -1.0; must be"),
])
def test_bad_configuration_is_refused_in_one_line_and_params_kept(tmp_path, capsys, override, message):
    from pipeline.config import main

    out = tmp_path / "params.yaml"
    out.write_text("previous: content\n")
    assert main(["--out", str(out), override]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert out.read_text() == "previous: content\n"


def test_a_new_schedule_and_a_profile_pass_the_checks(tmp_path):
    from pipeline.config import main

    assert main(["--out", str(tmp_path / "a.yaml"), "+schedules.il3.phases=[{algorithm: il, budget: {units: 3}}]"]) == 0
    assert main(["--out", str(tmp_path / "b.yaml"), "profile=smoke"]) == 0


@pytest.mark.parametrize("profile", [p.stem for p in (CONF_DIR / "profile").glob("*.yaml")])
def test_each_profile_has_a_primary_config_dvc_can_compose(tmp_path, profile):
    """`dvc exp run -S` composes `hydra.config_name` plus its own overrides: with the config that
    `python -m pipeline.config profile=<p>` pins, an experiment keeps the profile."""
    from dvc.utils.hydra import compose_and_dump

    from pipeline.config import primary_config

    name = primary_config([f"profile={profile}"])
    assert (CONF_DIR / f"{name}.yaml").is_file(), f"conf/{name}.yaml: every profile needs its primary config"
    out = tmp_path / "params.yaml"
    compose_and_dump(out, str(CONF_DIR), None, name, str(ROOT), ["splits.num_starts=7"])
    assert yaml.safe_load(out.read_text()) == compose([f"profile={profile}", "splits.num_starts=7"])
    assert primary_config([]) == "config" and primary_config(["profile=null"]) == "config"


def test_choosing_a_profile_pins_it_for_dvc_and_the_defaults_unpin_it(tmp_path):
    from dvc.config import Config

    from pipeline.config import pin_profile

    dvc_dir = tmp_path / ".dvc"
    dvc_dir.mkdir()
    (dvc_dir / "config").write_text("[hydra]\n    enabled = true\n    config_name = config\n")
    assert pin_profile(["profile=smoke", "train.hidden=8"], dvc_dir) == "config_smoke"
    assert Config(str(dvc_dir))["hydra"]["config_name"] == "config_smoke"
    assert pin_profile(["encoder=random_cnn"], dvc_dir) == "config"
    assert Config(str(dvc_dir))["hydra"]["config_name"] == "config"  # .dvc/config's again


def test_a_promoted_profile_run_is_current_but_a_hand_edit_is_not(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(dump(compose(["profile=smoke"])))
    assert not is_stale(path)
    assert is_stale(path, ["profile=smoke", "splits.num_starts=7"])
