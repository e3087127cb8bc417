"""One self-contained HTML report from evaluation, comparison or any other result JSON.

`write_report(paths, out)` reads the JSON documents and writes one HTML file that
needs nothing else to be viewed: CSS inline, figures embedded as PNG data URIs, no
script, and a Content-Security-Policy that forbids every network request
(``default-src 'none'; img-src data:; style-src 'unsafe-inline'``).

Per input, by its ``format`` key:

- ``suspensionlab-evaluation`` (`evaluate --json`, `reproduce`): Table II seed-sampled
  (ours beside the seed's when the JSON carries the seed's values, i.e. on the paper
  protocol) and in true time, every metric by name with its unit (controller, passive,
  change), comfort labels and settling times, a car's per-corner table, the Wk-RMS grid
  and figure on the standard protocol, the six-panel figure of each scenario (the PNG the
  JSON names, looked up as written, beside the JSON and in its ``figures/``), the
  trade-off figure (drawn here from the metrics: controller and passive), parameters
  (nested ones such as ``nonlinear`` one field a line), definitions and provenance (the
  command line the JSON records);
- ``suspensionlab-comparison`` (`compare --json`): per scenario the table of every
  controller in two parts (the seed's metrics as % change, true time and seed-sampled,
  with the seed's Table II row on the paper protocol; the standard ones absolute, for a
  car with the seat a_w, We pitch and roll and the vibration total value), a car's
  per-corner table, the road-aware optimum's evidence, the trade-off figure (drawn
  here), parameters, definitions, provenance;
- anything else (robustness, sweep, ...): a generic rendering: scalars as a key/value
  table, objects of objects as tables, PNG paths embedded.

Every table the console prints for a JSON is in its section (`html_sections`), built from
the console's own constants; the building blocks are `html_blocks`. Figures are drawn with
`evaluation.plots` (matplotlib), only when a report is written.
"""

from __future__ import annotations

import datetime as _dt
import errno
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

from .._version import __version__
from ..common.files import atomic_write_bytes, check_output_file
from ..common.reading import MAX_JSON_BYTES, parse_json, read_regular_file
from ..common.schema import ANY, INT, NUM, STR, ListOf, MapOf, Obj, Opt, check
from ..common.validation import InputError, require
from .html_blocks import (  # noqa: F401  (PNG_SIGNATURE, _figure_or_note: public to tests)
    PNG_SIGNATURE,
    Source,
    _e,
    _figure_or_note,
    _finite,
    _num,
    _provenance_block,
    _table,
)
from .html_sections import _comparison_section, _evaluation_section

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
td.wrap{overflow-wrap:anywhere;max-width:46em}td.wrap code{white-space:normal}
code.key{color:#57606a;font-size:.8em}td.name{white-space:nowrap}
td.seed{color:#6e4a00;background:#fffaf0}tr.limit td{font-style:italic;background:#f6f8fa}
.better{color:#116329}.worse{color:#a40e26}.muted{color:#57606a}.missing{color:#a40e26}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #d0d7de}
figcaption{font-size:.85em;color:#57606a}nav ul{columns:2}code{font-size:.9em}
"""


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
           "command": Opt(STR), "vehicle": Opt(STR), "params": Opt(MapOf(ANY)),
           "definitions": Opt(_DEFINITIONS)}
_SETTLING = Obj({"humps": Opt(ListOf(ANY)), "controller_s": Opt(ListOf(Opt(NUM))),
                 "passive_s": Opt(ListOf(Opt(NUM))), "change_pct": Opt(ListOf(Opt(NUM)))},
                extra=_settling_lengths)
SCHEMAS = {
    EVALUATION: Obj({**_COMMON, "scenarios": MapOf(Obj({
        **_SCENARIO, "metrics": Opt(MapOf(_METRIC_CELL)),
        "seed_change_pct": Opt(MapOf(Opt(NUM))),
        "comfort": Opt(Obj({"controller": Opt(STR), "passive": Opt(STR)})),
        "settling": Opt(_SETTLING), "figure": Opt(STR),
        "corners": Opt(MapOf(MapOf(_METRIC_CELL)))}))}, required=("scenarios",)),
    COMPARISON: Obj({**_COMMON, "controllers": Opt(ListOf(Obj(
        {"name": STR, "kind": Opt(STR), "info": Opt(MapOf(ANY))}, required=("name",)))),
        "scenarios": MapOf(Obj({**_SCENARIO, "rows": Opt(MapOf(Obj({
            "metrics": Opt(MapOf(Opt(NUM))), "change_pct": Opt(MapOf(Opt(NUM))),
            "corners": Opt(MapOf(MapOf(Opt(NUM))))})))}))},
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
