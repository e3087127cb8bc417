"""One self-contained HTML report from evaluation, comparison or any other result JSON.

`write_report(paths, out)` reads the JSON documents and writes one HTML file that
needs nothing else to be viewed: CSS inline, figures embedded as PNG data URIs, no
script, and a Content-Security-Policy that forbids every network request
(``default-src 'none'; img-src data:; style-src 'unsafe-inline'``).

Per input, by its ``format`` key:

- ``suspensionlab-evaluation`` (`evaluate --json`, `reproduce`): the Table II layout
  (% change vs passive, ours beside the seed's when the JSON carries the seed's values,
  i.e. on the paper protocol), every metric with units (controller, passive, change),
  comfort labels and settling times, the six-panel figure of each scenario (the PNG the
  JSON names, looked up as written, beside the JSON and in its ``figures/``), the
  trade-off figure (drawn here from the metrics: controller and passive), the Wk-RMS
  figure for the standard protocol, parameters, definitions and provenance;
- ``suspensionlab-comparison`` (`compare --json`): per scenario a table of every
  controller (the seed's four metrics as % change, the standard ones absolute), the
  seed's Table II row on the paper protocol, the trade-off figure (drawn here),
  parameters, definitions, provenance;
- anything else (robustness, sweep, ...): a generic rendering: scalars as a key/value
  table, objects of objects as tables, PNG paths embedded.

Figures are drawn with `evaluation.plots` (matplotlib), only when a report is written.
"""

from __future__ import annotations

import ast
import base64
import datetime as _dt
import errno
import hashlib
import html
import inspect
import json
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from .._version import __version__
from ..common.files import atomic_write_bytes, check_output_file
from ..common.reading import MAX_JSON_BYTES, parse_json, read_regular_file
from ..common.schema import ANY, INT, NUM, STR, ListOf, MapOf, Obj, Opt, check
from ..common.validation import InputError, require

