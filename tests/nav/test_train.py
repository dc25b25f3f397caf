"""Schedules: bad input fails early; determinism; IL -> DRL carries the weights; resume == uninterrupted."""

import dataclasses

import pytest
import torch

from pipeline.common.params import ConfigError
from pipeline.nav.algorithms.a2c import A2CConfig
from pipeline.nav.algorithms.bc import BCConfig
from pipeline.nav.env import EnvConfig, NavScene, SceneSet
from pipeline.nav.schedule import TrainConfig, parse_schedule, train_config
from pipeline.nav.train import Interrupted, run_schedule
from tests.nav.conftest import corridor_scene, grid_scene
from tests.nav.test_datasets_bc import dataset

SCENES = ["grid", "corridor"]


def tiny_setup():
    g, c = grid_scene(dim=8), corridor_scene(dim=8, seed=1)
    tg, tc = [0, 9, 20], [0, 4]
    ss = SceneSet([NavScene.from_scene(g, tg), NavScene.from_scene(c, tc)])
    return ss, [dataset(g, tg), dataset(c, tc)]


def tiny_cfg(**kw) -> TrainConfig:
    return TrainConfig(frames_per_unit=400, hidden=16, progress=False, log_every_updates=2,
                       env=EnvConfig(max_episode_steps=30), drl=A2CConfig(num_envs_per_scene=4),
                       bc=BCConfig(batch_size=16), **kw)


def sched(phases, name="s"):
    return parse_schedule(name, {"phases": phases}, frames_per_unit=400, all_scenes=SCENES)


def weights(model):
    return {k: v.clone() for k, v in model.state_dict().items()}


