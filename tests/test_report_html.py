"""`suspensionlab report`: the self-contained HTML report, parsed and in a real browser.

The inputs are real, run once per module as the program runs them (``sys.argv`` the
command line, which the JSON records): on the quarter car `suspensionlab evaluate` (paper
protocol, K = 1, with figures) and `compare` (passive, skyhook, pretrained; K = 1); on the
full car `evaluate --policy modal-skyhook` and `compare` (passive, skyhook, modal-skyhook;
K = 1). The report must hold every table the console prints for each.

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
import math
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
from suspensionlab.common.provenance import command_line
from suspensionlab.evaluation.html_report import CSP, write_report
from suspensionlab.evaluation.metrics import METRIC_NAMES, METRICS
from suspensionlab.evaluation.protocols import SEED_TABLE_II
from suspensionlab.evaluation.report import (
    CORNER_COLUMNS,
    EXTRA_ROWS,
    SEED_KEY,
    TABLE_II_ROWS,
    TRUE_TIME_ROWS,
)

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
PAGE_CHECK = """JSON.stringify({
  title: document.title,
  tables: Array.from(document.querySelectorAll('table')).map(t => ({
      caption: t.caption ? t.caption.textContent : '', rows: t.rows.length})),
  images: Array.from(document.images).map(i => ({
      alt: i.alt, complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,
      data: i.src.startsWith('data:image/png;base64,')})),
  missing: document.querySelectorAll('.missing').length,
  overflow: document.documentElement.scrollWidth - document.documentElement.clientWidth,
  widest: Math.max(0, ...Array.from(document.querySelectorAll('table')).map(
      t => Math.ceil(t.getBoundingClientRect().right))),
  viewport: document.documentElement.clientWidth,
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


def run_command(argv: list[str]) -> None:
    """Run ``suspensionlab ARGV`` in this process as the program would: ``sys.argv`` is
    the command line (the JSON records it)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sys, "argv", ["/venv/bin/suspensionlab", *argv])
        assert main(argv) == 0


def table(page: Page, start: str) -> dict:
    """The one table whose caption starts with `start`."""
    found = [t for t in page.tables if t["caption"].startswith(start)]
    assert len(found) == 1, (start, [t["caption"][:60] for t in page.tables])
    return found[0]


def row(t: dict, first: str, n: int) -> list[str]:
    """The `n` cells after the cell `first` of table `t`."""
    i = t["cells"].index(first)
    return t["cells"][i + 1:i + 1 + n]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """(evaluation JSON, comparison JSON) of the quarter car, written by the real commands."""
    d = tmp_path_factory.mktemp("results")
    run_command(["evaluate", "--k", "1", "--json", str(d / "evaluation_paper.json"),
                 "--figures", str(d / "figures")])
    run_command(["compare", "--k", "1", "--controllers", "passive,skyhook,pretrained",
                 "--json", str(d / "compare.json")])
    return d / "evaluation_paper.json", d / "compare.json"


@pytest.fixture(scope="module")
def car_results(tmp_path_factory):
    """(evaluation JSON, comparison JSON) of the full car, written by the real commands."""
    d = tmp_path_factory.mktemp("car_results")
    run_command(["evaluate", "--vehicle", "full", "--controller", "modal-skyhook", "--k", "1",
                 "--json", str(d / "evaluation_full.json")])
    run_command(["compare", "--vehicle", "full", "--k", "1", "--controllers",
                 "passive,skyhook,modal-skyhook", "--json", str(d / "compare_full.json")])
    return d / "evaluation_full.json", d / "compare_full.json"


def _report(paths, out: Path):
    assert main(["report", *map(str, paths), "--out", str(out)]) == 0
    return out, {"tables": len(Page(out.read_text(encoding="utf-8")).tables)}


@pytest.fixture(scope="module")
def report_html(results, tmp_path_factory):
    """The report of both quarter-car inputs, and what the browser must find in it."""
    out, expect = _report(results, tmp_path_factory.mktemp("report") / "report.html")
    # 3 six-panel figures, the evaluation's and the comparison's trade-off figure
    return out, {**expect, "images": 5}


@pytest.fixture(scope="module")
def car_report_html(car_results, tmp_path_factory):
    """The report of both full-car inputs (no figures written: the two trade-off figures)."""
    out, expect = _report(car_results, tmp_path_factory.mktemp("car_report") / "report.html")
    return out, {**expect, "images": 2}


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
    # Table II seed-sampled: ours and the seed's, per scenario, as the JSON says; the seed's
    # accelerations beside our seed-sampled ones (like for like)
    t2 = table(page, "Table II, seed-sampled")
    for key, label in (*TABLE_II_ROWS, *EXTRA_ROWS):
        cells = row(t2, label, 6)
        for j, name in enumerate(("hump", "multihump", "iso_E")):
            ours = ev["scenarios"][name]["metrics"][key]["change_pct"]
            seed = SEED_TABLE_II[name].get(SEED_KEY.get(key, ""))
            assert cells[2 * j] == f"{ours:+.2f}"
            assert cells[2 * j + 1] == ("—" if seed is None else f"{seed:+.2f}")
    # ... and in true time: ours only
    tt = table(page, "Table II in true time")
    for key, label in TRUE_TIME_ROWS:
        assert row(tt, label, 3) == [f"{ev['scenarios'][n]['metrics'][key]['change_pct']:+.2f}"
                                     for n in ("hump", "multihump", "iso_E")]
    assert row(tt, "% acceleration, overall (mean |ẍ_b|)", 3) != row(
        t2, "% acceleration, overall (mean |ẍ_b|), seed-sampled", 6)[::2]
    # every metric by its name, with its unit; no per-corner table for a quarter car
    for n, sc in ev["scenarios"].items():
        t = table(page, f"{sc['label']} ({n}): road")
        for m, v in sc["metrics"].items():
            unit, ours, passive = row(t, f"{METRIC_NAMES[m]} {m}", 3)
            assert unit == METRICS[m][0]
            assert math.isclose(float(ours), v["controller"], rel_tol=5e-4, abs_tol=1e-12)
            assert math.isclose(float(passive), v["passive"], rel_tol=5e-4, abs_tol=1e-12)
    assert not [t for t in page.tables if "per corner" in t["caption"]]
    # per scenario the comparison in two tables: the seed's metrics with the seed's row,
    # the standard metrics (a quarter car: no seat, pitch or roll columns)
    seed_tabs = [t for t in page.tables if t["caption"].endswith("% change vs passive")]
    std_tabs = [t for t in page.tables if t["caption"].endswith("standard metrics, absolute")]
    assert len(seed_tabs) == len(std_tabs) == 3
    for t in seed_tabs:
        for name in ("passive", "skyhook", "pretrained", "seed's Table II (DDPG)"):
            assert name in t["cells"]
    for t in std_tabs:
        assert f"{METRIC_NAMES['wk_rms_a_b']} [m/s²]" in t["cells"]
        assert not any(METRIC_NAMES["we_rms_a_pitch"] in c for c in t["cells"])
    sky = cmp["scenarios"]["iso_E"]["rows"]["skyhook"]["change_pct"]["mean_abs_a_b"]
    iso = next(t for t in seed_tabs if t["caption"].startswith("ISO"))
    assert f"{sky:+.2f}" in iso["cells"]
    seed_row = row(iso, "seed's Table II (DDPG)", 7)[1:]    # after "paper"
    assert seed_row[2:4] == ["—", "—"]                     # true time: the seed has none
    assert seed_row[4] == f"{SEED_TABLE_II['iso_E']['mean_abs_a_b']:+.2f}"
    # parameters (nonlinear one field a line, never a Python dict), definitions, provenance
    params = next(t for t in page.tables if t["cells"][:4] == ["field", "value", "unit",
                                                                 "meaning"])
    assert params["cells"][4:7] == ["m_b", "450", "kg"]
    nl = row(params, "nonlinear", 1)[0]
    assert "bump_stop_k = 100000 N/m" in nl and "{" not in nl and "'" not in nl
    text = report_html[0].read_text(encoding="utf-8")
    for needle in ("Comfort scale", "SHA-256", "suspensionlab train --preset fast --seed 2",
                   ev["definitions"]["metrics"]["wk_rms_a_b"]["definition"][:40]):
        assert needle in text
    # the command lines that wrote the JSON, recorded in it and shown
    for path, doc in zip(results, (ev, cmp), strict=True):
        what = "evaluate --k 1" if doc is ev else "compare --k 1"
        assert doc["command"].startswith(f"suspensionlab {what} --")
        assert str(path) in doc["command"]
    prov = [t for t in page.tables if "SHA-256" in t["cells"]]
    assert [row(t, "command", 1)[0] for t in prov] == [ev["command"], cmp["command"]]


def test_report_of_a_full_car_holds_every_car_table(car_results, car_report_html):
    ev, cmp = (json.loads(p.read_text()) for p in car_results)
    page = Page(car_report_html[0].read_text(encoding="utf-8"))
    corners = ["fl", "fr", "rl", "rr"]
    # evaluation: the seat, rotational and total-value rows, and a per-corner table
    for n, sc in ev["scenarios"].items():
        t = table(page, f"{sc['label']} ({n}): road")
        for m in ("wk_rms_a_seat", "we_rms_a_pitch", "we_rms_a_roll", "vibration_total_value"):
            assert row(t, f"{METRIC_NAMES[m]} {m}", 1) == [METRICS[m][0]]
        pc = table(page, f"{sc['label']} ({n}): per corner, {ev['controller']} and passive")
        for _, head, _, unit, _ in CORNER_COLUMNS:
            assert f"{head} [{unit}]" in pc["cells"]
        assert pc["cells"].count("fl") == 6                 # every corner metric of the JSON
        for side in ("controller", "passive"):
            name = ev["controller"] if side == "controller" else "passive"
            got = row(pc, name, 4)
            assert got == [f"{sc['corners'][c]['rms_deflection'][side] * 1000:.1f}"
                           for c in corners]
    # comparison: the car's columns (seat a_w, We pitch and roll, VTV) and per-corner tables
    std_tabs = [t for t in page.tables if t["caption"].endswith("standard metrics, absolute")]
    assert len(std_tabs) == 3
    for t in std_tabs:
        for m, unit in (("wk_rms_a_seat", "m/s²"), ("we_rms_a_pitch", "rad/s²"),
                        ("we_rms_a_roll", "rad/s²"), ("vibration_total_value", "m/s²")):
            assert f"{METRIC_NAMES[m]} [{unit}]" in t["cells"]
    iso = next(t for t in std_tabs if t["caption"].startswith("ISO"))
    vtv = cmp["scenarios"]["iso_E"]["rows"]["modal-skyhook"]["metrics"]["vibration_total_value"]
    assert row(iso, "modal-skyhook", 11)[-1] == f"{vtv:.4g}"
    for n, sc in cmp["scenarios"].items():
        pc = table(page, f"{sc['label']} ({n}): per corner, every controller")
        for name, r in sc["rows"].items():
            assert set(r["corners"]) == set(corners)
            assert row(pc, name, 4) == [f"{r['corners'][c]['rms_deflection'] * 1000:.1f}"
                                        for c in corners]
    assert ev["command"].startswith("suspensionlab evaluate --vehicle full --controller ")
    params = next(t for t in page.tables if t["cells"][:4] == ["field", "value", "unit",
                                                                 "meaning"])
    assert row(params, "I_x", 2)[1] == "kg·m²"               # the full car's own units


def test_metric_names_are_one_table_beside_the_metrics():
    from suspensionlab.evaluation.metrics import CORNER_METRICS

    assert set(METRIC_NAMES) == set(METRICS) and set(CORNER_METRICS) <= set(METRIC_NAMES)
    assert len(set(METRIC_NAMES.values())) == len(METRIC_NAMES)     # no two alike
    assert max(map(len, METRIC_NAMES.values())) <= 30               # the console's column


def test_command_line_is_this_process_only():
    assert command_line("evaluate", ["/v/bin/suspensionlab", "evaluate", "--json",
                                     "a b.json"]) == "suspensionlab evaluate --json 'a b.json'"
    assert command_line("reproduce", ["/x/suspensionlab/__main__.py", "reproduce"]) == (
        "suspensionlab reproduce")
    assert command_line("evaluate", ["pytest", "-x", "tests/test_report_html.py"]) is None
    assert command_line("compare", ["suspensionlab", "evaluate"]) is None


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
    (tmp_path / "rob.json").write_text(json.dumps({**other, "command": None}))
    out = write_report([tmp_path / "ev.json", tmp_path / "rob.json"], tmp_path / "r.html")
    page = Page(out.read_text(encoding="utf-8"))
    assert "missing" in page.classes and page.images == []
    assert "nowhere/hump.png" in out.read_text(encoding="utf-8")
    t2 = table(page, "Table II, seed-sampled")
    assert "-50.00" in t2["cells"] and "-44.40" in t2["cells"]
    prov = [t for t in page.tables if "SHA-256" in t["cells"]]
    assert [row(t, "command", 1)[0].split(":")[0] for t in prov] == [
        "not recorded in the JSON (written before suspensionlab recorded it)",
        "none"]                              # no key (an old file); null (from Python)
    rob = next(t for t in page.tables if "delay_20ms" in t["cells"])
    assert rob["cells"][:3] == ["", "mean_abs_v_b", "worst"]
    assert rob["cells"][3:6] == ["delay_20ms", "0.061", "False"]


def test_report_shows_the_wk_grid_and_the_oracle_evidence(tmp_path):
    # the standard protocol's Wk-RMS grid (the console's format_wk_grid) and the road-aware
    # optimum's per-scenario evidence (format_comparison's oracle lines), from small documents
    cell = lambda c, p: {"wk_rms_a_b": {"controller": c, "passive": p,  # noqa: E731
                                        "change_pct": 100 * (c - p) / p}}
    ev = {"format": "suspensionlab-evaluation", "protocol": "standard", "controller": "x",
          "k": 1, "scenarios": {"iso_A@10": {"metrics": cell(0.1, 0.2)},
                                "iso_C@20": {"metrics": cell(0.5, 0.4)}}}
    info = {"optimised_column": "mean|ẋb|", "config": {"method": "lbfgsb"},
            "scenarios": {"hump": {"seconds": 1.25, "cached": True, "start_gap_median": 2e-5,
                                   "start_gap_max": 3e-4, "projected_gradient_median": 1e-7,
                                   "projected_gradient_max": 4e-6}}}
    comp = {"format": "suspensionlab-comparison", "protocol": "paper", "k": 1,
            "controllers": [{"name": "passive", "kind": "passive"},
                            {"name": "oracle:v_b", "kind": "oracle", "info": info}],
            "scenarios": {"hump": {"label": "single hump", "rows": {
                "passive": {"metrics": {"wk_rms_a_b": 0.4}, "change_pct": {}},
                "oracle:v_b": {"metrics": {"wk_rms_a_b": 0.3}, "change_pct": {}}}}}}
    for name, doc in (("ev.json", ev), ("cmp.json", comp)):
        (tmp_path / name).write_text(json.dumps(doc))
    out = write_report([tmp_path / "ev.json", tmp_path / "cmp.json"], tmp_path / "r.html")
    page = Page(out.read_text(encoding="utf-8"))
    wk = table(page, "Wk-weighted RMS a_w [m/s²], x / passive")
    assert wk["cells"][:4] == ["class", "10 m/s", "20 m/s", "A"]
    assert row(wk, "A", 2) == ["0.100 / 0.200 (-50.00)", "—"]      # as the console prints it
    assert row(wk, "C", 2) == ["—", "0.500 / 0.400 (+25.00)"]
    ev_t = table(page, "Per scenario: optimisation time")
    assert row(ev_t, "oracle:v_b", 8) == ["hump", "mean|ẋb|", "1.25", "yes", "2.0e-05",
                                          "3.0e-04", "1.0e-07", "4.0e-06"]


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
    # the car's tables are read through the schema too: a wrong corner is one line
    for fmt, scenario, where in (
            ("evaluation", {"corners": {"fl": {"rms_deflection": {"controller": "x"}}}},
             "scenarios.hump.corners.fl.rms_deflection.controller = 'x': must be a number"),
            ("comparison", {"rows": {"a": {"corners": {"fl": {"rms_deflection": [1]}}}}},
             "scenarios.hump.rows.a.corners.fl.rms_deflection = <a JSON list>: must be a "
             "number")):
        (tmp_path / "car.json").write_text(json.dumps(
            {"format": f"suspensionlab-{fmt}", "scenarios": {"hump": scenario}}))
        assert main(["report", str(tmp_path / "car.json"), "--out",
                     str(tmp_path / "r.html")]) == 2
        err = capsys.readouterr().err
        assert where in err and len(err.strip().splitlines()) == 1, err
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


@pytest.mark.parametrize("which", ["report_html", "car_report_html"])
def test_report_loads_cleanly_in_chromium(browser, which, request, tmp_path):
    path, expect = request.getfixturevalue(which)
    page = browser.load(path)
    assert page["problems"] == []
    assert page["title"].startswith("suspensionlab report")
    assert page["external"] == []
    captions = [t["caption"] for t in page["tables"]]
    assert len(page["tables"]) == expect["tables"]
    assert sum(c.startswith("Table II") for c in captions) == 2     # seed-sampled, true time
    # nothing pushes the page sideways: every table (parameters with `nonlinear`, the car's
    # comparison and per-corner tables) fits the 1280 px window
    assert page["overflow"] == 0 and page["widest"] <= page["viewport"], page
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
                   "throw new Error('bang');</script><table><tr><td style='white-space:"
                   f"nowrap'>{'{' * 400}</td></tr></table></body></html>")
    page = browser.load(bad)
    text = "\n".join(page["problems"])
    assert "boom" in text and "bang" in text and "Content Security Policy" in text
    assert page["external"] == ["http://example.invalid/x.png"]
    assert page["images"][0]["width"] == 0
    assert page["overflow"] > 0 and page["widest"] > page["viewport"]    # a table too wide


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
