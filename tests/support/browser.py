"""A page opened in a real headless browser (Debian's chromium; .ci/run installs it): what the
page drew, read from the rendered page, and its screenshot.

The page is copied with two scripts of the test's own: one at the top of <head> that keeps
every script error, one at the end of <body> that waits for the page's charts
(`window.chartsDrawn`), reads what plotly.js drew (the traces it was given, the lines in
the SVG, the hover label of one point, the pixels per unit of each axis, the page's height)
and writes it as JSON into a <pre id="probe">, which `--dump-dom` prints once the page has
loaded."""
import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ARTIFACTS = Path(os.environ.get("AUH_TEST_ARTIFACTS",
                                Path(__file__).resolve().parents[1] / "artifacts"))
# no network, no first-run or background work: without these, headless chromium stalls here
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=20000")
WIDTH = 1000   # px: the window's width, for the probe's layout and the screenshot

CATCH_ERRORS = """<script>
window.pageErrors = [];
window.addEventListener("error", event => window.pageErrors.push(String(event.message)));
window.addEventListener("unhandledrejection",
                        event => window.pageErrors.push(String(event.reason)));
</script>"""

PROBE = """<script>
function probeWrite(found) {
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify(found);
  document.body.appendChild(pre);
}
function probeChart(gd) {
  const full = gd._fullLayout;
  if (full.hovermode === "x unified") Plotly.Fx.hover(gd, {xval: gd.data[0].x[1]});
  else Plotly.Fx.hover(gd, [{curveNumber: gd.data.length - 1, pointNumber: 1}]);
  const hover = gd.querySelector(".hoverlayer").textContent;
  Plotly.Fx.unhover(gd);
  return {traces: gd.data.map(t => ({name: t.name, x: t.x, y: t.y})),
          lines: [...gd.querySelectorAll(".scatterlayer .trace path.js-line")]
                   .filter(path => (path.getAttribute("d") || "").length > 10).length,
          legend: gd.querySelectorAll(".legend .traces").length,
          hover: hover, pixels_per_unit: [full.xaxis._m, -full.yaxis._m]};
}
(window.chartsDrawn || Promise.reject("the page set no window.chartsDrawn")).then(() => {
  const charts = {};
  for (const gd of document.querySelectorAll(".js-plotly-plot")) charts[gd.id] = probeChart(gd);
  probeWrite({errors: window.pageErrors, charts: charts,
              height: document.documentElement.scrollHeight});
}, reason => probeWrite({errors: window.pageErrors.concat([String(reason)]), charts: {}}));
</script>"""


def chromium() -> str:
    """The browser's command; skips the test when it is not installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return name
    pytest.skip("no chromium on PATH (Debian: apt-get install chromium; .ci/run installs it)")


def _run(page: Path, profile: Path, *options: str) -> subprocess.CompletedProcess:
    run = subprocess.run([chromium(), *FLAGS, f"--user-data-dir={profile}", *options,
                          page.resolve().as_uri()], capture_output=True, text=True,
                         timeout=180)
    assert run.returncode == 0, run.stderr[-3000:]
    return run


def drawn(page: Path, scratch: Path) -> dict:
    """What the page drew in the browser: {"errors": [...], "charts": {id: probeChart}}."""
    text = page.read_text()
    probed = scratch / f"probed_{page.name}"
    probed.write_text(text.replace("<head>", "<head>" + CATCH_ERRORS, 1)
                      .replace("</body>", PROBE + "</body>", 1))
    dom = _run(probed, scratch / "profile-dom", f"--window-size={WIDTH},1000",
               "--dump-dom").stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert found, "the probe wrote nothing: " + dom[-2000:]
    return json.loads(html.unescape(found.group(1)))


def screenshot(page: Path, scratch: Path, height: int) -> Path:
    """A PNG of the page, WIDTH px wide and `height` px high (the probe's "height": all of
    it), kept in ARTIFACTS."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    target = ARTIFACTS / f"{page.stem}.png"
    _run(page, scratch / "profile-shot", f"--window-size={WIDTH},{height}",
         f"--screenshot={target}")
    assert target.stat().st_size > 20_000, target
    print(f"screenshot: {target}")
    return target
