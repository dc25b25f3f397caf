#!/usr/bin/env bash
# `make plots`: render every DVC plot (training curves, figures) to dvc_plots/index.html. The page
# loads Vega from .cache/vega/ (scripts/vega.sh fetches it once from the npm registry), not from a
# CDN, so it works offline. Plain `dvc plots show` / `dvc plots diff` use the same template
# (.dvc/config) and write to the same dvc_plots/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/vega.sh
"${DVC:-dvc}" plots show "$@"
echo "open dvc_plots/index.html"
