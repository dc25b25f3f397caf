"""Where the stages read and write: each stage's code finds its files here, dvc.yaml spells the
same paths for DVC, and ``tests/foundation/test_dvc_deps.py`` checks that the two agree."""

from __future__ import annotations

from pathlib import Path

# -- the navigation study ----------------------------------------------------------------------
PARAMS_CHECKED = Path("data/params_checked")  # check_params -> every stage
SCENES = Path("data/scenes")                  # scenes@<scene>: <scene>.h5
SCENE_BUILDS = Path("data/scene_builds")      # scenes@<scene>: <scene>.json, the build's wall time (kept out of the dump, so an identical rebuild keeps its bytes)
SPLITS = Path("data/splits")                  # splits@<scene>-<seed>: seed<seed>/<scene>.json (split k for seed k)
EXPERTS = Path("data/experts")                # experts@<scene>: <scene>.h5 and its report <scene>.json
DATASETS = Path("data/datasets")              # datasets@<scene>-<seed>: seed<seed>/<scene>.npz and its summary <scene>.json
MODELS = Path("models/nav")                    # train@<schedule>-<seed>: <schedule>/seed<seed>/
# train_prefix@<schedule>-<seed>: models/nav/.end/seed<seed>/<schedule>.pt -> train (end_state_file)
EVALUATIONS = Path("evaluations")             # evaluate@..., evaluate_reference@...: <schedule>/seed<seed>/
GENERALISATION = EVALUATIONS / "generalisation"  # generalise@<seed>: seed<seed>/
SCENE_LOOKS = Path("reports/scenes")          # scene_look@<scene>: <scene>/
NAV_REPORTS = Path("reports")                 # report


def scene_file(name: str, root: str | Path = ".") -> Path:
    return Path(root) / SCENES / f"{name}.h5"


def scene_build_file(name: str, root: str | Path = ".") -> Path:
    return Path(root) / SCENE_BUILDS / f"{name}.json"


def split_dir(seed: int, root: str | Path = ".") -> Path:
    """The splits of one seed, one file per scene: seed k of every schedule trains and is
    evaluated on split k (paired splits), so its intervals include the draw of targets."""
    return Path(root) / SPLITS / f"seed{seed}"


def split_file(name: str, seed: int, root: str | Path = ".") -> Path:
    return split_dir(seed, root) / f"{name}.json"


def expert_file(name: str, root: str | Path = ".", suffix: str = ".h5") -> Path:
    """The expert table (``.h5``) or its validation report (``suffix=".json"``)."""
    return Path(root) / EXPERTS / f"{name}{suffix}"


def dataset_file(name: str, seed: int, root: str | Path = ".", suffix: str = ".npz") -> Path:
    """The BC dataset of one seed's split (``.npz``) or its summary (``suffix=".json"``)."""
    return Path(root) / DATASETS / f"seed{seed}" / f"{name}{suffix}"


def model_dir(schedule: str, seed: int, root: str | Path = ".") -> Path:
    """One trained model's folder: model.pt, phases.json, quality.json, curves.png, dvclive/."""
    return Path(root) / MODELS / schedule / f"seed{seed}"


def resume_file(schedule: str, seed: int, root: str | Path = ".") -> Path:
    """A training run's resume checkpoint (outside every DVC output, so a rerun keeps it)."""
    return Path(root) / MODELS / ".resume" / schedule / f"seed{seed}.pt"


def end_state_dir(seed: int, root: str | Path = ".") -> Path:
    """The end states of one seed's prefix schedules (``train.prefixes``), which its train stages
    continue from."""
    return Path(root) / MODELS / ".end" / f"seed{seed}"


def end_state_file(schedule: str, seed: int, root: str | Path = ".") -> Path:
    """The end state of one prefix schedule's run (``pipeline.nav.train.write_end_state``)."""
    return end_state_dir(seed, root) / f"{schedule}.pt"


def evaluation_dir(schedule: str, seed: int, root: str | Path = ".") -> Path:
    """One evaluation's folder: episodes.csv, summary.json."""
    return Path(root) / EVALUATIONS / schedule / f"seed{seed}"


def generalisation_dir(seed: int, root: str | Path = ".") -> Path:
    return Path(root) / GENERALISATION / f"seed{seed}"


# -- the USV study ------------------------------------------------------------------------------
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
