"""Models, checkpoints and USV policies are read weights-only: a file whose pickle would run code
(a `model.pt` from a colleague's DVC remote, say) is refused in one line and runs nothing."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import torch
import yaml


class _Payload:
    """Unpickling this object would create the file ``marker`` (a stand-in for any code)."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.mknod, (self.marker,))


def _write_malicious(path, marker) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": _Payload(str(marker)), "feature_dim": 8, "hidden": 8, "scene_names": ["g"],
                "meta": {}}, path)


def test_the_payload_would_run_if_loaded_with_pickle(tmp_path):
    """The test's premise: an ordinary (non-weights-only) load of this file creates the marker."""
    marker = tmp_path / "ran"
    _write_malicious(tmp_path / "model.pt", marker)
    torch.load(tmp_path / "model.pt", weights_only=False)
    assert marker.exists()


def test_evaluate_stage_refuses_a_model_whose_pickle_runs_code(tmp_path, monkeypatch, capsys):
    from pipeline.nav.splits import make_split
    from pipeline.scenes.contract import write_scene
    from pipeline.scenes.sources.grid import make_grid_scene
    from pipeline.stages import evaluate

    scene = make_grid_scene(4, 3, seed=0, name="g")
    split = make_split(scene.graph, scene="g", seed=0, num_eval_targets=2, num_starts=3, num_train_targets=3)
    monkeypatch.chdir(tmp_path)
    write_scene(tmp_path / "data/scenes/g.h5", scene)
    (tmp_path / "data/splits/seed0").mkdir(parents=True)
    (tmp_path / "data/splits/seed0/g.json").write_text(json.dumps(split.to_dict()))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"scenes": {"names": ["g"]},
                                                          "evaluation": {"seed": 0, "max_steps": 10}}))
    marker = tmp_path / "ran"
    _write_malicious(tmp_path / "models/nav/drl1/seed0/model.pt", marker)

    assert evaluate.main(["--schedule", "drl1", "--seed", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "models/nav/drl1/seed0/model.pt: refused: it asks to run posix.mknod when loaded" in err, err
    assert not marker.exists()
    assert not (tmp_path / "evaluations").exists()


def test_a_checkpoint_whose_pickle_runs_code_is_ignored_not_run(tmp_path, capsys):
    from pipeline.nav.train import read_checkpoint

    marker = tmp_path / "ran"
    _write_malicious(tmp_path / "resume.pt", marker)
    assert read_checkpoint(tmp_path / "resume.pt") is None
    assert "refused (it asks to run posix.mknod" in capsys.readouterr().out
    assert not marker.exists()


def test_checkpoint_keeps_numpy_arrays_and_numbers_through_a_weights_only_file(tmp_path):
    from pipeline.nav.train import read_checkpoint, write_checkpoint

    rng = np.random.default_rng(3)
    state = {"config_hash": "abc", "plan": np.arange(6, dtype=np.int32).reshape(2, 3),
             "perms": [rng.permutation(5), np.array([True, False])], "numpy_generator": rng.bit_generator.state,
             "torch_generator": torch.Generator().manual_seed(1).get_state(), "pos": np.int64(4),
             "pair": (1, 2.5), "history": [{"loss": np.float32(0.5), "phase": 0}]}
    write_checkpoint(tmp_path / "ck.pt", state)
    torch.load(tmp_path / "ck.pt", weights_only=True)  # plain tensors, numbers and text only
    back = read_checkpoint(tmp_path / "ck.pt")
    assert back["plan"].dtype == np.int32 and np.array_equal(back["plan"], state["plan"])
    assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(back["perms"], state["perms"]))
    assert back["numpy_generator"] == state["numpy_generator"] and back["pos"] == 4 and back["pair"] == (1, 2.5)
    assert torch.equal(back["torch_generator"], state["torch_generator"])
    assert back["history"] == [{"loss": 0.5, "phase": 0}]
    again = np.random.default_rng(0)
    again.bit_generator.state = back["numpy_generator"]
    assert again.integers(1 << 30) == rng.integers(1 << 30)


def test_usv_policy_whose_pickle_runs_code_is_refused(tmp_path):
    from pipeline.common.errors import InputError
    from pipeline.usv.policy import load_actor

    marker = tmp_path / "ran"
    torch.save({"state_dict": _Payload(str(marker)), "meta": {}}, tmp_path / "policy.pt")
    with pytest.raises(InputError, match=r"policy.pt: refused: it asks to run posix.mknod") as e:
        load_actor(tmp_path)
    assert "\n" not in str(e.value) and not marker.exists()