EVALUATION = "suspensionlab-evaluation"
COMPARISON = "suspensionlab-comparison"
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
"""The page's Content-Security-Policy: nothing may be fetched; images only as data URIs."""
_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;
max-width:1180px;padding:1.2em 2em;color:#1b1f23;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:2px solid #d0d7de;padding-bottom:.2em;
margin-top:2em}h3{margin-top:1.5em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.88em}
th,td{border:1px solid #d0d7de;padding:.25em .6em}th{background:#f3f5f7;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.seed{color:#6e4a00;background:#fffaf0}tr.limit td{font-style:italic;background:#f6f8fa}
.better{color:#116329}.worse{color:#a40e26}.muted{color:#57606a}.missing{color:#a40e26}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #d0d7de}
figcaption{font-size:.85em;color:#57606a}nav ul{columns:2}code{font-size:.9em}
"""
_PARAM_UNIT_FALLBACK = {"m_b": "kg", "m_w": "kg", "k_b": "N/m", "c_b": "N·s/m", "k_w": "N/m",
                        "c_w": "N·s/m", "k_a_min": "N/m", "k_a_max": "N/m",
                        "c_a_min": "N·s/m", "c_a_max": "N·s/m", "g": "m/s²"}


@dataclass(frozen=True)
class Source:
    """One input document."""

    path: Path
    """The JSON file."""
    doc: dict
    """Its content."""
    sha256: str
    """SHA-256 of its bytes."""


_SCENARIO = {"label": Opt(STR), "road": Opt(STR), "speed": Opt(NUM), "dt": Opt(NUM),
             "steps": Opt(INT), "substeps": Opt(INT), "k": Opt(INT),
             "seeds": Opt(ListOf(INT))}


def _settling_lengths(st: dict, path: str) -> str | None:
    n = len(st.get("humps") or [])
    for key in ("controller_s", "passive_s", "change_pct"):
        if key in st and len(st[key] or []) != n:
            return (f"{path}.{key} = <a list of {len(st[key] or [])}>: must have one value "
                    f"per hump ({n})")
    return None


def _comfort_scale(defs: dict, path: str) -> str | None:
    for i, row in enumerate(defs.get("comfort_scale") or []):
        ok = (len(row) == 3 and NUM.test(row[0]) and (row[1] is None or NUM.test(row[1]))
              and isinstance(row[2], str))
        if not ok:
            return (f"{path}.comfort_scale[{i}] = <a JSON list>: must be [from, to or null, "
                    "label]")
    return None


_METRIC_CELL = Obj({"controller": Opt(NUM), "passive": Opt(NUM), "change_pct": Opt(NUM)})
_DEFINITIONS = Obj({"change_pct": Opt(STR), "settling": Opt(STR), "oracle": Opt(STR),
                    "comfort_scale": Opt(ListOf(ListOf(ANY))),
                    "metrics": Opt(MapOf(Obj({"unit": Opt(STR), "definition": Opt(STR)})))},
                   extra=_comfort_scale)
_COMMON = {"controller": Opt(STR), "policy": Opt(STR), "protocol": Opt(STR), "k": Opt(INT),
           "command": Opt(STR), "params": Opt(MapOf(ANY)), "definitions": Opt(_DEFINITIONS)}
_SETTLING = Obj({"humps": Opt(ListOf(ANY)), "controller_s": Opt(ListOf(Opt(NUM))),
                 "passive_s": Opt(ListOf(Opt(NUM))), "change_pct": Opt(ListOf(Opt(NUM)))},
                extra=_settling_lengths)
SCHEMAS = {
    EVALUATION: Obj({**_COMMON, "scenarios": MapOf(Obj({
        **_SCENARIO, "metrics": Opt(MapOf(_METRIC_CELL)),
        "seed_change_pct": Opt(MapOf(Opt(NUM))),
        "comfort": Opt(Obj({"controller": Opt(STR), "passive": Opt(STR)})),
        "settling": Opt(_SETTLING), "figure": Opt(STR)}))}, required=("scenarios",)),
    COMPARISON: Obj({**_COMMON, "controllers": Opt(ListOf(Obj(
        {"name": STR, "kind": Opt(STR), "info": Opt(MapOf(ANY))}, required=("name",)))),
        "scenarios": MapOf(Obj({**_SCENARIO, "rows": Opt(MapOf(Obj({
            "metrics": Opt(MapOf(Opt(NUM))), "change_pct": Opt(MapOf(Opt(NUM)))})))}))},
        required=("scenarios",)),
}
"""What the renderer reads of each format, checked when the file is loaded."""
_GENERIC = Obj({"format": Opt(STR)})


def load_result(path: str | Path) -> Source:
    """Read a result JSON (`common.reading`: a regular file, size and nesting capped) and
    check the fields the report reads (`SCHEMAS`); errors name the file and the field."""
    path = Path(path)
    what = "a suspensionlab result JSON file (evaluate --json, compare --json, ...)"
    try:
        raw = read_regular_file(path, what, MAX_JSON_BYTES, field="RESULTS")
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, "result file not found", str(path)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    doc = parse_json(text, str(path), what)
    require(isinstance(doc, dict), f"{path}: top level", type(doc).__name__,
            "a JSON object (a suspensionlab result)")
    check(doc, _GENERIC, str(path))
    check(doc, SCHEMAS.get(doc.get("format"), _GENERIC), str(path))
    return Source(path, doc, hashlib.sha256(raw).hexdigest())


# ---- small HTML helpers ---------------------------------------------------------------

def _e(v: object) -> str:
    return html.escape(str(v), quote=True)


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _pct(v) -> str:
    return f"{v:+.2f}" if _finite(v) else "n/a"


def _num(v, scale: float = 1.0) -> str:
    if not _finite(v):
        return "n/a" if v is None else _e(v)
    v = v * scale
    return f"{v:.0f}" if v == int(v) and abs(v) >= 1 else f"{v:.4g}"


def _pct_cell(v, cls: str = "") -> str:
    tone = "" if not _finite(v) or v == 0 else (" better" if v < 0 else " worse")
    return f'<td class="num{tone}{" " + cls if cls else ""}">{_pct(v)}</td>'


def _table(head: Sequence[str], rows: Sequence[Sequence[str]], caption: str = "",
           cls: str = "") -> str:
    """Rows are pre-rendered cells (<td>…</td>) or plain strings (escaped into <td>)."""
    out = [f'<table{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}>']
    if caption:
        out.append(f"<caption>{_e(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr></thead><tbody>")
    for row in rows:
        out.append("<tr>" + "".join(c if str(c).startswith("<td") else f"<td>{_e(c)}</td>"
                                    for c in row) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _img(png: bytes, alt: str, caption: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{_e(alt)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MAX_FIGURE_BYTES = 64 * 2**20
"""Largest figure embedded [B]."""


def _find_file(name: str | None, base: Path) -> tuple[Path, bytes] | None:
    """A figure a JSON names, and its bytes: as written, beside the JSON, or in its
    figures/; only a regular ``.png`` file that is a PNG (`PNG_SIGNATURE`) is embedded, so
    that a JSON cannot pull another file (a symlink to /etc/hostname) into the page."""
    if not name:
        return None
    p = Path(name)
    for cand in (p, base / p, base / p.name, base / "figures" / p.name):
        if cand.suffix.lower() != ".png" or not cand.is_file():
            continue
        try:
            data = read_regular_file(cand, "a PNG figure", MAX_FIGURE_BYTES)
        except (InputError, OSError):
            continue
        if data.startswith(PNG_SIGNATURE):
            return cand, data
    return None


def _figure_or_note(name: str | None, base: Path, alt: str, caption: str) -> str:
    found = _find_file(name, base)
    if found is None:
        if not name:
            return f'<p class="muted">{_e(alt)}: no figure was written with this result.</p>'
        return f'<p class="missing">{_e(alt)}: figure {_e(name)} not found (or not a PNG).</p>'
    path, data = found
    return _img(data, alt, f"{caption} ({path.name})")


def _draw(fn) -> bytes:
    """Bytes of a PNG drawn by `fn(path)` into a temporary file."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "figure.png"
        fn(path)
        return path.read_bytes()


# ---- shared blocks ----------------------------------------------------------------------

def _param_units() -> dict[str, str]:
    """Units of QuarterCarParams fields, read from their docstrings ("... [kg].")."""
    try:
        from ..vehicle.params import QuarterCarParams

        tree = ast.parse(inspect.getsource(QuarterCarParams))
        body = tree.body[0].body
        units = {}
        for a, b in zip(body, body[1:], strict=False):
            if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name)
                    and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)):
                text = str(b.value.value)
                if "[" in text and "]" in text:
                    units[a.target.id] = (text[text.rindex("[") + 1:text.rindex("]")],
                                          text[:text.rindex("[")].strip())
        return units
    except (OSError, TypeError, SyntaxError, ImportError, IndexError):
        return {}


