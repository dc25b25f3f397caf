"""`make exp-show` keeps the headline columns of `dvc exp show` and drops every run's training log."""

import json
import re

import yaml

from pipeline.config import ROOT


def _keep() -> re.Pattern:
    line = next(line for line in (ROOT / "Makefile").read_text().splitlines() if line.startswith("EXP_KEEP"))
    return re.compile(line.split(":=", 1)[1].strip().replace("$$", "$").replace("\\\\", "\\"))


def _flat(node, key=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _flat(v, f"{key}.{k}" if key else k)
    else:
        yield key


def test_exp_show_keeps_the_headline_metrics_and_params_only():
    keep = _keep()
    report = json.loads((ROOT / "reports/metrics.json").read_text())
    usv = json.loads((ROOT / "reports/usv/metrics.json").read_text())
    kept = [k for k in [*_flat(report), *_flat(usv)] if keep.match(k)]
    assert {f"table1_average_steps.{s}" for s in report["table1_average_steps"]} <= set(kept)
    assert "claims_reproduced" in kept and "gaussian_radar_IL.success" in kept and "categorical_radar_BC.success" in kept
    assert not [k for k in kept if k.endswith(("ci_low", "ci_high"))]
    params = [k for k in _flat(yaml.safe_load((ROOT / "params.yaml").read_text())) if keep.match(k)]
    assert set(params) == {"train.seeds", "train.frames_per_unit", "train.samples_per_unit", "train.drl.lr",
                           "train.bc.lr", "splits.num_train_targets", "usv.seeds"}
    # a training run's own metrics (dvclive, phases, quality) are not headline columns
    run = json.loads(next((ROOT / "models/nav").glob("*/seed0/dvclive/metrics.json")).read_text())
    assert not [k for k in _flat(run) if keep.match(k)]