def same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("phases,needle", [
    ([{"algorithm": "ppo", "budget": {"frames": 10}}], "valid: a2c, bc, dagger, drl, gail, il"),
    ([{"algorithm": "drl"}], "needs a budget, one of: frames, units, seconds"),
    ([{"algorithm": "drl", "budget": {"frames": -5}}], "must be a finite positive number"),
    ([{"algorithm": "bc", "budget": {"hours": 1}}], "exactly one of frames, units, seconds"),
    ([], "non-empty list"),
    ([{"algorithm": "drl", "budget": {"units": 1}, "lr": 0}], "].lr: must be a finite positive number or absent"),
    ([{"algorithm": "drl", "budget": {"units": 1}, "lr": "3e-4"}], "].lr: must be a finite positive number"),
    ([{"algorithm": "drl", "budget": {"units": 1}, "rate": 1e-3}], "unknown key 'rate'"),
])
def test_bad_phases_fail_with_valid_options(phases, needle):
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(")):
        sched(phases)


def test_unbuilt_scene_fails_listing_built_ones():
    with pytest.raises(ConfigError, match="scene 'kitchen_99' is not built; valid: corridor, grid"):
        parse_schedule("x", {"phases": [{"algorithm": "drl", "budget": {"units": 1}}], "scenes": ["kitchen_99"]},
                       frames_per_unit=10, all_scenes=SCENES, built_scenes=SCENES)


def test_units_convert_and_unknown_train_key():
    s = sched([{"algorithm": "il", "budget": {"units": 1.5}}, {"algorithm": "drl", "budget": {"seconds": 2}}])
    assert s.phases[0].algorithm == "bc" and s.phases[0].frames == 600 and s.phases[1].seconds == 2.0
    assert s.scenes == tuple(SCENES)
    # an IL unit can have its own size (the study's units are one hour of each algorithm)
    s2 = parse_schedule("x", {"phases": [{"algorithm": "il", "budget": {"units": 2}},
                                         {"algorithm": "drl", "budget": {"units": 1}}]},
                        frames_per_unit=400, samples_per_unit=30, all_scenes=SCENES)
    assert [p.frames for p in s2.phases] == [60, 400]
    assert train_config({"drl": {"t_max": 3}, "seeds": [0]}).drl.t_max == 3
    with pytest.raises(ConfigError, match=r"train.drl: unknown key 'tmax'; valid: .*t_max"):
        train_config({"drl": {"tmax": 3}})


def test_same_seed_same_weights_other_seed_differs():
    ss, data = tiny_setup()
    s = sched([{"algorithm": "bc", "budget": {"frames": 100}}, {"algorithm": "drl", "budget": {"frames": 200}}])
    cfg = tiny_cfg()
    cfg = dataclasses.replace(cfg, drl=dataclasses.replace(cfg.drl, anneal_lr=True))  # the original's schedule
    a = run_schedule(s, ss, data, cfg, seed=3)
    b = run_schedule(s, ss, data, cfg, seed=3)
    c = run_schedule(s, ss, data, cfg, seed=4)
    assert same(weights(a.model), weights(b.model)) and not same(weights(a.model), weights(c.model))
    bc_frames, drl_frames = (p["frames"] for p in a.phases)
    assert 100 <= bc_frames < 116 and drl_frames == 200  # BC: batches of <= 16 samples; DRL: 5 x (8 agents x 5)
    drl = [r for r in a.history if r["algorithm"] == "drl"]
    assert drl and drl[-1]["frames"] == bc_frames + 200 and drl[-1]["lr"] < drl[0]["lr"]


def test_a_phase_lr_replaces_its_algorithms_lr_in_that_phase_only():
    ss, data = tiny_setup()
    cfg = tiny_cfg()
    phases = [{"algorithm": "bc", "budget": {"frames": 64}}, {"algorithm": "drl", "budget": {"frames": 80}, "lr": 3e-4},
              {"algorithm": "drl", "budget": {"frames": 80}}]
    s = sched(phases)
    assert [p.lr for p in s.phases] == [None, 3e-4, None] and s.phases[1].describe() == "drl 80 frames at lr 0.0003"
    r = run_schedule(s, ss, data, cfg, seed=2)
    assert [p["lr"] for p in r.phases] == [cfg.bc.lr, 3e-4, cfg.drl.lr]
    lrs = {(row["phase"], row["lr"]) for row in r.history}
    assert (1, 3e-4) in lrs and (2, cfg.drl.lr) in lrs and not any(lr == 3e-4 for ph, lr in lrs if ph != 1)
    # the weights differ from the same schedule at the section's lr, so the lr reached the optimiser
    plain = run_schedule(sched([phases[0], {"algorithm": "drl", "budget": {"frames": 80}}, phases[2]]), ss, data, cfg, seed=2)
    assert not same(weights(r.model), weights(plain.model))


def test_il_then_drl_starts_from_il_weights():
    ss, data = tiny_setup()
    il = run_schedule(sched([{"algorithm": "bc", "budget": {"frames": 160}}]), ss, data, tiny_cfg(), seed=5)
    both = sched([{"algorithm": "bc", "budget": {"frames": 160}}, {"algorithm": "drl", "budget": {"frames": 40}}])
    seen = {}
    from pipeline.nav.algorithms import a2c as a2c_mod

    orig = a2c_mod.A2C.update

    def spy(self, lr):
        if "w" not in seen:
            seen["w"] = weights(self.model)
        return orig(self, lr)

    a2c_mod.A2C.update = spy
    try:
        run_schedule(both, ss, data, tiny_cfg(), seed=5)
    finally:
        a2c_mod.A2C.update = orig
    assert same(seen["w"], weights(il.model))
    fresh = run_schedule(sched([{"algorithm": "drl", "budget": {"frames": 1}}]), ss, data,
                         tiny_cfg(), seed=5, interrupt_after_updates=None)
    assert not same(weights(fresh.model), weights(il.model))


def test_resume_equals_uninterrupted(tmp_path):
    ss, data = tiny_setup()
    s = sched([{"algorithm": "drl", "budget": {"frames": 200}}, {"algorithm": "bc", "budget": {"frames": 160}},
               {"algorithm": "drl", "budget": {"frames": 120}}])
    cfg = tiny_cfg(checkpoint_every_updates=3)
    full = run_schedule(s, ss, data, cfg, seed=7)
    ck = tmp_path / "resume.pt"
    for stop in (4, 6, 8):  # killed mid-phase, repeatedly, including just after a phase boundary
        with pytest.raises(Interrupted):
            run_schedule(s, ss, data, cfg, seed=7, resume_path=ck, interrupt_after_updates=stop)
        assert ck.exists()
    done = run_schedule(s, ss, data, cfg, seed=7, resume_path=ck)
    assert done.resumed
    assert same(weights(done.model), weights(full.model))
    strip = lambda h: [{k: v for k, v in r.items() if k != "seconds"} for r in h]  # noqa: E731
    assert strip(done.history) == strip(full.history)
    assert [p["frames"] for p in done.phases] == [p["frames"] for p in full.phases]


def test_resume_ignores_checkpoint_of_other_config(tmp_path):
    ss, data = tiny_setup()
    s = sched([{"algorithm": "drl", "budget": {"frames": 200}}])
    ck = tmp_path / "resume.pt"
    with pytest.raises(Interrupted):
        run_schedule(s, ss, data, tiny_cfg(checkpoint_every_updates=1), seed=1, resume_path=ck,
                     interrupt_after_updates=2)
    other = run_schedule(s, ss, data, tiny_cfg(checkpoint_every_updates=1), seed=2, resume_path=ck)
    plain = run_schedule(s, ss, data, tiny_cfg(checkpoint_every_updates=1), seed=2)
    assert not other.resumed and same(weights(other.model), weights(plain.model))



def _other_targets_setup():
    g, c = grid_scene(dim=8), corridor_scene(dim=8, seed=1)
    tg, tc = [0, 9, 21], [0, 4]  # one training target moved: what a changed `splits.seed` does
    return SceneSet([NavScene.from_scene(g, tg), NavScene.from_scene(c, tc)]), [dataset(g, tg), dataset(c, tc)]


@pytest.mark.parametrize("change", ["targets", "bc_data"])
def test_resume_ignores_checkpoint_of_other_inputs(tmp_path, change):
    """Same schedule, config and seed, other training targets (or other BC samples): the
    checkpoint is not resumed, and the run equals one that never saw it."""
    ss, data = tiny_setup()
    s = sched([{"algorithm": "bc", "budget": {"frames": 160}}, {"algorithm": "drl", "budget": {"frames": 200}}])
    cfg = tiny_cfg(checkpoint_every_updates=1)
    ck = tmp_path / "resume.pt"
    with pytest.raises(Interrupted):
        run_schedule(s, ss, data, cfg, seed=3, resume_path=ck, interrupt_after_updates=3)
    ss2, data2 = _other_targets_setup()
    if change == "bc_data":
        ss2 = ss
    other = run_schedule(s, ss2, data2, cfg, seed=3, resume_path=ck)
    plain = run_schedule(s, ss2, data2, cfg, seed=3)
    assert not other.resumed and same(weights(other.model), weights(plain.model))


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated", b"not a checkpoint"])
def test_unreadable_checkpoint_is_named_and_replaced(tmp_path, capsys, content):
    ss, data = tiny_setup()
    s = sched([{"algorithm": "drl", "budget": {"frames": 120}}])
    ck = tmp_path / "resume.pt"
    ck.write_bytes(content)
    out = run_schedule(s, ss, data, tiny_cfg(checkpoint_every_updates=1), seed=4, resume_path=ck)
    plain = run_schedule(s, ss, data, tiny_cfg(checkpoint_every_updates=1), seed=4)
    assert not out.resumed and same(weights(out.model), weights(plain.model))
    assert f"{ck}: unreadable checkpoint" in capsys.readouterr().out


_KILLED_RUN = """
import sys, torch
torch.set_num_threads(1)
from tests.nav.test_train import kill_schedule, tiny_cfg, tiny_setup
from pipeline.nav.train import run_schedule
ss, data = tiny_setup()
run_schedule(kill_schedule(), ss, data, tiny_cfg(checkpoint_every_updates=1), seed=5, resume_path=sys.argv[1])
"""


def kill_schedule():
    return sched([{"algorithm": "drl", "budget": {"frames": 6000}}, {"algorithm": "bc", "budget": {"frames": 800}},
                  {"algorithm": "drl", "budget": {"frames": 2000}}])


@pytest.fixture(scope="module")
def uninterrupted_kill_schedule():
    ss, data = tiny_setup()
    return run_schedule(kill_schedule(), ss, data, tiny_cfg(checkpoint_every_updates=1), seed=5)


@pytest.mark.parametrize("delay_s", [0.0, 0.5])
def test_resume_after_a_real_sigkill(tmp_path, delay_s, uninterrupted_kill_schedule):
    """A training process killed by SIGKILL (no cleanup, possibly mid-write of a checkpoint) and
    resumed in another process ends with the weights of an uninterrupted run."""
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    ck = tmp_path / "resume.pt"
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_RUN, str(ck)], cwd=root)
    try:
        deadline = time.monotonic() + 120
        while not ck.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(delay_s)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    if proc.returncode != -signal.SIGKILL:
        pytest.fail(f"the training process ended before it was killed (rc {proc.returncode}); make it longer")
    assert ck.exists()
    ss, data = tiny_setup()
    resumed = run_schedule(kill_schedule(), ss, data, tiny_cfg(checkpoint_every_updates=1), seed=5, resume_path=ck)
    full = uninterrupted_kill_schedule
    assert resumed.resumed
    assert same(weights(resumed.model), weights(full.model))
    # the phase records, which the stage writes to phases.json, are those of the run never killed
    # but for the clock and the flag that says it resumed
    from tests.e2e.outputs import masked

    assert masked(resumed.phases) == masked(full.phases) and len(full.phases) == 3


