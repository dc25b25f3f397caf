"""conf/ is the single source of truth: params.yaml is current, every option composes."""

import pytest
import yaml

from pipeline.common.params import ConfigError, check_choice, get, load_params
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
    with pytest.raises(ConfigError, match="^thing: 'c'; valid: b, a$"):
        check_choice("c", ("b", "a"), "thing")
    with pytest.raises(ConfigError, match=r"^things: 'c' in \['a', 'c'\]; valid: a, b$"):
        check_choice(["a", "c"], ("a", "b"), "things")
    check_choice(["a", "b"], ("a", "b"), "things")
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
                     str(ROOT / dvc_cfg["hydra"]["plugins_path"]), overrides)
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
    # options with a fixed set of values (a Literal beside the field, or a registry's names)
    ("train.drl.grad_clip=Global", "train.drl.grad_clip: 'Global'; valid: global, per_variable"),
    ("train.drl.optimizer=sgd", "train.drl.optimizer: 'sgd'; valid: rmsprop, adam"),
    ("train.matmul_dtype=fp8", "train.matmul_dtype: 'fp8'; valid: float32, bfloat16"),
    ("train.drl.loss_reduction=sum", "train.drl.loss_reduction: 'sum'; valid: agent_mean, frame_mean"),
    ("train.bc.forms=[current,future]", "train.bc.forms: 'future' in ['current', 'future']; valid: current, path"),
    ("usv.methods=[gail,ppo]", "usv.methods: 'ppo' in ['gail', 'ppo']; valid: gail, trpo, bc"),
    ("usv.ablations.setups=[gaussian_sonar]", "usv.ablations.setups: 'gaussian_sonar' in ['gaussian_sonar']; valid:"),
    ("usv.methods=[]", "usv.methods: []; must name at least one"),
    ("encoder.name=vit", "encoder.name: 'vit'; valid: efficientnet_lite0, random_cnn, resnet50"),
    ("scenes.names=[kitchen_02]", "scenes.names: 'kitchen_02' in ['kitchen_02']; valid: bathroom_02,"),
    ("scenes.names=[bathroom_02,bathroom_02]", "scenes.names: 'bathroom_02' is listed twice"),
    ("scenes.miniworld.wall_panels=plaid", "scenes.miniworld.wall_panels: found 'plaid'; valid: none, stripes, glyphs"),
    ("train.schedule_names=[drl1,drl3]", "train.schedule_names: 'drl3' in ['drl1', 'drl3']; valid: dagger1,"),
    ("train.schedule_names=[il1]", "train.schedule_names: ['il1']; must include 'drl1'"),
    # the prefixes the train stages continue from: schedules that begin a trained one
    ("train.prefixes=[drl9]", "train.prefixes: unknown schedule 'drl9'; valid: dagger1,"),
    ("train.prefixes=[drl1,il1,drl1]", "train.prefixes: 'drl1' is named twice"),
    ("train.prefixes=[]", "train.prefixes: []; expected a non-empty list of schedule names"),
    ("train.schedule_names=[drl1,il1,drl2]", "train.prefixes: 'dagger1' begins none of the schedules trained"),
    ("generalisation.schedule=drl9", "generalisation.schedule: 'drl9'; must be one of train.schedule_names"),
    ("report.failures=both", "report.failures: 'both'; valid: cap, successes"),
    # every table is over seeds: none is nothing to report
    ("train.seeds=[]", "train.seeds: []; must hold at least one seed"),
    ("train.seeds=[0,0]", "train.seeds: [0, 0]; a seed is listed twice"),
    ("usv.seeds=[]", "usv.seeds: []; must hold at least one seed"),
    ("usv.ablations.seeds=[]", "usv.ablations.seeds: []; must hold at least one seed"),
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


