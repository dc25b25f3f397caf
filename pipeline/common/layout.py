"""Where the stages read and write, for the paths more than one stage (or the report) names.
dvc.yaml spells the same paths; ``tests/foundation/test_dvc_deps.py`` checks that they agree."""

from __future__ import annotations

from pathlib import Path

USV_DEMOS = Path("data/usv/demos")            # usv_demos -> usv_train, usv_ablation
USV_MODELS = Path("models/usv")               # usv_train -> usv_evaluate
USV_EVALUATION = Path("data/usv/evaluation.json")  # usv_evaluate -> usv_report
USV_ABLATIONS = Path("data/usv/ablations")    # usv_ablation -> usv_report
USV_REPORTS = Path("reports/usv")


def demo_path(demos_dir: str | Path, obs_kind: str) -> Path:
    """The recordings of one observation kind under ``demos_dir``."""
    return Path(demos_dir) / f"demos_{obs_kind}.npz"


def usv_model_dir(root: str | Path, setup: str, method: str, seed: int) -> Path:
    """One trained USV policy's folder (``policy.pt``, ``train_log.json``)."""
    return Path(root) / f"{setup}-{method}-{seed}"
