#!/usr/bin/env bash
# `make plots`: render every DVC plot (training curves, figures) to dvc_plots/index.html, with the
# Vega scripts served from dvc_plots/vendor/ instead of a CDN, so the page works offline.
set -euo pipefail
cd "$(dirname "$0")/.."
cache=.cache/vega
if [ ! -f "$cache/vega-embed.min.js" ]; then
  command -v npm >/dev/null || { echo "error: npm is needed once to fetch vega, vega-lite and vega-embed" >&2; exit 1; }
  tmp=$(mktemp -d)
  (cd "$tmp" && npm pack --silent vega@5.20.2 vega-lite@5.2.0 vega-embed@6.18.2 >/dev/null)
  mkdir -p "$cache"
  for pkg in vega-5.20.2 vega-lite-5.2.0 vega-embed-6.18.2; do
    tar xzf "$tmp/$pkg.tgz" -C "$tmp" && cp "$tmp/package/build/${pkg%-*}.min.js" "$cache/" && rm -rf "$tmp/package"
  done
  rm -rf "$tmp"
fi
"${DVC:-dvc}" plots show -o dvc_plots --html-template scripts/dvc_plots_template.html
mkdir -p dvc_plots/vendor && cp "$cache"/*.min.js dvc_plots/vendor/
echo "open dvc_plots/index.html"