def _choice_options() -> dict[str, tuple]:
    """Every option of params.yaml whose valid values a configuration dataclass declares as a
    ``Literal`` (nested sections included), with those values."""
    import dataclasses

    from pipeline.common.params import field_choices
    from pipeline.nav.schedule import TrainConfig
    from pipeline.usv.algorithms.bc import BCConfig
    from pipeline.usv.algorithms.gail import GAILConfig
    from pipeline.usv.algorithms.trpo import TRPOConfig
    from pipeline.usv.env import EnvConfig, RewardConfig
    from pipeline.usv.expert import DemoGapConfig, ExpertConfig

    out: dict[str, tuple] = {}

    def walk(cls, where):
        out.update({f"{where}.{k}": v for k, v in field_choices(cls).items()})
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(f.default):
                walk(type(f.default), f"{where}.{f.name}")

    for cls, where in ((TrainConfig, "train"), (EnvConfig, "usv.env"), (RewardConfig, "usv.reward"),
                       (ExpertConfig, "usv.expert"), (DemoGapConfig, "usv.demo_gap"), (TRPOConfig, "usv.trpo"),
                       (GAILConfig, "usv.gail"), (BCConfig, "usv.bc")):
        walk(cls, where)
    params = compose()
    return {k: v for k, v in out.items() if _has(params, k)}


def _has(params, dotted):
    node = params
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def test_every_declared_choice_is_refused_by_name_before_any_stage_runs(tmp_path, capsys):
    from pipeline.config import main

    options = _choice_options()
    assert {"train.drl.grad_clip", "train.bc.forms", "train.dagger.optimizer", "usv.gail.reward_form",
            "usv.trpo.fisher_form"} <= set(options)
    out, params = tmp_path / "params.yaml", compose()
    for key, valid in options.items():
        value = "[bogus]" if isinstance(get(params, key), list) else "bogus"
        assert main(["--out", str(out), f"{key}={value}"]) == 2, key
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"error: {key}: 'bogus'") and f"valid: {', '.join(valid)}" in err, err
        assert not out.exists()


def test_num_train_targets_null_means_every_other_state(tmp_path):
    from pipeline.config import main

    assert main(["--out", str(tmp_path / "p.yaml"), "splits.num_train_targets=null"]) == 0
    assert yaml.safe_load((tmp_path / "p.yaml").read_text())["splits"]["num_train_targets"] is None


def test_num_train_targets_takes_a_fraction_and_refuses_other_non_whole_numbers(tmp_path, capsys):
    from pipeline.config import main

    assert main(["--out", str(tmp_path / "p.yaml"), "splits.num_train_targets=0.25"]) == 0
    assert yaml.safe_load((tmp_path / "p.yaml").read_text())["splits"]["num_train_targets"] == 0.25
    for bad in ("2.5", "0", "-3"):
        out = tmp_path / f"bad{bad}.yaml"
        assert main(["--out", str(out), f"splits.num_train_targets={bad}"]) == 2, bad
        assert "splits.num_train_targets" in capsys.readouterr().err and not out.exists()
    assert main(["--out", str(tmp_path / "t.yaml"), "splits.num_train_targets=text"]) == 2
    assert ("splits.num_train_targets: 'text'; expected a whole number, a fraction in (0, 1) or null "
            "(the default is null)") in capsys.readouterr().err


def test_a_null_default_still_checks_the_type_it_stands_for(tmp_path, capsys):
    """splits.exclude_lookalikes is null by default and a cosine when set: 0.999 passes, text does not."""
    from pipeline.config import main

    assert main(["--out", str(tmp_path / "p.yaml"), "splits.exclude_lookalikes=0.999"]) == 0
    assert yaml.safe_load((tmp_path / "p.yaml").read_text())["splits"]["exclude_lookalikes"] == 0.999
    assert main(["--out", str(tmp_path / "q.yaml"), "splits.exclude_lookalikes=close"]) == 2
    assert "splits.exclude_lookalikes: 'close'; expected a finite number or null" in capsys.readouterr().err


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
    compose_and_dump(out, str(CONF_DIR), None, name, str(ROOT / "pipeline"), ["splits.num_starts=7"])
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
