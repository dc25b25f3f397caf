"""The fan-out launcher's planning, on hand-made stage graphs (the run itself is an e2e test)."""

import pytest

from pipeline.launch import (LaunchError, downstream_closure, launch, needed_for, resolve_targets, run_pool, split_tail,
                             stage_graph, waves)

# scenes -> splits -> experts -> datasets -> train@a, train@b -> evaluate@a, evaluate@b -> report;
# the USV stages live in another dvc.yaml, so DVC addresses them by file and name
DEMOS, TRAIN = "usv/dvc.yaml:usv_demos", "usv/dvc.yaml:usv_train"
GRAPH = {
    "scenes": [], "splits": ["scenes"], "experts": ["scenes", "splits"], "datasets": ["experts", "splits"],
    "train@a": ["datasets", "scenes"], "train@b": ["datasets"], "evaluate@a": ["train@a", "scenes"],
    "evaluate@b": ["train@b"], "report": ["evaluate@a", "evaluate@b", "train@a", "train@b"],
    DEMOS: [], TRAIN: [DEMOS],
}


def test_waves_put_every_stage_after_what_it_reads():
    plan = waves(GRAPH, GRAPH)
    assert plan == [["scenes", DEMOS], ["splits", TRAIN], ["experts"], ["datasets"],
                    ["train@a", "train@b"], ["evaluate@a", "evaluate@b"], ["report"]]
    where = {s: i for i, w in enumerate(plan) for s in w}
    assert all(where[u] < where[s] for s, ups in GRAPH.items() for u in ups)


def test_only_stale_stages_and_their_downstream_run():
    todo = downstream_closure(GRAPH, ["train@b"])
    assert todo == {"train@b", "evaluate@b", "report"}
    # stages outside the set do not hold a wave back: train@b goes first
    assert waves(GRAPH, todo) == [["train@b"], ["evaluate@b"], ["report"]]
    assert downstream_closure(GRAPH, []) == set() and waves(GRAPH, []) == []


def test_targets_keep_only_the_stale_stages_they_need():
    # everything stale; `report` needs the navigation chain and not the USV stages
    assert needed_for(GRAPH, ["report"]) == set(GRAPH) - {DEMOS, TRAIN}
    # a stage of the other dvc.yaml is found by its name alone, or by file and name
    for usv in ("usv_train", TRAIN):
        assert needed_for(GRAPH, ["evaluate@b", usv]) == {"scenes", "splits", "experts", "datasets", "train@b",
                                                          "evaluate@b", DEMOS, TRAIN}
    todo = downstream_closure(GRAPH, ["train@b", DEMOS]) & needed_for(GRAPH, ["evaluate@b"])
    assert todo == {"train@b", "evaluate@b"}
    with pytest.raises(LaunchError, match="stage 'evaluate@c' is not in dvc.yaml; valid: datasets, evaluate@a"):
        needed_for(GRAPH, ["evaluate@c"])


def test_targets_are_resolved_to_addresses_for_the_final_repro():
    # `dvc repro usv_train` at the root does not find a stage of usv/dvc.yaml (the final repro of a
    # launch with bare USV names failed so, after its jobs had run); the address does
    assert resolve_targets(GRAPH, ["usv_train", "report", TRAIN]) == [TRAIN, "report", TRAIN]
    assert resolve_targets(GRAPH, []) == []
    with pytest.raises(LaunchError, match="stage 'usv_evaluate' is not in dvc.yaml"):
        resolve_targets(GRAPH, ["usv_evaluate"])


class Clock:
    """A simulated clock: the pool's sleep advances it, a job is done when its duration has passed."""

    def __init__(self):
        self.now = 0.0

    def sleep(self, s):
        self.now += s


class FakeJob:
    def __init__(self, clock, seconds, stage):
        self.clock, self.start, self.end = clock, clock.now, clock.now + seconds
        self.stage, self.cancelled = stage, False

    def done(self):
        return self.clock.now >= self.end

    def cancel(self):
        self.cancelled = True


def _pool(graph, todo, jobs, seconds, fail=()):
    clock, started, ended = Clock(), {}, {}

    def submit(stage, slot):
        assert slot not in {j.slot for j in started.values() if j.stage not in ended}, "a slot ran two jobs"
        job = started[stage] = FakeJob(clock, seconds.get(stage, 1.0), stage)
        job.slot = slot
        return job

    def finished(stage, slot, job):
        ended[stage] = clock.now
        if stage in fail:
            raise LaunchError(f"stage {stage} failed")
        return stage

    results = run_pool(graph, waves(graph, todo), jobs, submit, finished, poll_s=0.5, sleep=clock.sleep)
    return results, started, ended