def _params_block(params: dict | None) -> str:
    if not params:
        return '<p class="muted">No parameters recorded.</p>'
    units = _param_units()
    rows = []
    for k, v in params.items():
        unit, meaning = units.get(k, (_PARAM_UNIT_FALLBACK.get(k, ""), ""))
        rows.append([f"<td><code>{_e(k)}</code></td>", f'<td class="num">{_num(v)}</td>',
                     unit, meaning])
    return "<h3>Parameters</h3>" + _table(["field", "value", "unit", "meaning"], rows)


def _definitions_block(defs: dict | None) -> str:
    if not defs:
        return ""
    out = ["<h3>Definitions</h3>"]
    for key in ("change_pct", "settling", "oracle"):
        if defs.get(key):
            out.append(f"<p><b>{_e(key)}</b>: {_e(defs[key])}</p>")
    scale = defs.get("comfort_scale")
    if scale:
        out.append(_table(["a_w from [m/s²]", "to [m/s²]", "ISO 2631-1 Annex C"],
                          [[f'<td class="num">{_num(lo)}</td>',
                            f'<td class="num">{"—" if hi is None else _num(hi)}</td>', label]
                           for lo, hi, label in scale],
                          caption="Comfort scale"))
    metrics = defs.get("metrics") or {}
    if metrics:
        out.append(_table(["metric", "unit", "definition"],
                          [[f"<td><code>{_e(m)}</code></td>", d.get("unit", ""),
                            d.get("definition", "")] for m, d in metrics.items()],
                          caption="Metrics"))
    return "\n".join(out)