def test_equal_weights_give_equal_model_bytes(tmp_path):
    from pipeline.nav.model import save_model

    ss, data = tiny_setup()
    s = sched([{"algorithm": "bc", "budget": {"frames": 32}}])
    a = run_schedule(s, ss, data, tiny_cfg(), seed=1)
    b = run_schedule(s, ss, data, tiny_cfg(), seed=1)
    save_model(tmp_path / "x" / "model.pt", a.model, {"seed": 1})
    save_model(tmp_path / "y" / "model.pt", b.model, {"seed": 1})
    assert (tmp_path / "x/model.pt").read_bytes() == (tmp_path / "y/model.pt").read_bytes()


def test_bfloat16_falls_back_to_float32_without_native_support(monkeypatch, capsys):
    from pipeline.nav import train as tr

    assert tr.matmul_dtype_of("float32") == torch.float32
    monkeypatch.setattr(tr, "bfloat16_is_native", lambda: False)
    assert tr.matmul_dtype_of("bfloat16") == torch.float32
    assert "no native bfloat16" in capsys.readouterr().out
    monkeypatch.setattr(tr, "bfloat16_is_native", lambda: True)
    assert tr.matmul_dtype_of("bfloat16") == torch.bfloat16
    with pytest.raises(ValueError, match="train.matmul_dtype: 'fp8'; valid: float32, bfloat16"):
        tr.matmul_dtype_of("fp8")


