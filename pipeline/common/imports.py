"""The pipeline modules a module imports, transitively, found by reading the source (module-level
and function-level imports alike), so no module has to be run to know its code.

It serves two purposes: a stage's dvc.yaml deps must list its command's closure (the tests check
it), and a training checkpoint records the digest of the training code's closure, no more, so an
edit to report code does not make a prefix's end state look foreign.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]  # the repository: the folder that holds pipeline/


def _module_file(name: str) -> Path | None:
    parts = name.split(".")
    f = ROOT.joinpath(*parts).with_suffix(".py")
    if f.exists():
        return f
    init = ROOT.joinpath(*parts) / "__init__.py"
    return init if init.exists() else None


def _imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("pipeline")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("pipeline") and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}  # `from pipeline import report`
    return out


def _only_docstring(path: Path) -> bool:
    body = ast.parse(path.read_text()).body
    return all(isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant) for n in body)


def import_closure(module: str) -> set[str]:
    """Repository-relative files of ``module`` and every pipeline module it imports, transitively
    (package ``__init__`` files without code of their own are left out)."""
    seen: set[Path] = set()
    todo = [module]
    while todo:
        f = _module_file(todo.pop())
        if f is None or f in seen:
            continue
        seen.add(f)
        todo += sorted(_imports(f))
    return {str(f.relative_to(ROOT)) for f in seen if not (f.name == "__init__.py" and _only_docstring(f))}
