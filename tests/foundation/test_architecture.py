"""The layers stay visible: library code below never imports a stage shell, stage shells never
import each other, and every registered algorithm reaches the figures and tables."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PIPELINE = ROOT / "pipeline"


def _imported_modules(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def _library_files() -> list[Path]:
    return [p for p in sorted(PIPELINE.rglob("*.py")) if "stages" not in p.relative_to(PIPELINE).parts]


def test_library_never_imports_a_stage():
    bad = {str(p.relative_to(ROOT)): sorted(m for m in _imported_modules(p) if m.startswith("pipeline.stages"))
           for p in _library_files()}
    assert not {k: v for k, v in bad.items() if v}, bad


def test_no_stage_imports_another_stage():
    bad = {}
    for p in sorted((PIPELINE / "stages").glob("*.py")):
        others = sorted(m for m in _imported_modules(p) if m.startswith("pipeline.stages") and m != "pipeline.stages")
        if others:
            bad[p.name] = others
    assert not bad, bad


def test_the_scanner_sees_a_stage_import(tmp_path):
    """The check above would catch the pattern it forbids (function-level imports included)."""
    f = tmp_path / "x.py"
    f.write_text("def f():\n    from pipeline.stages.usv_train import run\n")
    assert "pipeline.stages.usv_train" in _imported_modules(f)


def test_every_nav_algorithm_is_drawn_with_its_label(tmp_path):
    from pipeline.nav.algorithms.registry import ALGORITHMS
    from pipeline.nav.curves import plot_curves

    history = [{"frames": f, "algorithm": name, "loss": 1.0 / (f + 1)} for name in ALGORITHMS for f in (0, 1)]
    labels = plot_curves(tmp_path / "c.png", history, [{"end_frames": 1}], "t")
    assert labels == [a.label for a in ALGORITHMS.values()] and (tmp_path / "c.png").stat().st_size > 1000


@pytest.mark.parametrize("name", ["gail", "trpo", "bc"])
def test_every_usv_method_has_a_report_label(name):
    from pipeline.usv.algorithms.registry import METHODS
    from pipeline.usv.report import LABEL

    assert set(LABEL) == set(METHODS) and LABEL[name] == {"gail": "IL", "trpo": "RL", "bc": "BC"}[name]


def test_schedules_name_only_registered_algorithms():
    import yaml

    from pipeline.nav.algorithms.registry import canonical

    for f in sorted((ROOT / "conf/schedule").glob("*.yaml")):
        for ph in yaml.safe_load(f.read_text())["phases"]:
            assert canonical(ph["algorithm"]) is not None, (f.name, ph)