def test_bfloat16_is_native_only_with_bf16_hardware_whatever_onednn_says(monkeypatch):
    # oneDNN calls every AVX-512 CPU bfloat16-capable and emulates it there (about 3x slower than
    # float32): only the AVX512-BF16 or AMX flags make it native.
    from pipeline.nav import train as tr

    monkeypatch.setattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", lambda: True, raising=False)
    for avx512_bf16, amx, native in ((False, False, False), (True, False, True), (False, True, True)):
        monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda v=avx512_bf16: v)
        monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda v=amx: v)
        assert tr.bfloat16_is_native() is native
    monkeypatch.delattr(torch.cpu, "_is_amx_tile_supported")
    assert tr.bfloat16_is_native() is False  # a torch without the probe: float32


def test_a_schedule_keeps_its_name_whatever_its_algorithms_are_called():
    for algo in ("drl", "a2c", "bc", "il", "dagger"):
        s = sched([{"algorithm": algo, "budget": {"frames": 10}}], name="my_schedule")
        assert s.name == "my_schedule" and s.phases[0].algorithm in ("drl", "bc", "dagger")


@pytest.mark.parametrize("damage", ["missing", "empty", "truncated", "not_a_model"])
def test_an_unreadable_model_file_is_one_error_naming_it(tmp_path, damage):
    from pipeline.common.errors import InputError
    from pipeline.nav.model import load_model, save_model

    ss, data = tiny_setup()
    result = run_schedule(sched([{"algorithm": "bc", "budget": {"frames": 32}}]), ss, data, tiny_cfg(), seed=1)
    path = tmp_path / "model.pt"
    save_model(path, result.model)
    assert load_model(path).hidden == result.model.hidden
    if damage == "missing":
        path.unlink()
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        torch.save({"weights": 1}, path)
    with pytest.raises(InputError, match=f"^{path}: ") as err:
        load_model(path)
    assert "\n" not in str(err.value)


