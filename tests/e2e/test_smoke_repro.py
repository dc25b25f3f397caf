"""The whole pipeline on the smoke profile: `dvc repro` in a temporary copy of the repo.

Checks the outputs hold numbers (not just that the command exited 0), and that a second
`dvc repro` has nothing to do.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from pipeline.config import ROOT, write_params
from pipeline.lockfile import LOCKS

LOCK_FILES = {str(lock) for lock in LOCKS}

pytestmark = pytest.mark.slow


def _copy_repo(dst: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for rel in files:
        src = ROOT / rel
        # the canonical run's results (and its locks, 130 stages of the default params) are not
        # the smoke run's; DVC also rewrites the whole lock after every stage, seconds for those
        if not src.is_file() or rel in LOCK_FILES or \
                rel.startswith(("data/", "models/nav/", "reports/", "evaluations/")) and not rel.endswith("README.md"):
            continue
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst / rel)


def _env() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    env["PYGLET_HEADLESS"] = "true"
    env["PIPELINE_THREADS"] = "1"
    env.pop("PYTHONPATH", None)
    return env


def _dvc(repo: Path, *args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=repo, env=_env(), capture_output=True, text=True)
    assert proc.returncode == 0, f"dvc {' '.join(args)} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout


# The graph CI runs: the smoke profile with one DAgger schedule of three (the one the plots
# draw), one USV setup of four (the ablations run on it too, so that they are compared with its
# defaults) and two ablations of nine. Every kind of stage still runs, in about half the time of
# the whole smoke graph; each schedule and ablation has its own unit tests, and
# tests/usv/test_stages.py trains and evaluates all four setups (both action types, both
# observation kinds) through the same stage functions.
SMOKE = ("profile=smoke", "train.schedule_names=[drl1,il1,drl2,il2,drl1_il1,il1_drl1,dagger1]",
         "usv.setups=[gaussian_positional]", "usv.ablations.setups=[gaussian_positional]",
         *(f"~usv.ablations.variants.{v}" for v in ("gail_no_absorbing", "gail_demo_gap", "trpo_unnormalised",
                                                    "trpo_no_absorbing", "gail_inertia_current",
                                                    "gail_from_scratch", "gail_grad_penalty")))
SCHEDULES = {"drl1", "il1", "drl2", "il2", "drl1_il1", "il1_drl1", "dagger1"}  # dvc.yaml's overlays draw these
SETUPS = ("gaussian_positional",)


def _smoke(*overrides: str) -> list[str]:
    """:data:`SMOKE` with ``overrides``; one that sets a key SMOKE sets replaces it (Hydra refuses two)."""
    keys = {o.split("=")[0].lstrip("+~") for o in overrides}
    return [o for o in SMOKE if o.split("=")[0].lstrip("+~") not in keys] + list(overrides)


def _init_smoke_repo(repo: Path, overrides: tuple[str, ...] = ()) -> Path:
    """A git repository holding the project with smoke params, committed (dvclive needs a commit)."""
    _copy_repo(repo)
    write_params(repo / "params.yaml", _smoke(*overrides))
    git = ["git", "-c", "user.name=smoke", "-c", "user.email=smoke@localhost"]
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    subprocess.run([*git, "add", "-A"], cwd=repo, check=True, capture_output=True)
    subprocess.run([*git, "commit", "-qm", "smoke"], cwd=repo, check=True)
    return repo


SOAK_SEED, SOAK_KILLS = 2024, 5
SOAK_LOCK_KILL = 2  # this kill (0-based) lands while DVC rewrites dvc.lock, cutting it short
# What the soak reproduces: one branch through every kind of navigation stage up to an
# evaluation (scenes, splits, experts, datasets, a prefix stage, a train stage that continues it,
# a DAgger train stage) and one through the USV part's demonstrations and a GAIL training run,
# 15 stages of the graph's 40: a third of the reference run's work, so it ends while the
# reference still runs instead of after it. The stages it leaves out are of the same kinds.
SOAK_TARGETS = ("evaluate@il1_drl1-0", "train@dagger1-0", "usv/dvc.yaml:usv_train@gaussian_positional-gail-0")


class _FaultSoak(threading.Thread):
    """The fault soak's interrupted `dvc repro SOAK_TARGETS`, in its own copy of the smoke repo, run beside the
    uninterrupted one (each stage runs on one thread, so the two runs share the two cores rather
    than the soak waiting for the reference). It is killed with SIGKILL (DVC and the stage it runs,
    as a laptop's power loss or a preempted job would) at SOAK_KILLS seeded moments, and rerun after
    each: a moment is the start of the k-th distinct stage over all the runs (one k in each of
    SOAK_KILLS equal slices of 90 % of the targets' stages; the stage a kill lost, which the rerun
    starts again, is not counted twice) plus a seeded 0-3 s into it. Kill
    SOAK_LOCK_KILL instead waits for DVC's next rewrite of dvc.lock and strikes while the file is
    shorter than it was: every later run first repairs it, as `make repro` does."""

    def __init__(self, repo: Path):
        super().__init__(daemon=True)
        self.repo, self.error = repo, None
        self.interrupted = self.recovered = 0  # recovered: a kill after which the rerun got going again (or finished)
        self.killed_in: list[str] = []
        self.lock_repairs = 0  # runs that found dvc.lock cut short by the kill before them
        self.rwlock_repairs = 0  # runs that found .dvc/tmp/rwlock unreadable (pipeline/lockfile.py)
        self.lock_cut = False  # kill SOAK_LOCK_KILL struck part-way through a rewrite of dvc.lock

    def run(self) -> None:
        try:
            self._soak()
        except BaseException as exc:  # re-raised by the test
            self.error = exc

    def _soak(self) -> None:
        from pipeline.launch import needed_for, stage_graph

        n_stages = len(needed_for(stage_graph(self.repo), SOAK_TARGETS))
        rng = random.Random(SOAK_SEED)
        moments = [(int((i + rng.random()) / SOAK_KILLS * 0.9 * n_stages) + 1, rng.uniform(0.0, 3.0))
                   for i in range(SOAK_KILLS)]
        started_before, finished = set(), False  # stages started in the earlier (killed) runs
        log = self.repo.parent / "soak.log"
        for i, (kth, delay) in enumerate(moments):
            self._repair_lock()  # as `make repro` does before `dvc repro`
            with open(log, "w") as fh:  # a file, not a pipe: a full pipe would stall the run it watches
                proc = subprocess.Popen([sys.executable, "-m", "dvc", "repro", *SOAK_TARGETS], cwd=self.repo,
                                        start_new_session=True,
                                        env={**_env(), "PYTHONUNBUFFERED": "1"}, stdout=fh, stderr=subprocess.STDOUT)
                while proc.poll() is None and len(started_before | set(_running(log.read_text()))) < kth:
                    time.sleep(0.1)
                try:
                    if i == SOAK_LOCK_KILL and proc.poll() is None:
                        self.lock_cut = _await_lock_rewrite(proc, self.repo / "dvc.lock")
                        delay = 0.0
                    rc = proc.wait(timeout=delay) if proc.poll() is None else proc.returncode
                except subprocess.TimeoutExpired:
                    rc = None
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
            out = log.read_text()
            if rc is not None:  # it ended before this moment: it must have ended well
                assert rc == 0, f"dvc repro after {self.interrupted} kills failed:\n{out[-3000:]}"
                self.recovered += self.interrupted > 0
                finished = True
                break
            self.recovered += self.interrupted > 0  # still running at the next moment: it did not refuse to start
            running = _running(out)
            started_before |= set(running)
            self.killed_in.append(running[-1] if running else "(between stages)")
            self.interrupted += 1
        self._repair_lock()
        _dvc(self.repo, "repro", *SOAK_TARGETS)  # to the end (nothing to do if the loop's last run finished)
        self.recovered += not finished and self.interrupted > 0

    def _repair_lock(self) -> None:
        """pipeline/lockfile.py: a kill while DVC rewrote dvc.lock leaves it cut short."""
        proc = subprocess.run([sys.executable, "-m", "pipeline.lockfile"], cwd=self.repo, env=_env(),
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        self.lock_repairs += "cut short" in proc.stdout
        self.rwlock_repairs += "rwlock: unreadable" in proc.stdout


def _await_lock_rewrite(proc: subprocess.Popen, lock: Path, patience_s: float = 60.0) -> bool:
    """Return once ``proc`` (a `dvc repro`) is part-way through rewriting ``lock``: DVC opens it for
    writing (which empties it) and writes it out in buffered chunks, so the file is then shorter
    than the last whole one. Polled every 2 ms; True if it saw that, False after ``patience_s`` or
    when the run ended first."""
    def size() -> int:
        try:
            return lock.stat().st_size
        except FileNotFoundError:
            return 0

    whole, deadline = size(), time.monotonic() + patience_s
    while proc.poll() is None and time.monotonic() < deadline:
        now = size()
        if 0 < now < whole:
            return True
        if now > whole:  # a rewrite finished between two polls
            whole = now
        time.sleep(0.002)
    return False


def _running(log: str) -> list[str]:
    """The stages a `dvc repro` log says it started, in order."""
    return [line.split("'")[1] for line in log.splitlines() if line.startswith("Running stage '")]


_SOAK: dict[str, _FaultSoak] = {}


@pytest.fixture(scope="module")
def smoke_repo(tmp_path_factory):
    repo = _init_smoke_repo(tmp_path_factory.mktemp("repo"))
    soak = _SOAK["soak"] = _FaultSoak(_init_smoke_repo(tmp_path_factory.mktemp("soak")))
    soak.start()
    out = _dvc(repo, "repro")
    return repo, out


def test_scenes_and_experts_hold_numbers(smoke_repo):
    repo, _ = smoke_repo
    from pipeline.common.params import load_params

    params = load_params(repo / "params.yaml")
    names = params["scenes"]["names"]
    for name in names:
        with h5py.File(repo / "data/scenes" / f"{name}.h5", "r") as fh:
            feats = fh["resnet_feature"][()]
            assert feats.shape[0] == fh["graph"].shape[0] > 0
            assert np.isfinite(feats).all() and feats.std() > 0
            assert fh.attrs["encoder"] == params["encoder"]["name"]
        report = json.loads((repo / "data/experts" / f"{name}.json").read_text())
        assert report["num_states"] > 0 and report["max_distance"] > 0 and report["reachable_fraction"] > 0.5
        assert report["verified_against_dump"] is True
        split = json.loads((repo / "data/splits/seed0" / f"{name}.json").read_text())
        assert len(split["eval_targets"]) == params["splits"]["num_eval_targets"]
        assert list((repo / "reports/scenes" / name).glob("*.png"))


def test_second_repro_does_nothing(smoke_repo):
    repo, _ = smoke_repo
    out = _dvc(repo, "status")
    assert "changed" not in out, out
    out = _dvc(repo, "repro")
    assert "Running stage" not in out, out


def test_a_repro_killed_at_seeded_moments_recovers_every_output(smoke_repo, record_property):
    """Fault soak (:class:`_FaultSoak`, run beside the reference run): after its kills and reruns,
    every output of its targets equals the uninterrupted run's (clock fields masked, see
    tests/e2e/outputs.py) and `dvc status` of them is clean. Runs before the tests that edit the
    smoke repo."""
    from tests.e2e.outputs import differing

    reference, _ = smoke_repo
    soak = _SOAK["soak"]
    soak.join(timeout=1800)
    assert not soak.is_alive(), "the fault soak did not end in 30 minutes"
    if soak.error is not None:
        raise soak.error
    status = _dvc(soak.repo, "status", "--with-deps", *SOAK_TARGETS)
    assert "changed" not in status and "modified" not in status, status
    diff, compared = differing(reference, soak.repo, part=True)
    # printed after the run (tests/conftest.py), from worker processes too
    record_property("summary", f"fault soak: {soak.interrupted} interruptions, {soak.recovered} recovered, "
                    f"{len(diff)} outputs differ ({compared} compared); killed in: {', '.join(soak.killed_in)}; "
                    f"dvc.lock repaired after {soak.lock_repairs} (kill {SOAK_LOCK_KILL + 1} "
                    f"{'struck' if soak.lock_cut else 'missed'} a rewrite of it), .dvc/tmp/rwlock after "
                    f"{soak.rwlock_repairs}")
    assert soak.interrupted >= 3, f"only {soak.interrupted} of {SOAK_KILLS} kills landed before the run ended"
    assert soak.recovered == soak.interrupted and not diff, diff[:10]


def test_a_clone_pulls_the_results_from_the_remote_and_reruns_nothing(smoke_repo, tmp_path_factory):
    """The remote convention (.dvc/config: remote `storage`, a directory beside the repository by
    default, pointed elsewhere with `dvc remote modify --local`): the run's author pushes the cached
    outputs and commits dvc.lock with the small ones; a clone pulls, is up to date, reruns nothing."""
    repo, _ = smoke_repo
    remote = tmp_path_factory.mktemp("remote")
    _dvc(repo, "remote", "modify", "--local", "storage", "url", str(remote))
    _dvc(repo, "push")
    git = ["git", "-c", "user.name=smoke", "-c", "user.email=smoke@localhost"]
    subprocess.run([*git, "add", "-A"], cwd=repo, check=True, capture_output=True)
    subprocess.run([*git, "commit", "-qm", "smoke results"], cwd=repo, check=True, capture_output=True)
    clone = tmp_path_factory.mktemp("clone") / "repo"
    subprocess.run(["git", "clone", "-q", str(repo), str(clone)], check=True)
    assert _dvc(clone, "remote", "list").split()[:1] == ["storage"]
    _dvc(clone, "remote", "modify", "--local", "storage", "url", str(remote))
    _dvc(clone, "pull")
    assert "up to date" in _dvc(clone, "status")
    out = _dvc(clone, "repro")
    assert "Running stage" not in out, out[-2000:]
    for rel in ("models/nav/drl1/seed0/model.pt", "data/scenes/grid_a.h5", "models/usv"):
        assert (clone / rel).exists(), rel


def test_reports_hold_numbers(smoke_repo):
    repo, _ = smoke_repo
    import pandas as pd

    table = pd.read_csv(repo / "reports/table1.csv", index_col=0)
    assert table.loc["drl1", "mean"] == pytest.approx(100.0)
    for sched in (*(SCHEDULES - {"drl1"}), "random"):
        assert np.isfinite(table.loc[sched, "mean"]) and table.loc[sched, "mean"] > 0
    # the oracle walks shortest paths: far fewer steps than any learned or random policy
    assert table.loc["oracle", "mean"] < table.loc["random", "mean"]
    metrics = json.loads((repo / "reports/metrics.json").read_text())
    assert metrics["claims_total"] == 6 and set(metrics["success_rate"]) >= {"drl1", "il2", "oracle"}
    assert metrics["success_rate"]["oracle"] == 1.0
    records = pd.read_csv(repo / "evaluations/il2/seed0/episodes.csv")
    assert (records.steps >= records.shortest).all() and records.success.any()
    index = (repo / "reports/index.md").read_text()
    assert "Table 1" in index and "IL 2 beats DRL 2" in index
    # the default reading: the log scale with its bootstrap interval, paired claims, the arithmetic beside
    assert "`report.aggregation: geometric`" in index and "paired hierarchical bootstrap interval" in index
    assert "Verdicts, paired" in index and "The arithmetic reading" in index
    for png in ("figure4.png", "generalisation.png", "trajectories.png", "learning_curves.png"):
        assert (repo / "reports" / png).stat().st_size > 5000
    phases = json.loads((repo / "models/nav/il1_drl1/seed0/phases.json").read_text())
    algos = [p["algorithm"] for p in (phases["phases"] if isinstance(phases, dict) else phases)]
    assert algos == ["bc", "drl"] or algos == ["il", "drl"], algos
    bc, drl = phases["phases"]
    assert 0.0 <= bc["final_accuracy"] <= 1.0 and 0.0 <= drl["final_success"] <= 1.0
    assert 0.0 <= bc["final_heldout_accuracy"] <= 1.0 and drl["final_length_ratio"] >= 1.0
    assert "BC acc" in index and "held out" in index and "len/sp" in index and "learning_curves.png" in index
    # the evaluation-vs-training-time curves: every schedule, both probes, the random walk's level
    curves = pd.read_csv(repo / "reports/learning_curves.csv")
    assert set(curves.schedule) == SCHEDULES
    dagger = json.loads((repo / "models/nav/dagger1/seed0/phases.json").read_text())["phases"]
    assert [p["algorithm"] for p in dagger] == ["dagger"] and 0.0 <= dagger[0]["final_accuracy"] <= 1.0
    assert set(curves.probe) == {"train", "unseen"} and (curves.ratio >= 1.0).all()
    assert (curves.random_walk > 1.0).all() and (curves.groupby(["schedule", "seed"]).seconds.max() > 0).all()
    # the unseen-scene test: trained without grid_b (the last scene), run there with grid_a's head,
    # a fresh head and the random walk, scored at both smoke caps; its table in the report
    unseen = pd.read_csv(repo / "evaluations/unseen_scene/seed0/episodes.csv")
    assert set(unseen.scene) == {"grid_b"} and list(dict.fromkeys(unseen.policy)) == [
        "head of grid_a", "fresh head", "random walk"]
    assert {"success_100", "success_500"} <= set(unseen.columns)
    table = (repo / "reports/unseen_scene.md").read_text()
    assert "# The unseen-scene test" in table and "held out: grid_b" in table
    assert "| policy on grid_b | success within 100 steps | success within 500 steps |" in table
    assert "| head of grid_a |" in table and "| random walk |" in table
    # the index carries the test too, with IL 1's own evaluation on grid_b (trained with it) below it
    section = index.split("## A scene the network never saw", 1)[1].split("\n## ", 1)[0]
    assert "| head of grid_a |" in section and "| IL 1 trained with the scene, its own head (evaluate stage) |" in section
    assert "| pairs within 2x shortest |" in index


def test_the_coverage_ladder_runs_as_stages(smoke_repo):
    # coverage.seeds: [0] in the smoke profile: IL 1 at 2 training targets per scene and at every
    # state (DVC renders the null rung as None, in the stage's name and its folder), one table
    repo, out = smoke_repo
    import pandas as pd

    assert "Running stage 'coverage@0-None-il1'" in out and "Running stage 'coverage_report@0'" in out
    few = pd.read_csv(repo / "data/coverage/seed0/T2/il1/episodes.csv")
    every = pd.read_csv(repo / "data/coverage/seed0/TNone/il1/episodes.csv")
    assert (few.train_targets == 2).all() and (every.train_targets > 2).all()
    assert list(few[["scene", "target", "start"]].itertuples(index=False)) == \
        list(every[["scene", "target", "start"]].itertuples(index=False))  # the same trials at every rung
    assert (few.nearest >= every.nearest).all() and (every.nearest >= 1).all()
    table = pd.read_csv(repo / "reports/coverage/seed0/ladder.csv", dtype={"T": str})
    assert list(table["T"]) == ["2", "all", "-"] and table.success.between(0, 1).all()
    assert "| 2 | il1 | 2-2 |" in (repo / "reports/coverage/seed0/ladder.md").read_text()
    assert (repo / "reports/coverage/seed0/ladder.png").stat().st_size > 5000
    # a rung added by override is one new stage: the others do not depend on the list of rungs
    before = (repo / "params.yaml").read_text()
    try:
        write_params(repo / "params.yaml", _smoke("coverage.rungs=[2,null,3]"))
        changed = set(json.loads(_dvc(repo, "status", "--json")))
        assert changed == {"check_params", "coverage@0-3-il1", "coverage_report@0"}, sorted(changed)
    finally:
        (repo / "params.yaml").write_text(before)


def test_usv_report_holds_numbers(smoke_repo):
    repo, _ = smoke_repo
    metrics = json.loads((repo / "reports/usv/metrics.json").read_text())
    assert metrics["expert_success"] == 100.0  # the scripted expert clears every validation start
    for setup in SETUPS:
        for method in ("IL", "RL", "BC"):
            m = metrics[f"{setup}_{method}"]
            assert 0.0 <= m["ci_low"] <= m["success"] <= m["ci_high"] <= 100.0
    table, curves = (repo / "reports/usv/table.md").read_text().split("## Learning curves")
    rows = lambda text: sum(line.startswith(("| gaussian", "| categorical")) for line in text.splitlines())  # noqa: E731
    assert rows(table) == rows(curves) == 3 * len(SETUPS)  # the results, and one learning curve per row
    assert (repo / "reports/usv/paths.png").stat().st_size > 5000
    assert (repo / "reports/usv/curves.png").stat().st_size > 5000


def test_editing_one_schedule_reruns_only_its_stages(smoke_repo):
    # a schedule that is not in train.prefixes: its own train stage (which still continues from
    # il1's end state), evaluation and the report; no other schedule's stage. (Editing a prefix
    # schedule reruns its prefix stage and the train stages that continue its end state.)
    repo, _ = smoke_repo
    before = (repo / "params.yaml").read_text()
    try:
        write_params(repo / "params.yaml", _smoke(
            "schedules.il1_drl1.phases=[{algorithm: il, budget: {units: 1}},{algorithm: drl, budget: {units: 2}}]"))
        status = json.loads(_dvc(repo, "status", "--json"))
        changed = set(status)
        assert "train@il1_drl1-0" in changed
        # check_params reruns on any params change; its stamp does not change, so nothing else follows
        assert changed <= {"check_params", "train@il1_drl1-0", "evaluate@il1_drl1-0", "report"}, changed
    finally:
        (repo / "params.yaml").write_text(before)


def _outputs(repo: Path) -> dict[str, bytes]:
    """Every output file of the smoke run (cached or not) by path."""
    return {str(p.relative_to(repo)): p.read_bytes() for d in ("data", "models", "evaluations", "reports")
            for p in sorted((repo / d).rglob("*")) if p.is_file() and ".resume" not in p.parts}


# (what a user might write into params.yaml, the text the one-line refusal must hold): a misspelt
# key and a value out of range, through `dvc repro`; every other refusal is the same check_params
# call, tested in-process with its message (tests/foundation/test_config.py)
BAD = [
    (lambda t: t.replace("  drl:\n", "  drl:\n    no_such_key: 1\n", 1), "no_such_key"),
    (lambda t: t.replace("  hidden: 64\n", "  hidden: 0\n", 1), "train.hidden: 0"),
]


def test_a_bad_setting_stops_repro_before_any_output_is_deleted(smoke_repo):
    """The check_params stage runs first: each bad value stops `dvc repro` in one line, and every
    output of the good run, cached or not, is still there and unchanged."""
    repo, _ = smoke_repo
    before = (repo / "params.yaml").read_text()
    outputs = _outputs(repo)
    refused = 0
    try:
        for edit, message in BAD:
            bad = edit(before)
            assert bad != before, message
            (repo / "params.yaml").write_text(bad)
            proc = subprocess.run([sys.executable, "-m", "dvc", "repro"], cwd=repo, env=_env(), capture_output=True,
                                  text=True)
            errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
            assert proc.returncode != 0 and "Running stage 'check_params'" in proc.stdout
            assert len(errors) == 1 and message in errors[0], proc.stderr[-2000:]
            assert "train@" not in proc.stdout  # nothing after the check ran
            refused += 1
    finally:
        (repo / "params.yaml").write_text(before)
    # check_params' own stamp is the one output DVC removes before the check runs; the next good
    # repro writes it again, byte for byte (below), and nothing downstream can run without it
    stamp = outputs.pop("data/params_checked")
    after = _outputs(repo)
    damaged = [k for k, v in outputs.items() if after.get(k) != v]
    print(f"{len(BAD)} kinds tried, {refused} refused, {len(damaged)} outputs damaged")
    assert not damaged, damaged[:10]
    out = _dvc(repo, "repro")  # the check passes again and writes the same stamp: nothing else reruns
    assert "Running stage" not in out.replace("Running stage 'check_params'", ""), out
    assert _outputs(repo) == {**outputs, "data/params_checked": stamp}


def test_a_new_schedule_is_an_override_not_code(smoke_repo):
    repo, _ = smoke_repo
    before = (repo / "params.yaml").read_text()
    try:
        write_params(repo / "params.yaml", _smoke(
            "+schedules.il3.phases=[{algorithm: il, budget: {units: 3}}]",
            "train.schedule_names=[drl1,il1,drl2,il2,drl1_il1,il1_drl1,dagger1,il3]"))
        status = json.loads(_dvc(repo, "status", "--json"))
        assert {"train@il3-0", "evaluate@il3-0"} <= set(status), sorted(status)
        _dvc(repo, "repro", "train@il3-0")
        phases = json.loads((repo / "models/nav/il3/seed0/phases.json").read_text())["phases"]
        assert [p["algorithm"] for p in phases] == ["bc"] and phases[0]["frames"] >= 3 * 2000
    finally:
        (repo / "params.yaml").write_text(before)


def test_forced_retrain_with_the_same_seed_reruns_no_evaluation(smoke_repo):
    # equal weights give equal model.pt bytes, and the evaluate stage does not read the files that
    # hold wall-clock figures (phases.json, quality.json), so only the report reruns
    repo, _ = smoke_repo
    before = (repo / "models/nav/drl1/seed0/model.pt").read_bytes()
    _dvc(repo, "repro", "-f", "-s", "train@drl1-0")  # -s: this stage only, not its upstream
    assert (repo / "models/nav/drl1/seed0/model.pt").read_bytes() == before
    status = json.loads(_dvc(repo, "status", "--json"))
    assert "evaluate@drl1-0" not in status and "generalise@0" not in status, sorted(status)
    # what a `dvc repro` would rerun: the report (it reads phases.json's wall times), and the
    # params check if an earlier test left params.yaml as it found it but its check stale; not
    # rerun here: the later tests need the outputs, not a current report
    assert "report" in status and set(status) <= {"report", "check_params"}, sorted(status)


def test_returning_to_a_config_restores_training_from_the_run_cache(smoke_repo):
    # config A (the smoke params), then B (another DRL lr: every train stage with a DRL phase is
    # stale; one of them, a mixed schedule that continues IL 1's prefix stage, is rerun), then A
    # again: DVC restores A's training from the run-cache instead of training
    repo, _ = smoke_repo
    a = (repo / "params.yaml").read_text()
    stages = ("train@il1_drl1-0",)
    try:
        write_params(repo / "params.yaml", _smoke("train.drl.lr=0.002"))
        stale = json.loads(_dvc(repo, "status", "--json"))
        # exactly the stages with a DRL phase: each train stage's params are its own settings
        # (train_plan), so no IL or DAgger stage, nor IL 1's prefix, sees a DRL setting
        assert {s for s in stale if s.startswith("train")} == \
            {"train@drl1-0", "train@drl2-0", "train@drl1_il1-0", "train@il1_drl1-0"}, sorted(stale)
        out_b = _dvc(repo, "repro", *stages)
        assert out_b.count("Running stage 'train@") == len(stages), out_b[-2000:]
    finally:
        (repo / "params.yaml").write_text(a)
    out_a = _dvc(repo, "repro", *stages)
    assert "Running stage 'train@" not in out_a, out_a[-2000:]
    assert out_a.count("is cached - skipping run") >= len(stages), out_a[-2000:]


def test_plots_page_draws_every_chart_in_chromium(smoke_repo, tmp_path):
    # the DVC plots page (`make plots`: the per-stage dvclive charts, the overlays of all schedules
    # and the report's figures) opened in Debian's headless Chromium through Playwright
    repo, _ = smoke_repo
    vega = ROOT / ".cache/vega"
    if vega.is_dir():  # scripts/vega.sh fetches it from the npm registry otherwise
        shutil.copytree(vega, repo / ".cache/vega", dirs_exist_ok=True)
    proc = subprocess.run(["bash", "scripts/plots.sh"], cwd=repo, env=_env(), capture_output=True, text=True)
    assert proc.returncode == 0 and "failed to load" not in proc.stdout + proc.stderr, proc.stdout + proc.stderr
    shot = tmp_path / "plots.png"
    proc = subprocess.run([sys.executable, "scripts/check_plots_page.py", "dvc_plots/index.html", "--screenshot",
                           str(shot)], cwd=repo, env=_env(), capture_output=True, text=True)
    result = json.loads(proc.stdout) if proc.stdout.startswith("{") else {}
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert result["charts"] >= 6 and result["drawn"] == result["charts"], result
    assert result["images"] >= 4 and not result["images_not_loaded"], result
    assert result["page_errors"] == [] and result["failed_requests"] == [], result
    assert shot.stat().st_size > 50_000


def test_fan_out_through_submitit_restores_every_stage_from_the_run_cache(smoke_repo, tmp_path_factory):
    # the launcher runs the stale stages as submitit jobs (its local executor), each in a git
    # worktree sharing one DVC cache; the final plain `dvc repro` restores every stage the jobs ran
    # from the run-cache and leaves nothing stale.
    # Two targets that compute side by side, on a repo whose cache is the smoke run's (as a team's
    # shared cache would be): one learning-curve point instead of the smoke run's two makes every
    # USV training stage stale; the demonstrations upstream of the two have the smoke run's params
    # and are restored from its run-cache, and the TRPO and GAIL runs themselves compute, as two
    # jobs of the last wave. Named without their file (usv/dvc.yaml), as a user may.
    reference, _ = smoke_repo
    repo = _init_smoke_repo(tmp_path_factory.mktemp("fanout"), ("usv.train.curve_points=1",))
    _dvc(repo, "cache", "dir", "--local", str(reference / ".dvc" / "cache"))
    targets = ("usv_train@gaussian_positional-trpo-0", "usv_train@gaussian_positional-gail-0")
    proc = subprocess.run([sys.executable, "-m", "pipeline.launch", "--jobs", "2", "--cluster", "local",
                           "--workdir", str(tmp_path_factory.mktemp("fanout_work")), *targets],
                          cwd=repo, env=_env(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    log = proc.stdout
    assert "waves" in log and "wave 0:" in log
    assert all(f" usv/dvc.yaml:{t} ran in" in log for t in targets), log[-3000:]
    assert " usv/dvc.yaml:usv_demos restored in" in log, log[-3000:]
    assert "left to the final" not in log  # the last wave is two stages wide: both are jobs
    assert "-bc-0" not in log and "usv_evaluate" not in log and "scenes@" not in log  # only what the targets need
    final = [line for line in log.splitlines() if line.startswith("final dvc repro")][-1]
    assert "usv_train@" not in final and "usv_demos" not in final, final  # neither trained nor recorded here
    assert int(final.split(": ")[1].split(" stages restored")[0]) >= 3, final  # the demonstrations, both runs
    status = _dvc(repo, "status", "--with-deps", *(f"usv/dvc.yaml:{t}" for t in targets))
    assert "changed" not in status, status
    from pipeline.common.params import load_params

    total = load_params(repo / "params.yaml")["usv"]["train"]["total_steps"]
    for t in targets:  # this run's curve (start and one point), not the smoke run's three records
        method = t.split("-")[1]
        curve = json.loads((repo / "models/usv" / t.split("@")[1] / "curve.json").read_text())
        assert [r["steps"] for r in curve] == [0, total[method]], curve
        assert all(0.0 <= r["validation"] <= 1.0 and 0.0 <= r["extended"] <= 1.0 for r in curve), curve