def _seeds_text(seeds) -> str:
    if seeds is None:
        return "deterministic road"
    if not isinstance(seeds, list):
        return str(seeds)
    if not seeds:
        return "none"
    if all(isinstance(s, int) for s in seeds) and seeds == list(range(seeds[0],
                                                                      seeds[0] + len(seeds))):
        return f"{seeds[0]}…{seeds[-1]} ({len(seeds)} seeds, numpy default_rng)"
    return ", ".join(str(s) for s in seeds)


def _pretrained_provenance() -> dict | None:
    from ..controllers.policy import PRETRAINED_DIR, PRETRAINED_NAME

    side = PRETRAINED_DIR / f"{PRETRAINED_NAME}.json"
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return {k: meta[k] for k in ("command", "seed", "date", "train_wall_clock_s")
            if k in meta} if isinstance(meta, dict) else None


def _provenance_block(src: Source, extra: list[tuple[str, str]] = ()) -> str:
    d = src.doc
    rows = [("file", str(src.path)), ("SHA-256", src.sha256),
            ("format", f"{d.get('format', '—')} v{d.get('format_version', '—')}"),
            ("written by", f"suspensionlab {d.get('suspensionlab_version', '—')}"),
            ("command", d.get("command") or "not recorded in the JSON")]
    rows += list(extra)
    scen = d.get("scenarios")
    if isinstance(scen, dict):
        for name, sc in scen.items():
            if isinstance(sc, dict) and "seeds" in sc:
                rows.append((f"road seeds, {name}", _seeds_text(sc.get("seeds"))))
    return "<h3>Provenance</h3>" + _table(["", ""], [[k, str(v)] for k, v in rows])


# ---- evaluation -------------------------------------------------------------------------

