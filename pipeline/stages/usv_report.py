"""Stage ``usv_report``: table, metrics and example-path figure from the evaluation record only.

Writes ``<out_dir>/table.md``, ``table.csv``, ``ablations.md`` (from ``data/usv/ablations/``),
``metrics.json``, ``paths.png`` and ``curves.png`` (learning curves). Reads
``usv.report`` and, for the notes on how the numbers were made, ``usv.env``, ``usv.expert``,
``usv.train``, ``usv.gail`` and ``usv.reward``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from pipeline.common import layout
from pipeline.common.cli import cli
from pipeline.common.io import atomic_path, write_json, write_text
from pipeline.common.params import get, load_params
from pipeline.usv import report


def read_ablations(usv: dict[str, Any] | None, ablations_dir: str | Path = layout.USV_ABLATIONS) -> list[dict]:
    """The ablation records of the variants ``usv.ablations.variants`` names, in that order."""
    names = list(((usv or {}).get("ablations") or {}).get("variants") or {})
    out = []
    for name in names:
        path = Path(ablations_dir) / f"{name}.json"
        if not path.exists():
            raise FileNotFoundError(f"{path}: missing; run `dvc repro usv_ablation@{name}`")
        out.append(json.loads(path.read_text()))
    return out


def run(evaluation: dict[str, Any], report_params: dict[str, Any], out_dir: str | Path = layout.USV_REPORTS,
        usv: dict[str, Any] | None = None, ablations: list[dict] | None = None) -> list[dict]:
    level = float(report_params["ci_level"])
    if not 0.0 < level < 1.0:
        raise ValueError(f"usv.report.ci_level: {level}; expected a level in (0, 1), e.g. 0.95")
    rows = report.summarise(evaluation, level)
    out_dir = Path(out_dir)
    write_text(out_dir / "table.md", report.table_markdown(rows, evaluation, level, usv))
    write_text(out_dir / "table.csv", report.table_csv(rows))
    write_text(out_dir / "ablations.md", report.ablations_markdown(report.ablation_rows(ablations or [], evaluation)))
    write_json(out_dir / "metrics.json", report.metrics(rows, evaluation))
    with atomic_path(out_dir / "paths.png") as tmp:
        report.plot_paths(evaluation, tmp)
    with atomic_path(out_dir / "curves.png") as tmp:
        report.plot_curves(evaluation, tmp)
    return rows


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--evaluation", default=str(layout.USV_EVALUATION))
    parser.add_argument("--ablations", default=str(layout.USV_ABLATIONS))
    parser.add_argument("--out", default=str(layout.USV_REPORTS))
    args = parser.parse_args(argv)
    usv = get(load_params(args.params), "usv", source=args.params)
    evaluation = json.loads(Path(args.evaluation).read_text())
    run(evaluation, usv["report"], args.out, usv, read_ablations(usv, args.ablations))
    print((Path(args.out) / "table.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
