"""Open a built HTML page in headless Chromium with the network off and read what it shows.

``probe(page)`` loads a copy of the page (in the same folder, so its relative ``_static/`` links
resolve) with a script appended that waits for MathJax to finish, then records the page height,
the text of the markdown cells, how many formulas were typeset and how many images show.
Chromium runs with every host name unresolvable and a dead proxy, so nothing can come from the
web. ``screenshot(page, png)`` takes a picture of the whole page.
"""
from __future__ import annotations

import html as htmlmod
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

OFFLINE_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--allow-file-access-from-files", "--host-resolver-rules=MAP * ~NOTFOUND",
                 "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--hide-scrollbars"]

PROBE = """
<script>
(function () {
  var t0 = Date.now();
  function report() {
    var done = document.body.getAttribute("data-mathjax") === "done";
    if (!done && Date.now() - t0 < 60000) { setTimeout(report, 200); return; }
    var md = Array.prototype.map.call(document.querySelectorAll(".jp-MarkdownCell"),
                                      function (c) { return c.innerText; });
    var imgs = Array.prototype.filter.call(document.querySelectorAll("img"),
                                           function (i) { return i.complete && i.naturalWidth > 0; });
    var r = {mathjax: done, height: document.documentElement.scrollHeight,
             width: document.documentElement.scrollWidth, markdown: md,
             formulas: document.querySelectorAll(".MathJax, .MathJax_Display").length,
             math_errors: (document.body.innerText.match(/Math Processing Error/g) || []).length
                          + document.querySelectorAll(".MathJax .merror, .MathJax merror").length,
             images: imgs.length, widgets: document.querySelectorAll(".sewnb-widget").length,
             widget_images: document.querySelectorAll(".sewnb-widget img").length};
    var pre = document.createElement("pre");
    pre.id = "sewnb-probe";
    var tag = "SEWNB-" + "PROBE";
    pre.textContent = tag + JSON.stringify(r) + tag;
    document.body.appendChild(pre);
  }
  window.addEventListener("load", function () { setTimeout(report, 100); });
})();
</script>
"""


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _run(args, timeout):
    env = {**os.environ, "HOME": os.environ.get("HOME", "/tmp")}
    return subprocess.run([chromium(), *OFFLINE_FLAGS, *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def probe(page: Path, timeout: float = 120) -> dict:
    """What ``page`` shows once MathJax is done (see the module docstring)."""
    page = Path(page).resolve()
    copy = page.with_name(f".probe-{page.name}")
    text = page.read_text(encoding="utf-8")
    copy.write_text(text.replace("</body>", PROBE + "</body>") if "</body>" in text else text + PROBE,
                    encoding="utf-8")
    try:
        res = _run(["--virtual-time-budget=60000", "--window-size=1280,1000", "--dump-dom", copy.as_uri()],
                   timeout)
    finally:
        copy.unlink(missing_ok=True)
    m = re.search(r"SEWNB-PROBE(.*?)SEWNB-PROBE", res.stdout, re.S)
    if not m:
        raise RuntimeError(f"the probe did not report (chromium rc={res.returncode}): {res.stderr[-500:]}")
    return json.loads(htmlmod.unescape(m.group(1)))


def screenshot(page: Path, png: Path, height: int, width: int = 1280, timeout: float = 120) -> Path:
    """A picture of the first ``height`` pixels of ``page`` (the whole page for its full height)."""
    png = Path(png).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    _run(["--virtual-time-budget=60000", f"--window-size={width},{height}", f"--screenshot={png}",
          Path(page).resolve().as_uri()], timeout)
    return png


def web_references(page: Path) -> list[str]:
    """Tags of scripts, styles, images and frames that the page would load from the web, and CSS
    ``url(...)`` or ``@import`` of a web address."""
    text = Path(page).read_text(encoding="utf-8")
    tags = [t for t in re.findall(r"<(?:script|link|img|iframe)\b[^>]*>", text, re.I)
            if re.search(r"\b(?:src|href)\s*=\s*[\"']?(?:https?:)?//", t, re.I)]
    css = re.findall(r"(?:url\(|@import\s+)[\"']?https?://[^\"') ]+", text, re.I)
    return tags + css
