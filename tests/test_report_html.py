"""`suspensionlab report`: the self-contained HTML report, parsed and in a real browser.

The inputs are real: `suspensionlab evaluate` (paper protocol, K = 1, with figures) and
`compare` (passive, skyhook, pretrained; K = 1) run once per module.

The browser part drives headless Chromium over the DevTools pipe. No websocket or
Playwright needed: Chromium's ``--remote-debugging-pipe`` speaks the
DevTools protocol as NUL-terminated JSON on file descriptors 3 (to the browser) and 4
(from it). The page is loaded from a file:// URL; every console message, uncaught
exception and log entry (CSP violations, failed loads) is collected; the DOM is asked
for its tables and whether each image decoded; a screenshot is written.

Run as a script to take the documentation's screenshot:

    .venv/bin/python tests/test_report_browser.py results/report.html docs/figures/report.png

The tests skip, saying why, where no Chromium is installed (.ci/run installs Debian's
``chromium`` when it can).
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path

import pytest

from suspensionlab.cli import main
from suspensionlab.evaluation.html_report import CSP, write_report
from suspensionlab.evaluation.protocols import SEED_TABLE_II

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
PAGE_CHECK = """JSON.stringify({
  title: document.title,
  tables: Array.from(document.querySelectorAll('table')).map(t => ({
      caption: t.caption ? t.caption.textContent : '', rows: t.rows.length})),
  images: Array.from(document.images).map(i => ({
      alt: i.alt, complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,
      data: i.src.startsWith('data:image/png;base64,')})),
  missing: document.querySelectorAll('.missing').length,
  external: Array.from(document.querySelectorAll('[src],[href]')).map(
      e => e.getAttribute('src') || e.getAttribute('href')).filter(
      u => !u.startsWith('data:') && !u.startsWith('#')),
  height: document.documentElement.scrollHeight})"""


def find_browser() -> str | None:
    """Path of a Chromium-family browser, or None."""
    for name in (os.environ.get("SUSPENSIONLAB_BROWSER"), *BROWSERS):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


class Chromium:
    """A headless Chromium with one page, spoken to over --remote-debugging-pipe."""

    def __init__(self, exe: str, width: int = 1280, height: int = 900) -> None:
        self._profile = tempfile.mkdtemp(prefix="suspensionlab-chromium-")
        to_r, self._to_w = os.pipe()
        self._from_r, from_w = os.pipe()

        def child_fds() -> None:           # runs in the child before exec
            a, b = os.dup(to_r), os.dup(from_w)   # the pipe ends may sit on 3 or 4 already
            os.dup2(a, 3)                        # dup2 leaves 3 and 4 inheritable
            os.dup2(b, 4)

        args = [exe, "--headless", "--remote-debugging-pipe", "--disable-gpu",
                "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--hide-scrollbars", f"--user-data-dir={self._profile}", "about:blank"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            args.insert(1, "--no-sandbox")  # Chromium refuses to run as root otherwise
        self.proc = subprocess.Popen(args, preexec_fn=child_fds, close_fds=False,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_r)
        os.close(from_w)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"],
                                 flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=True)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=width,
                  height=height, deviceScaleFactor=1, mobile=False)

    def _read(self, timeout: float = 30.0) -> dict:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buf:
            if time.monotonic() > deadline or self.proc.poll() is not None:
                raise RuntimeError("no answer from Chromium")
            chunk = os.read(self._from_r, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method: str, session: bool = False, **params) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._to_w, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read()
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str, timeout: float = 30.0) -> dict:
        for ev in self.events:
            if ev.get("method") == method:
                self.events.remove(ev)
                return ev
        while True:
            ev = self._read(timeout)
            if ev.get("method") == method:
                return ev
            self.events.append(ev)

    def load(self, path: Path) -> dict:
        """Open a file, wait for its load event; the page's check and every problem logged."""
        self.events.clear()
        self.call("Page.navigate", session=True, url=Path(path).resolve().as_uri())
        self.wait_event("Page.loadEventFired")
        time.sleep(0.2)                     # late console messages
        res = self.call("Runtime.evaluate", session=True, expression=PAGE_CHECK,
                        returnByValue=True)
        page = json.loads(res["result"]["value"])
        page["problems"] = problems(self.events)
        return page

    def screenshot(self, path: Path, full_page: bool = True, width: int = 1280,
                   height: int = 900) -> Path:
        """A PNG of the page (the whole page, or the top `height` pixels)."""
        if full_page:
            size = self.call("Page.getLayoutMetrics", session=True)["cssContentSize"]
            height = min(int(size["height"]) + 1, 16000)
        self.call("Emulation.setDeviceMetricsOverride", session=True, width=width,
                  height=height, deviceScaleFactor=1, mobile=False)
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        Path(path).write_bytes(base64.b64decode(data))
        return Path(path)

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (RuntimeError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self._to_w, self._from_r):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self._profile, ignore_errors=True)


