"""Every stage's code is a dependency of that stage: the pipeline modules its command imports,
transitively (module-level and function-level imports alike), are listed in its dvc.yaml deps,
so editing any of them reruns the stage (a file or a folder above it counts)."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from pipeline.common.imports import import_closure
from pipeline.lockfile import PIPELINES

ROOT = Path(__file__).resolve().parents[2]


def _stages() -> dict:
    """Every stage definition of every dvc.yaml, by name (names are unique across the files)."""
    out: dict = {}
    for path in PIPELINES:
        stages = yaml.safe_load((ROOT / path).read_text())["stages"]
        assert not set(stages) & set(out), f"{path}: stage names also defined elsewhere: {set(stages) & set(out)}"
        out.update(stages)
    return out


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


def test_every_stage_depends_on_its_import_closure():
    stages = _stages()
    missing = {}
    for name, st in stages.items():
        body = st.get("do", st)
        cmd = body["cmd"]
        mod = re.search(r"python -m (pipeline\.stages\.\w+)", cmd).group(1)
        deps = [str(d) for d in body.get("deps", [])]
        lacking = sorted(f for f in import_closure(mod) if not _covered(f, deps) and "${" not in f)
        if lacking:
            missing[name] = lacking
    assert not missing, "stages whose deps miss code they import: " + "; ".join(
        f"{k}: {', '.join(v)}" for k, v in missing.items())


def test_closure_follows_function_level_imports():
    closure = import_closure("pipeline.stages.train")
    assert "pipeline/stages/train.py" in closure and "pipeline/nav/quality.py" in closure
    assert "pipeline/scenes/experts.py" in closure  # imported inside a function


def test_no_stage_depends_on_code_it_does_not_import():
    """The other direction: a listed module the stage never imports reruns it for nothing (an edit
    of the A2C trainer would rerun every evaluation)."""
    stages = _stages()
    extra = {}
    for name, st in stages.items():
        body = st.get("do", st)
        mod = re.search(r"python -m (pipeline\.stages\.\w+)", body["cmd"]).group(1)
        closure = import_closure(mod)
        listed = [str(d) for d in body.get("deps", []) if str(d).startswith("pipeline/") and str(d).endswith(".py")]
        # a code folder stands for every source file in it
        listed += [p.relative_to(ROOT).as_posix() for d in body.get("deps", []) if str(d).startswith("pipeline/")
                   and (ROOT / str(d)).is_dir() for p in sorted((ROOT / str(d)).rglob("*.py"))]
        unused = sorted(d for d in listed if d not in closure and not d.endswith("__init__.py"))
        if unused:
            extra[name] = unused
    assert not extra, "stages whose deps list code they do not import: " + "; ".join(
        f"{k}: {', '.join(v)}" for k, v in extra.items())


def test_the_layout_module_names_the_paths_dvc_yaml_names():
    """pipeline/common/layout.py is where the stages' code finds its files; dvc.yaml spells the
    same paths for DVC. Each constant and each path function (given dvc.yaml's template
    variables) must appear in dvc.yaml, or a stage would write where DVC does not look."""
    from pathlib import Path

    from pipeline.common import layout as L

    text = "".join((ROOT / path).read_text() for path in PIPELINES)
    paths = [v for k, v in vars(L).items() if k.isupper() and isinstance(v, Path)]
    paths += [L.scene_file("${item}"), L.split_file("${item.scene}", "${item.seed}"), L.split_dir("${item.seed}"),
              L.split_dir("${item}"), L.expert_file("${item}"), L.dataset_file("${item.scene}", "${item.seed}"),
              L.expert_file("${item}", suffix=".json"), L.dataset_file("${item.scene}", "${item.seed}", suffix=".json"),
              L.model_dir("${item.schedule}", "${item.seed}"), L.end_state_dir("${item.seed}"),
              L.end_state_file("${item.schedule}", "${item.seed}"), L.evaluation_dir("${item.schedule}", "${item.seed}"),
              L.evaluation_dir("${item.policy}", "${item.seed}"), L.generalisation_dir("${item}"),
              L.usv_model_dir(L.USV_MODELS, "${item.setup}", "${item.method}", "${item.seed}")]
    missing = [str(p) for p in paths if str(p) not in text]
    assert not missing, missing


def test_only_the_check_and_the_reports_go_without_a_run_cache_entry():
    # DVC saves no run-cache entry for a stage with an uncached out that is neither a metric nor a
    # plot (dvc/stage Stage.run), so such a stage runs again wherever its outputs are not in the
    # workspace: in each launcher worktree, and after a return to earlier params. The scenes stage
    # was one (its build-time file), and so re-rendered every scene in every worktree.
    from dvc.repo import Repo

    with Repo(str(ROOT)) as r:
        found = {s.addressing.split("@")[0] for s in r.index.stages
                 if any(not o.use_cache and not (o.is_metric or o.is_plot) for o in s.outs)}
    assert found == {"check_params", "report", "usv_report", "unseen_scene_report"}, sorted(found)
