#!/usr/bin/env bash
# Install the Debian packages MiniWorld needs to render headless (Mesa EGL), if they are missing;
# with --browser also the headless Chromium that the plots-page test drives through Playwright.
set -euo pipefail
pkgs=(libegl1 libegl-mesa0 libgl1-mesa-dri libglu1-mesa)
if [ "${1:-}" = "--browser" ]; then pkgs+=(chromium-headless-shell); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing ${missing[*]} (headless OpenGL for MiniWorld; headless Chromium for the plots test)"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "error: need root (or sudo) to apt-get install ${missing[*]}" >&2; exit 1; fi
fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
