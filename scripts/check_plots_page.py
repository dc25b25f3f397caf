"""Open a DVC plots page (``dvc plots show`` / ``make plots``) in headless Chromium and check that
every chart drew something.

    python scripts/check_plots_page.py dvc_plots/index.html [--screenshot page.png]

Prints one JSON object: the charts found, those that drew a non-blank canvas or svg, the blank
ones, images that did not load, page errors and failed requests. Exits 1 unless every chart drew,
there were no page errors and no request failed.

The browser is Debian's ``chromium-headless-shell`` (or ``chromium``), driven by Playwright with an
explicit executable path: Playwright's own browser download is not used.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser")

# Per chart (a div of DVC's page that vegaEmbed fills; image plots are divs holding an img): does it hold a canvas with more than a
# handful of non-background pixels, or an svg with drawn marks? Images: did they load?
_PROBE = """
() => {
  const charts = [];
  for (const div of document.querySelectorAll('body > div[id]')) {
    if (div.querySelector('img')) continue;  // an image plot, checked below
    let drawn = false, how = 'nothing';
    const canvas = div.querySelector('canvas');
    if (canvas && canvas.width > 0 && canvas.height > 0) {
      const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
      let ink = 0;
      for (let i = 0; i < data.length; i += 4) {
        const a = data[i + 3], white = data[i] > 245 && data[i + 1] > 245 && data[i + 2] > 245;
        if (a > 0 && !white) ink++;
      }
      drawn = ink > 200; how = `canvas ${canvas.width}x${canvas.height}, ${ink} inked pixels`;
    }
    const svg = div.querySelector('svg');
    if (!drawn && svg) {
      const marks = svg.querySelectorAll('path[d]:not([d=""]), rect, circle, line').length;
      drawn = marks > 5; how = `svg, ${marks} marks`;
    }
    charts.push({id: div.id, drawn, how});
  }
  const images = [...document.querySelectorAll('img')].map(img => ({src: img.getAttribute('src'),
    loaded: img.complete && img.naturalWidth > 0}));
  return {charts, images};
}
"""


def find_browser(explicit: str | None = None) -> str:
    """The path of a Debian Chromium binary, or a one-line error naming what to install."""
    if explicit:
        if not Path(explicit).exists():
            raise SystemExit(f"--browser: {explicit} does not exist")
        return explicit
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("no headless Chromium found (looked for " + ", ".join(BROWSERS) +
                     "); install Debian's chromium-headless-shell: make browser-deps")


def check(page_path: Path, browser: str, screenshot: Path | None = None, timeout_ms: int = 30000) -> dict:
    from playwright.sync_api import sync_playwright

    if not page_path.is_file():
        raise SystemExit(f"{page_path}: no such page; run `make plots` (or `dvc plots show`) first")
    errors: list[str] = []
    failed: list[str] = []
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=browser, args=["--no-sandbox", "--allow-file-access-from-files"])
        try:
            page = chromium.new_page(viewport={"width": 1400, "height": 1000})
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("requestfailed", lambda r: failed.append(r.url))
            page.goto(page_path.resolve().as_uri(), wait_until="load", timeout=timeout_ms)
            # vegaEmbed renders asynchronously: wait until every chart div holds a canvas or svg
            page.wait_for_function(
                "() => [...document.querySelectorAll('body > div[id]')].filter(d => !d.querySelector('img'))"
                ".every(d => d.querySelector('canvas, svg'))", timeout=timeout_ms)
            page.wait_for_timeout(500)
            found = page.evaluate(_PROBE)
            if screenshot is not None:
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            chromium.close()
    charts = found["charts"]
    return {
        "page": str(page_path),
        "browser": browser,
        "charts": len(charts),
        "drawn": sum(c["drawn"] for c in charts),
        "blank": [c for c in charts if not c["drawn"]],
        "images": len(found["images"]),
        "images_not_loaded": [i["src"] for i in found["images"] if not i["loaded"]],
        "page_errors": errors,
        "failed_requests": failed,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("page", type=Path, nargs="?", default=Path("dvc_plots/index.html"))
    ap.add_argument("--browser", help="Chromium executable (default: the first of " + ", ".join(BROWSERS) + " on PATH)")
    ap.add_argument("--screenshot", type=Path)
    args = ap.parse_args(argv)
    result = check(args.page, find_browser(args.browser), args.screenshot)
    print(json.dumps(result, indent=1))
    ok = (result["charts"] > 0 and not result["blank"] and not result["images_not_loaded"]
          and not result["page_errors"] and not result["failed_requests"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