def _evaluation_tables(doc: dict) -> str:
    from .protocols import SEED_TABLE_II
    from .report import EXTRA_ROWS, TABLE_II_ROWS

    scen = doc.get("scenarios") or {}
    names = list(scen)
    seed = {n: (scen[n].get("seed_change_pct")
                or (SEED_TABLE_II.get(n) if doc.get("protocol") == "paper" else None) or {})
            for n in names}
    with_seed = any(_finite(v) for s in seed.values() for v in s.values())
    sub = ["ours", "seed"] if with_seed else ["ours"]
    head1 = "<tr><th rowspan=2>metric</th>" + "".join(
        f'<th colspan={len(sub)}>{_e(scen[n].get("label", n))}</th>' for n in names) + "</tr>"
    head2 = "<tr>" + "".join(f"<th>{s}</th>" for _ in names for s in sub) + "</tr>"
    body = []
    for key, label in (*TABLE_II_ROWS, *EXTRA_ROWS):
        cells = []
        for n in names:
            cells.append(_pct_cell(((scen[n].get("metrics") or {}).get(key) or {})
                                   .get("change_pct")))
            if with_seed:
                v = seed[n].get(key)
                cells.append(f'<td class="num seed">{_pct(v) if _finite(v) else "—"}</td>')
        body.append(f"<tr><td>{_e(label)}</td>{''.join(cells)}</tr>")
    caption = (f"Table II: {doc.get('controller')} vs passive, % change on the same roads "
               f"(negative = reduction), protocol {doc.get('protocol')}, K = {doc.get('k')}"
               + ("; seed = the seed paper's Table II" if with_seed else ""))
    out = [f'<h3>Table II layout</h3><table class="table2"><caption>{_e(caption)}</caption>'
           f"<thead>{head1}{head2}</thead><tbody>{''.join(body)}</tbody></table>"]
    units = {m: d.get("unit", "") for m, d in
             ((doc.get("definitions") or {}).get("metrics") or {}).items()}
    for n in names:
        sc = scen[n]
        rows = [[f"<td><code>{_e(m)}</code></td>", units.get(m, ""),
                 f'<td class="num">{_num(v.get("controller"))}</td>',
                 f'<td class="num">{_num(v.get("passive"))}</td>', _pct_cell(v.get("change_pct"))]
                for m, v in (sc.get("metrics") or {}).items()]
        st = sc.get("settling") or {}
        for j, _ in enumerate(st.get("humps") or []):
            c, p = (st.get("controller_s") or [None])[j], (st.get("passive_s") or [None])[j]
            rows.append([f"settling after hump {j + 1}", "s",
                         f'<td class="num">{"unsettled" if c is None else f"{c:.2f}"}</td>',
                         f'<td class="num">{"unsettled" if p is None else f"{p:.2f}"}</td>',
                         _pct_cell((st.get("change_pct") or [None])[j])])
        com = sc.get("comfort") or {}
        if com:
            rows.append(["comfort (ISO 2631-1 Annex C)", "", com.get("controller", ""),
                         com.get("passive", ""), ""])
        cap = (f"{sc.get('label', n)} ({n}): road {sc.get('road')}, {_num(sc.get('speed'))} m/s, "
               f"{sc.get('steps')} steps of {_num(sc.get('dt'))} s, {sc.get('substeps')} road "
               f"sample(s) per step, K = {sc.get('k')}")
        out.append(f"<h3>{_e(sc.get('label', n))}: every metric</h3>"
                   + _table(["metric", "unit", _e(doc.get("controller", "controller")),
                             "passive", "change %"], rows, caption=cap))
    return "\n".join(out)


def _tradeoff_png(protocol: str, k, scenarios: list, rows: list) -> bytes | None:
    """The trade-off figure from metric dicts; None if no scenario has the three metrics."""
    from . import plots

    need = ("wk_rms_a_b", "rms_deflection", "rms_tyre_load_ratio")
    names = [sc.name for sc in scenarios
             if all(_finite(r.metrics.get(sc.name, {}).get(m)) for r in rows for m in need)]
    if not names or not rows:
        return None
    comp = SimpleNamespace(protocol=protocol, k=k, scenarios=scenarios, rows=rows)
    return _draw(lambda path: plots.tradeoff_figure(comp, path, names))


def _wk_png(doc: dict) -> bytes | None:
    from . import plots
    from .protocols import STANDARD_CLASSES, STANDARD_SPEEDS

    cells = {}
    for name, sc in (doc.get("scenarios") or {}).items():
        base, _, speed = name.partition("@")
        try:
            v = float(speed)
        except ValueError:
            continue
        if base.startswith("iso_"):
            m = (sc.get("metrics") or {}).get("wk_rms_a_b") or {}
            cells[(base[4:], v)] = (m.get("controller"), m.get("passive"))
    classes = [c for c in STANDARD_CLASSES if any(k[0] == c for k in cells)]
    speeds = [v for v in STANDARD_SPEEDS if any(k[1] == v for k in cells)]
    if not classes or not speeds:
        return None
    import numpy as np

    ours = np.array([[_nan(cells.get((c, v), (None, None))[0]) for v in speeds] for c in classes])
    ref = np.array([[_nan(cells.get((c, v), (None, None))[1]) for v in speeds] for c in classes])
    return _draw(lambda path: plots.wk_rms_figure(classes, speeds, ours, ref, path,
                                                  label=doc.get("controller", "controller")))


