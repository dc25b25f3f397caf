#!/usr/bin/env bash
# Fetch Vega, Vega-Lite and Vega-Embed once from the npm registry into .cache/vega/, where the DVC
# plots HTML template (scripts/dvc_plots_template.html) loads them from, so that `dvc plots show`
# and `dvc plots diff` pages render without a CDN. Idempotent; `make setup` runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
cache=.cache/vega
[ -f "$cache/vega-embed.min.js" ] && exit 0
if ! command -v npm >/dev/null; then
  echo "warning: npm not found; DVC plot pages will not render offline until scripts/vega.sh has run" >&2
  exit 0
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm pack --silent vega@5.20.2 vega-lite@5.2.0 vega-embed@6.18.2 >/dev/null)
mkdir -p "$cache"
for pkg in vega-5.20.2 vega-lite-5.2.0 vega-embed-6.18.2; do
  tar xzf "$tmp/$pkg.tgz" -C "$tmp" && cp "$tmp/package/build/${pkg%-*}.min.js" "$cache/" && rm -rf "$tmp/package"
done
echo "vega, vega-lite and vega-embed in $cache"