def test_the_training_log_is_written_while_training_runs_and_equals_the_final_one(tmp_path):
    # `dvc plots show` during `dvc repro` draws the rows written so far; the log written at the end
    # holds the same rows (the live one is replaced whole)
    from pipeline.stages.train import LiveLog, write_outputs

    ss, data = tiny_setup()
    s = sched([{"algorithm": "bc", "budget": {"frames": 160}}, {"algorithm": "drl", "budget": {"frames": 400}}])
    out = tmp_path / "run"
    live = LiveLog(out / "dvclive")
    rows_seen = []

    def record(rec):
        live.record(rec)
        tsv = out / "dvclive/plots/metrics" / rec["algorithm"] / "loss.tsv"
        rows_seen.append((rec["algorithm"], len(tsv.read_text().splitlines()) - 1))

    result = run_schedule(s, ss, data, tiny_cfg(), seed=1, on_record=record)
    n_bc = sum(1 for a, _ in rows_seen if a == "bc")
    assert [n for a, n in rows_seen if a == "bc"] == list(range(1, n_bc + 1)) and n_bc >= 3
    assert [n for a, n in rows_seen if a == "drl"] == list(range(1, len(rows_seen) - n_bc + 1))
    live_rows = {p.relative_to(out / "dvclive"): [r.split("\t")[1:] for r in p.read_text().splitlines()]
                 for p in (out / "dvclive/plots").rglob("*.tsv")}
    write_outputs(out, result, s, tiny_cfg(), 1)
    final_rows = {p.relative_to(out / "dvclive"): [r.split("\t")[1:] for r in p.read_text().splitlines()]
                  for p in (out / "dvclive/plots").rglob("*.tsv")}
    assert live_rows == final_rows  # step and value columns (the first is a timestamp)


@pytest.mark.parametrize("stats,needle", [({"loss": 1.0}, "'frames', a whole number > 0; got None"),
                                          ({"frames": 0}, "got 0"),
                                          ({"frames": 40}, "must return 'episodes'")])
def test_an_update_that_breaks_the_trainer_protocol_is_named(monkeypatch, stats, needle):
    """run_schedule checks the first update of a phase against the Trainer protocol (registry.py)."""
    from pipeline.nav.algorithms import a2c

    ss, data = tiny_setup()
    monkeypatch.setattr(a2c.A2C, "update", lambda self, lr: dict(stats))
    with pytest.raises(TypeError, match=f"algorithm 'drl'.*{needle}"):
        run_schedule(sched([{"algorithm": "drl", "budget": {"frames": 200}}]), ss, data, tiny_cfg(), seed=0)