def _nan(v) -> float:
    return float(v) if _finite(v) else float("nan")


def _evaluation_section(src: Source) -> str:
    doc = src.doc
    scen = doc.get("scenarios") or {}
    out = [f"<p>Controller <b>{_e(doc.get('controller'))}</b> (policy "
           f"<code>{_e(doc.get('policy'))}</code>) against the passive suspension on the "
           f"<b>{_e(doc.get('protocol'))}</b> protocol, K = {_e(doc.get('k'))} runs per "
           "scenario, on the same roads.</p>", _evaluation_tables(doc), "<h3>Figures</h3>"]
    for n, sc in scen.items():
        out.append(_figure_or_note(sc.get("figure"), src.path.parent,
                                   f"six-panel figure, {sc.get('label', n)}",
                                   f"{doc.get('controller')} vs passive, {sc.get('label', n)}: "
                                   "road, x_b, ẋ_b, ẍ_b, c_b + c_a, k_b + k_a (run 0)"))
    scenarios = [SimpleNamespace(name=n, label=sc.get("label", n)) for n, sc in scen.items()]
    rows = [SimpleNamespace(name=who, kind=kind, metrics={
        n: {m: v.get(side) for m, v in (sc.get("metrics") or {}).items()}
        for n, sc in scen.items()})
        for who, kind, side in (("passive", "passive", "passive"),
                                (doc.get("controller", "controller"), "policy", "controller"))]
    png = _tradeoff_png(doc.get("protocol"), doc.get("k"), scenarios, rows)
    if png:
        out.append(_img(png, "trade-off figure", "Wk-weighted RMS a_w against RMS deflection "
                        "and RMS dynamic tyre load, controller and passive (drawn from the JSON)"))
    wk = _wk_png(doc)
    if wk:
        out.append(_img(wk, "Wk-RMS figure", "Wk-weighted RMS a_w per ISO class and speed"))
    out.append(_params_block(doc.get("params")))
    out.append(_definitions_block(doc.get("definitions")))
    extra = [("protocol", doc.get("protocol")), ("controller", doc.get("controller")),
             ("policy", doc.get("policy")), ("runs per scenario K", doc.get("k"))]
    if doc.get("policy") == "pretrained":
        prov = _pretrained_provenance()
        if prov:
            extra += [(f"pretrained policy: {k}", v) for k, v in prov.items()]
    out.append(_provenance_block(src, extra))
    return "\n".join(out)


# ---- comparison -------------------------------------------------------------------------

