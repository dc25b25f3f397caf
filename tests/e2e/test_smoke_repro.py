"""The whole pipeline on the smoke profile: `dvc repro` in a temporary copy of the repo.

Checks the outputs hold numbers (not just that the command exited 0), and that a second
`dvc repro` has nothing to do.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from pipeline.config import ROOT, write_params

pytestmark = pytest.mark.slow


def _copy_repo(dst: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for rel in files:
        src = ROOT / rel
        if not src.is_file() or rel.startswith(("data/scenes", "data/experts", "data/splits", "models/", "reports/")):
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


@pytest.fixture(scope="module")
def smoke_repo(tmp_path_factory):
    repo = tmp_path_factory.mktemp("repo")
    _copy_repo(repo)
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True)
    write_params(repo / "params.yaml", ["profile=smoke"])
    out = _dvc(repo, "repro")
    return repo, out


def test_scenes_and_experts_hold_numbers(smoke_repo):
    repo, _ = smoke_repo
    from pipeline.params import load_params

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
        split = json.loads((repo / "data/splits" / f"{name}.json").read_text())
        assert len(split["eval_targets"]) == params["splits"]["num_eval_targets"]
        assert list((repo / "reports/scenes" / name).glob("*.png"))


def test_second_repro_does_nothing(smoke_repo):
    repo, _ = smoke_repo
    out = _dvc(repo, "status")
    assert "changed" not in out, out
    out = _dvc(repo, "repro")
    assert "Running stage" not in out, out