def test_the_pool_refills_a_slot_as_soon_as_its_job_ends():
    # two slots, one slow stage beside three quick ones of the same wave: the quick ones follow each
    # other in the second slot while the slow one runs (a batch of two would wait for the slow one)
    graph = {"slow": [], "q1": [], "q2": [], "q3": [], "after_q1": ["q1"], "after_slow": ["slow"]}
    results, started, ended = _pool(graph, graph, 2, {"slow": 10.0})
    assert sorted(results) == sorted(graph)
    assert started["q2"].start < ended["slow"] and started["q3"].start < ended["slow"]
    assert started["after_q1"].start < ended["slow"]  # a stage starts once its own inputs are done
    assert started["after_slow"].start >= ended["slow"]


def test_the_pool_never_starts_a_stage_before_what_it_reads():
    seconds = {"datasets": 3.0, "train@a": 5.0, DEMOS: 7.0}
    for jobs in (1, 2, 3, 8):
        results, started, ended = _pool(GRAPH, GRAPH, jobs, seconds)
        assert sorted(results) == sorted(GRAPH)
        for s, ups in GRAPH.items():
            assert all(started[s].start >= ended[u] for u in ups), (jobs, s)
        running = [sum(1 for j in started.values() if j.start <= t < ended[j.stage]) for t in
                   [x / 2 for x in range(60)]]
        assert max(running) <= jobs


def test_a_failed_stage_cancels_the_running_jobs_and_starts_no_more():
    # wave 0 in plan order: bad and long start; bad fails after 1 s while long (10 s) still runs
    graph = {"bad": [], "long": [], "other": [], "down": ["bad"]}
    started = {}

    def submit(stage, slot):
        started[stage] = FakeJob(clock, {"long": 10.0}.get(stage, 1.0), stage)
        return started[stage]

    def finished(stage, slot, job):
        if stage == "bad":
            raise LaunchError("stage bad failed")
        return stage

    clock = Clock()
    with pytest.raises(LaunchError, match="stage bad failed"):
        run_pool(graph, waves(graph, graph), 2, submit, finished, poll_s=0.5, sleep=clock.sleep)
    assert sorted(started) == ["bad", "long"] and started["long"].cancelled


def test_the_trailing_single_stages_are_left_to_the_final_repro():
    # evaluate@a and evaluate@b run side by side as jobs; report alone would first restore all
    # nine stages above it in a fresh worktree, which the final repro does anyway
    jobs, tail = split_tail(waves(GRAPH, set(GRAPH) - {DEMOS, TRAIN}))
    assert jobs[-1] == ["evaluate@a", "evaluate@b"] and tail == ["report"]
    # a chain has nothing to fan out at its end; a plan that ends wide keeps every wave
    assert split_tail([["a"], ["b", "c"], ["d"], ["e"]]) == ([["a"], ["b", "c"]], ["d", "e"])
    assert split_tail([["a"], ["b", "c"]]) == ([["a"], ["b", "c"]], []) and split_tail([]) == ([], [])


def test_a_cycle_and_bad_options_are_one_line_errors(tmp_path):
    with pytest.raises(LaunchError, match="cycle"):
        waves({"a": ["b"], "b": ["a"]}, ["a", "b"])
    with pytest.raises(LaunchError, match="--jobs: 0"):
        launch(tmp_path, jobs=0, cluster="local")
    with pytest.raises(LaunchError, match="--cluster: 'pbs'; valid: local, slurm, debug"):
        launch(tmp_path, jobs=2, cluster="pbs")
    with pytest.raises(LaunchError, match="no dvc.yaml"):
        launch(tmp_path, jobs=2, cluster="local")


def test_the_graph_of_another_repository_is_addressed_from_its_root(tmp_path):
    # as `dvc status` prints the stages in that repository's root, whatever this process's working
    # directory is (the tests run in this repository's root, not in tmp_path)
    import subprocess
    import sys

    (tmp_path / "sub").mkdir()
    (tmp_path / "dvc.yaml").write_text("stages:\n  make:\n    cmd: echo a > a\n    outs: [a]\n")
    (tmp_path / "sub" / "dvc.yaml").write_text(
        "stages:\n  use:\n    wdir: ..\n    cmd: cat a > b\n    deps: [a]\n    outs: [b]\n")
    subprocess.run([sys.executable, "-m", "dvc", "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    assert stage_graph(tmp_path) == {"make": [], "sub/dvc.yaml:use": ["make"]}