def _comparison_section(src: Source) -> str:
    from .compare import PAPER_COLUMNS, STANDARD_COLUMNS
    from .protocols import SEED_TABLE_II

    doc = src.doc
    scen = doc.get("scenarios") or {}
    kinds = {c.get("name"): c.get("kind", "") for c in doc.get("controllers") or []}
    names = list(kinds) or sorted({r for sc in scen.values() for r in (sc.get("rows") or {})})
    out = [f"<p>{len(names)} controllers on the <b>{_e(doc.get('protocol'))}</b> protocol, "
           f"K = {_e(doc.get('k'))} runs per scenario, on the same roads. The seed's four "
           "metrics are % change against passive (negative = reduction); the standard metrics "
           "are absolute. Oracle rows are limits (each road optimised with the road known), "
           "not controllers.</p>"]
    head = (["controller", "kind"] + [f"{_e(h)} [%]" for _, h in PAPER_COLUMNS]
            + [f"{_e(h)} [{_e(u)}]" for _, h, _, u in STANDARD_COLUMNS])
    for n, sc in scen.items():
        rows = []
        for name in names:
            r = (sc.get("rows") or {}).get(name)
            if r is None:
                continue
            ch, met = r.get("change_pct") or {}, r.get("metrics") or {}
            cells = [f"<td>{_e(name)}</td>", f"<td>{_e(kinds.get(name, ''))}</td>"]
            cells += [_pct_cell(ch.get(m)) for m, _ in PAPER_COLUMNS]
            cells += [f'<td class="num">{_num(met.get(m), s)}</td>'
                      for m, _, s, _ in STANDARD_COLUMNS]
            cls = ' class="limit"' if kinds.get(name) == "oracle" else ""
            rows.append(f"<tr{cls}>{''.join(cells)}</tr>")
        if doc.get("protocol") == "paper" and n in SEED_TABLE_II:
            cells = ["<td>seed's Table II (DDPG)</td>", "<td>paper</td>"]
            cells += [f'<td class="num seed">{_pct(SEED_TABLE_II[n].get(m))}</td>'
                      for m, _ in PAPER_COLUMNS]
            cells += ['<td class="num seed">—</td>'] * len(STANDARD_COLUMNS)
            rows.append(f"<tr>{''.join(cells)}</tr>")
        cap = (f"{sc.get('label', n)} ({n}): {_num(sc.get('speed'))} m/s, {sc.get('steps')} "
               f"steps of {_num(sc.get('dt'))} s, K = {sc.get('k')}")
        out.append(f"<h3>{_e(sc.get('label', n))}</h3><table class=\"comparison\">"
                   f"<caption>{_e(cap)}</caption><thead><tr>"
                   + "".join(f"<th>{h}</th>" for h in head)
                   + f"</tr></thead><tbody>{''.join(rows)}</tbody></table>")
    scenarios = [SimpleNamespace(name=n, label=sc.get("label", n)) for n, sc in scen.items()]
    rows_ns = [SimpleNamespace(name=name, kind=kinds.get(name, "classic"), metrics={
        n: (sc.get("rows") or {}).get(name, {}).get("metrics") or {} for n, sc in scen.items()})
        for name in names]
    png = _tradeoff_png(doc.get("protocol"), doc.get("k"), scenarios, rows_ns)
    out.append("<h3>Trade-off</h3>")
    if png:
        out.append(_img(png, "trade-off figure", "Wk-weighted RMS a_w against RMS deflection "
                        "and RMS dynamic tyre load, one point per controller (lower left is "
                        "better; drawn from the JSON)"))
    out.append(_params_block(doc.get("params")))
    out.append(_definitions_block(doc.get("definitions")))
    extra = [("protocol", doc.get("protocol")), ("runs per scenario K", doc.get("k"))]
    for c in doc.get("controllers") or []:
        info = {k: v for k, v in (c.get("info") or {}).items() if k != "scenarios"}
        if info:
            extra.append((f"controller {c.get('name')}", json.dumps(info, sort_keys=True)))
    out.append(_provenance_block(src, extra))
    return "\n".join(out)


# ---- anything else ----------------------------------------------------------------------

def _scalar(v) -> bool:
    return v is None or isinstance(v, (str, int, float, bool))