def test_a_schedule_continued_from_its_prefix_equals_training_it_from_scratch(tmp_path):
    """#21's prefix sharing: IL 1 + DRL 1 started from IL 1's end state gives the weights, log,
    measurements and phase records of training it whole (clock fields apart), through a chain of
    two prefixes; the monitor's measurements are part of the state."""
    from tests.e2e.outputs import masked
    from pipeline.nav.train import write_end_state

    ss, data = tiny_setup()
    cfg = tiny_cfg()

    def monitor(model):  # deterministic in the weights, as the real monitor is
        return {"w": float(model.fusion.weight.detach().double().sum())}

    phases = [{"algorithm": "bc", "budget": {"frames": 160}}, {"algorithm": "drl", "budget": {"frames": 200}},
              {"algorithm": "drl", "budget": {"frames": 120}}]
    whole = run_schedule(sched(phases, "whole"), ss, data, cfg, seed=7, monitor=monitor)
    ends = {}
    for k in (1, 2):
        start = ends.get(k - 1)
        part = run_schedule(sched(phases[:k], f"first{k}"), ss, data, cfg, seed=7, monitor=monitor, start_from=start)
        ends[k] = tmp_path / f"end{k}.pt"
        write_end_state(ends[k], part)
    for k in (1, 2):
        cont = run_schedule(sched(phases, "whole"), ss, data, cfg, seed=7, monitor=monitor, start_from=ends[k])
        assert cont.continued_from == str(ends[k]) and not cont.resumed
        assert same(weights(cont.model), weights(whole.model)), k
        assert masked(cont.history) == masked(whole.history) and masked(cont.quality) == masked(whole.quality)
        assert masked(cont.phases) == masked(whole.phases) and len(cont.phases) == 3
        assert cont.end_state["prefix_hash"] == whole.end_state["prefix_hash"]
    assert {q["phase"] for q in whole.quality} == {0, 1, 2}  # measured in every phase


@pytest.mark.parametrize("change,needle", [
    ("seed", "seed 8"),
    ("phases", "not the first 1 of schedule"),
    ("monitor", "not the first 1 of schedule"),
    ("not_a_state", "not the end state of a training run"),
    ("missing", "no such end state"),
])
def test_an_end_state_of_another_run_is_refused_naming_it(tmp_path, change, needle):
    from pipeline.common.errors import InputError
    from pipeline.nav.train import write_checkpoint, write_end_state

    ss, data = tiny_setup()
    cfg = tiny_cfg()
    drl = {"algorithm": "drl", "budget": {"frames": 40}}
    bc = {"algorithm": "bc", "budget": {"frames": 32}}
    end = tmp_path / "end.pt"
    write_end_state(end, run_schedule(sched([drl]), ss, data, cfg, seed=7))
    seed, phases, monitor = 7, [drl, bc], None
    if change == "seed":
        seed = 8
    elif change == "phases":
        phases = [bc, drl]
    elif change == "monitor":
        monitor = lambda model: {"w": 0.0}  # noqa: E731
    elif change == "not_a_state":
        write_checkpoint(end, {"config_hash": "x", "phase_index": 1})
    else:
        end = tmp_path / "absent.pt"
    with pytest.raises(InputError, match=needle) as err:
        run_schedule(sched(phases), ss, data, cfg, seed=seed, monitor=monitor, start_from=end)
    assert str(end) in str(err.value)


def test_the_code_digest_covers_the_training_code_and_nothing_else(tmp_path, monkeypatch):
    """An end state records the digest of the code that trained it; an edit to the report must not
    make it look foreign (DVC would not rerun the prefix, and the train stage would refuse it),
    while an edit to the environment must."""
    import shutil

    from pipeline.common import imports
    from pipeline.nav.train import code_digest

    shutil.copytree(imports.ROOT / "pipeline", tmp_path / "pipeline",
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(imports, "ROOT", tmp_path)
    before = code_digest()
    with open(tmp_path / "pipeline/nav/report.py", "a") as fh:
        fh.write("\n# an edit training never reads\n")
    assert code_digest() == before
    with open(tmp_path / "pipeline/nav/env.py", "a") as fh:
        fh.write("\n# an edit to the training code\n")
    assert code_digest() != before