def problems(events: list[dict]) -> list[str]:
    """Console errors and warnings, uncaught exceptions and error/warning log entries."""
    out = []
    for ev in events:
        m, p = ev.get("method"), ev.get("params", {})
        if m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "warning", "assert"):
            out.append(f"console.{p['type']}: " + " ".join(str(a.get("value", a.get(
                "description", ""))) for a in p.get("args", [])))
        elif m == "Runtime.exceptionThrown":
            det = p.get("exceptionDetails", {})
            out.append(f"exception: {det.get('text')} "
                       f"{det.get('exception', {}).get('description', '')}")
        elif m == "Log.entryAdded" and p.get("entry", {}).get("level") in ("error", "warning"):
            e = p["entry"]
            out.append(f"log {e.get('source')}/{e.get('level')}: {e.get('text')}")
    return out


# ---- inputs and a parse of the page -----------------------------------------------------

class Page(HTMLParser):
    """Tables (caption, cell texts), images (src, alt), links and meta tags of a page."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.tables, self.images, self.refs, self.meta = [], [], [], []
        self.classes: list[str] = []
        self._cell: list[str] | None = None
        self._caption: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.classes += (a.get("class") or "").split()
        if tag == "table":
            self.tables.append({"caption": "", "cells": []})
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "caption":
            self._caption = []
        elif tag == "img":
            self.images.append(a)
        elif tag == "meta":
            self.meta.append(a)
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1]["cells"].append("".join(self._cell).strip())
            self._cell = None
        elif tag == "caption" and self._caption is not None:
            self.tables[-1]["caption"] = "".join(self._caption).strip()
            self._caption = None

    def handle_data(self, data):
        for buf in (self._cell, self._caption):
            if buf is not None:
                buf.append(data)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """(evaluation JSON, comparison JSON) written by the real commands."""
    d = tmp_path_factory.mktemp("results")
    assert main(["evaluate", "--k", "1", "--json", str(d / "evaluation_paper.json"),
                 "--figures", str(d / "figures")]) == 0
    assert main(["compare", "--k", "1", "--controllers", "passive,skyhook,pretrained",
                 "--json", str(d / "compare.json")]) == 0
    return d / "evaluation_paper.json", d / "compare.json"


@pytest.fixture(scope="module")
def report_html(results, tmp_path_factory):
    """The report of both inputs, and what the browser must find in it."""
    out = tmp_path_factory.mktemp("report") / "report.html"
    assert main(["report", *map(str, results), "--out", str(out)]) == 0
    page = Page(out.read_text(encoding="utf-8"))
    # 3 six-panel figures, the evaluation's and the comparison's trade-off figure
    return out, {"tables": len(page.tables), "images": 5}


def test_report_holds_every_table_figure_and_number(results, report_html):
    import base64 as b64

    ev = json.loads(results[0].read_text())
    cmp = json.loads(results[1].read_text())
    page = Page(report_html[0].read_text(encoding="utf-8"))
    assert {"http-equiv": "Content-Security-Policy", "content": CSP} in page.meta
    assert [r for r in page.refs if not r.startswith(("data:", "#"))] == []
    assert len(page.images) == 5
    for img in page.images:
        assert img["src"].startswith("data:image/png;base64,")
        assert b64.b64decode(img["src"].split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert sum(i["alt"].startswith("six-panel") for i in page.images) == 3
    assert sum(i["alt"] == "trade-off figure" for i in page.images) == 2
    # Table II: ours and the seed's, per scenario, as the JSON says
    t2 = next(t for t in page.tables if t["caption"].startswith("Table II"))
    row = t2["cells"].index("% velocity, overall (mean |ẋ_b|)")
    cells = t2["cells"][row + 1:row + 7]
    for j, name in enumerate(("hump", "multihump", "iso_E")):
        ours = ev["scenarios"][name]["metrics"]["mean_abs_v_b"]["change_pct"]
        assert cells[2 * j] == f"{ours:+.2f}"
        assert cells[2 * j + 1] == f"{SEED_TABLE_II[name]['mean_abs_v_b']:+.2f}"
    # one comparison table per scenario: every controller and the seed's row
    comp = [t for t in page.tables if "steps of" in t["caption"] and "controller" in t["cells"]]
    assert len(comp) == 3
    for t in comp:
        for name in ("passive", "skyhook", "pretrained", "seed's Table II (DDPG)"):
            assert name in t["cells"]
    sky = cmp["scenarios"]["iso_E"]["rows"]["skyhook"]["change_pct"]["mean_abs_a_b"]
    iso = next(t for t in comp if t["caption"].startswith("ISO"))
    assert f"{sky:+.2f}" in iso["cells"]
    # parameters, definitions, provenance
    params = next(t for t in page.tables if t["cells"][:4] == ["field", "value", "unit",
                                                                 "meaning"])
    assert params["cells"][4:7] == ["m_b", "450", "kg"]
    text = report_html[0].read_text(encoding="utf-8")
    for needle in ("Comfort scale", "SHA-256", "suspensionlab train --preset fast --seed 2",
                   ev["definitions"]["metrics"]["wk_rms_a_b"]["definition"][:40]):
        assert needle in text


def test_report_notes_a_missing_figure_and_renders_other_formats(tmp_path):
    ev = {"format": "suspensionlab-evaluation", "format_version": 1, "protocol": "paper",
          "controller": "x", "policy": "x", "k": 1, "params": {"m_b": 450.0},
          "scenarios": {"hump": {"label": "single hump", "metrics": {
              "mean_abs_v_b": {"controller": 1.0, "passive": 2.0, "change_pct": -50.0}},
              "seed_change_pct": {"mean_abs_v_b": -44.4}, "figure": "nowhere/hump.png"}}}
    other = {"format": "suspensionlab-robustness", "conditions": {
        "delay_20ms": {"mean_abs_v_b": 0.061, "worst": False},
        "noise_3pct": {"mean_abs_v_b": 0.072, "worst": True}}, "note": "a test"}
    (tmp_path / "ev.json").write_text(json.dumps(ev))
    (tmp_path / "rob.json").write_text(json.dumps(other))
    out = write_report([tmp_path / "ev.json", tmp_path / "rob.json"], tmp_path / "r.html")
    page = Page(out.read_text(encoding="utf-8"))
    assert "missing" in page.classes and page.images == []
    assert "nowhere/hump.png" in out.read_text(encoding="utf-8")
    t2 = next(t for t in page.tables if t["caption"].startswith("Table II"))
    assert "-50.00" in t2["cells"] and "-44.40" in t2["cells"]
    rob = next(t for t in page.tables if "delay_20ms" in t["cells"])
    assert rob["cells"][:3] == ["", "mean_abs_v_b", "worst"]
    assert rob["cells"][3:6] == ["delay_20ms", "0.061", "False"]


def test_report_cli_rejects_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "x",\n "k": }')
    assert main(["report", str(bad), "--out", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert "bad.json: not valid JSON (Expecting value at line 2 column" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["report", str(tmp_path / "none.json"), "--out", str(tmp_path / "r.html")]) == 2
    assert "not found" in capsys.readouterr().err
    (tmp_path / "list.json").write_text("[1, 2]")
    assert main(["report", str(tmp_path / "list.json"), "--out", str(tmp_path / "r.html")]) == 2
    assert "a JSON object" in capsys.readouterr().err
    good = tmp_path / "g.json"
    good.write_text('{"format": "x"}')
    assert main(["report", str(good), "--out", str(tmp_path / "r.txt")]) == 2
    assert "--out" in capsys.readouterr().err
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "r.txt").exists()


# ---- in the browser ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    exe = find_browser()
    if exe is None:
        pytest.skip("no Chromium-family browser found (looked for "
                    f"{', '.join(BROWSERS)}; .ci/run installs Debian's chromium when root)")
    b = Chromium(exe)
    yield b
    b.close()


def test_report_loads_cleanly_in_chromium(browser, report_html, tmp_path):
    path, expect = report_html
    page = browser.load(path)
    assert page["problems"] == []
    assert page["title"].startswith("suspensionlab report")
    assert page["external"] == []
    captions = [t["caption"] for t in page["tables"]]
    assert len(page["tables"]) == expect["tables"]
    assert sum(c.startswith("Table II") for c in captions) == 1
    assert all(t["rows"] >= 2 for t in page["tables"])        # a header and a body row
    assert len(page["images"]) == expect["images"]
    for img in page["images"]:
        assert img["complete"] and img["data"] and img["width"] > 100 and img["height"] > 100, img
    assert page["missing"] == 0
    shot = browser.screenshot(tmp_path / "report.png")
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 50_000
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width == 1280 and height >= page["height"] - 1


def test_the_browser_check_catches_a_broken_page(browser, tmp_path):
    # The same checks on a page that breaks every rule must fail: a network image the CSP
    # blocks (and which would not decode), a console error and an uncaught exception.
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><head><meta http-equiv='Content-Security-Policy' "
                   "content=\"default-src 'none'; img-src data:; script-src 'unsafe-inline'\">"
                   "<title>bad</title></head><body><img alt='net' "
                   "src='http://example.invalid/x.png'><script>console.error('boom');"
                   "throw new Error('bang');</script></body></html>")
    page = browser.load(bad)
    text = "\n".join(page["problems"])
    assert "boom" in text and "bang" in text and "Content Security Policy" in text
    assert page["external"] == ["http://example.invalid/x.png"]
    assert page["images"][0]["width"] == 0


if __name__ == "__main__":
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    exe = find_browser()
    if exe is None:
        sys.exit("no Chromium-family browser found")
    b = Chromium(exe)
    try:
        page = b.load(src)
        print(json.dumps({k: page[k] for k in ("title", "problems", "missing")}, indent=1))
        print(f"{len(page['tables'])} tables, {len(page['images'])} images")
        b.screenshot(out, full_page=len(sys.argv) > 3 and sys.argv[3] == "--full",
                     height=int(os.environ.get("SHOT_HEIGHT", "1500")))
        print(f"screenshot written to {out}")
    finally:
        b.close()