def _generic(obj, base: Path, depth: int = 0, title: str = "") -> str:
    out = []
    if isinstance(obj, dict):
        scalars = [(k, v) for k, v in obj.items() if _scalar(v) or
                   (isinstance(v, list) and all(_scalar(x) for x in v))]
        pngs = [(k, v) for k, v in scalars if isinstance(v, str) and v.lower().endswith(".png")]
        if scalars:
            out.append(_table(["key", "value"], [
                [f"<td><code>{_e(k)}</code></td>",
                 f'<td class="num">{_num(v)}</td>' if _finite(v) else
                 _e(", ".join(map(str, v)) if isinstance(v, list) else v)]
                for k, v in scalars], caption=title))
        for k, v in pngs:
            out.append(_figure_or_note(v, base, str(k), str(k)))
        for k, v in obj.items():
            if _scalar(v) or (isinstance(v, list) and all(_scalar(x) for x in v)):
                continue
            # an object of flat objects: one table, rows the keys, columns the inner keys
            if isinstance(v, dict) and v and all(isinstance(x, dict) and all(
                    _scalar(y) for y in x.values()) for x in v.values()):
                cols = list(dict.fromkeys(c for x in v.values() for c in x))
                out.append(f"<h{min(3 + depth, 6)}>{_e(k)}</h{min(3 + depth, 6)}>" + _table(
                    [""] + [_e(c) for c in cols],
                    [[str(r)] + [f'<td class="num">{_num(x.get(c))}</td>' if _finite(x.get(c))
                                 else _e(x.get(c, "")) for c in cols] for r, x in v.items()]))
            elif depth < 3:
                out.append(f"<h{min(3 + depth, 6)}>{_e(k)}</h{min(3 + depth, 6)}>"
                           + _generic(v, base, depth + 1))
            else:
                out.append(f"<pre>{_e(json.dumps(v, indent=1)[:4000])}</pre>")
    elif isinstance(obj, list):
        if obj and all(isinstance(x, dict) and all(_scalar(y) for y in x.values()) for x in obj):
            cols = list(dict.fromkeys(c for x in obj for c in x))
            out.append(_table([_e(c) for c in cols],
                              [[f'<td class="num">{_num(x.get(c))}</td>' if _finite(x.get(c))
                                else _e(x.get(c, "")) for c in cols] for x in obj]))
        else:
            out.append(f"<pre>{_e(json.dumps(obj, indent=1)[:4000])}</pre>")
    return "\n".join(out)


def _generic_section(src: Source) -> str:
    fmt = src.doc.get("format", "unknown")
    return (f'<p class="muted">No dedicated layout for format <code>{_e(fmt)}</code>; shown '
            "generically.</p>" + _generic(src.doc, src.path.parent, title="top-level values")
            + _provenance_block(src))


# ---- the page ---------------------------------------------------------------------------

def _heading(src: Source) -> str:
    d = src.doc
    if d.get("format") == EVALUATION:
        return f"Evaluation: {d.get('controller')} on the {d.get('protocol')} protocol"
    if d.get("format") == COMPARISON:
        return f"Comparison on the {d.get('protocol')} protocol"
    return f"{d.get('format', 'Result')}: {src.path.name}"


def render(sources: Sequence[Source], title: str | None = None, command: str = "") -> str:
    """The whole report as one HTML string."""
    title = title or ("suspensionlab report" + (f": {_heading(sources[0])}" if len(sources) == 1
                                                else f" ({len(sources)} results)"))
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    sections, toc = [], []
    for i, src in enumerate(sources):
        fmt = src.doc.get("format")
        body = (_evaluation_section(src) if fmt == EVALUATION else
                _comparison_section(src) if fmt == COMPARISON else _generic_section(src))
        anchor = f"result-{i + 1}"
        toc.append(f'<li><a href="#{anchor}">{_e(_heading(src))}</a> '
                   f'<span class="muted">({_e(src.path.name)})</span></li>')
        sections.append(f'<section id="{anchor}"><h2>{_e(_heading(src))}</h2>\n{body}</section>')
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{CSP}">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="suspensionlab {_e(__version__)}">
<title>{_e(title)}</title>
<style>{_CSS}</style>
</head>
<body>
<h1>{_e(title)}</h1>
<p class="muted">Written {_e(now)} by suspensionlab {_e(__version__)}{
    f" with <code>{_e(command)}</code>" if command else ""}. Self-contained: figures are
embedded, nothing is fetched.</p>
<nav><ul>{''.join(toc)}</ul></nav>
{''.join(sections)}
</body>
</html>
"""


def write_report(paths: Sequence[str | Path], out: str | Path, title: str | None = None,
                 command: str = "") -> Path:
    """Read the result JSON files and write the report atomically; returns its path."""
    require(len(paths) >= 1, "RESULTS", list(paths), "at least one JSON file")
    check_output_file(out, "--out")
    out = Path(out)
    require(out.suffix.lower() in (".html", ".htm"), "--out", str(out), "a .html file name")
    sources = [load_result(p) for p in paths]
    return atomic_write_bytes(out, render(sources, title, command).encode("utf-8"))
