"""The fan-out launcher's planning, on hand-made stage graphs (the run itself is an e2e test)."""

import pytest

from pipeline.launch import LaunchError, downstream_closure, launch, needed_for, resolve_targets, waves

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


def test_a_cycle_and_bad_options_are_one_line_errors(tmp_path):
    with pytest.raises(LaunchError, match="cycle"):
        waves({"a": ["b"], "b": ["a"]}, ["a", "b"])
    with pytest.raises(LaunchError, match="--jobs: 0"):
        launch(tmp_path, jobs=0, cluster="local")
    with pytest.raises(LaunchError, match="--cluster: 'pbs'; valid: local, slurm, debug"):
        launch(tmp_path, jobs=2, cluster="pbs")
    with pytest.raises(LaunchError, match="no dvc.yaml"):
        launch(tmp_path, jobs=2, cluster="local")
