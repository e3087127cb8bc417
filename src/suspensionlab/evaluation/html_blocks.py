"""The HTML report's building blocks: escaping and number cells, tables, embedded figures,
and the blocks every result's section shares (parameters with their units, metric names,
definitions, provenance, a car's per-corner table, the trade-off figure).

Metric names are `metrics.METRIC_NAMES`, units `metrics.METRICS`' (or the JSON's own);
parameter units and meanings are read from the docstrings of the vehicle's parameter
dataclass and of `Nonlinearities` (`field_docs`): one fact, one place.
"""

from __future__ import annotations

import ast
import base64
import html
import inspect
import json
import math
import tempfile
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from ..common.reading import read_regular_file
from ..common.validation import InputError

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

def field_docs(cls: type) -> dict[str, tuple[str, str]]:
    """{field: (unit, meaning)} of a parameter dataclass and its bases, read from the
    docstring under each field ("Sprung mass [kg]." → ("kg", "Sprung mass")); no unit where
    the docstring has no [...]. Empty where the source cannot be read."""
    out: dict[str, tuple[str, str]] = {}
    for klass in reversed(getattr(cls, "__mro__", ())):
        if klass is object:
            continue
        try:
            body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        except (OSError, TypeError, SyntaxError, IndexError, AttributeError):
            continue
        for a, b in zip(body, body[1:], strict=False):
            if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name)
                    and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)):
                text = " ".join(str(b.value.value).split())
                if "[" in text and "]" in text[text.rindex("["):]:
                    i = text.rindex("[")
                    out[a.target.id] = (text[i + 1:text.index("]", i)], text[:i].strip())
                else:
                    out[a.target.id] = ("", text.rstrip("."))
    return out


def _param_docs(vehicle: str | None) -> tuple[dict, dict]:
    """(field docs of the vehicle's parameters, of `Nonlinearities`), by the JSON's vehicle
    name (the quarter car's when it names none)."""
    from ..vehicle.nonlinear import Nonlinearities
    from ..vehicle.registry import VEHICLES

    model = VEHICLES.get(str(vehicle or "quarter").strip().lower())
    params = field_docs(type(model().params)) if model is not None else {}
    return params, field_docs(Nonlinearities)


def _value_html(v, docs: dict) -> str:
    """A parameter's value cell: a number right-aligned; an object (``nonlinear``) as one
    wrapped line per field, ``name = value [unit]``; anything else wrapped text."""
    if isinstance(v, dict):
        lines = []
        for k, x in v.items():
            unit = docs.get(k, ("", ""))[0]
            shown = _num(x) if _finite(x) else ("null" if x is None else _e(
                json.dumps(x) if isinstance(x, (bool, list, dict)) else x))
            lines.append(f"<code>{_e(k)}</code> = {shown}"
                         + (f" {_e(unit)}" if unit and unit != "-" and x is not None else ""))
        return f'<td class="wrap">{"<br>".join(lines)}</td>'
    if _finite(v):
        return f'<td class="num">{_num(v)}</td>'
    return f'<td class="wrap">{_e(json.dumps(v) if isinstance(v, (bool, list)) else v)}</td>'


def _params_block(params: dict | None, vehicle: str | None = None) -> str:
    if not params:
        return '<p class="muted">No parameters recorded.</p>'
    docs, nl_docs = _param_docs(vehicle)
    rows = []
    for k, v in params.items():
        unit, meaning = docs.get(k, (_PARAM_UNIT_FALLBACK.get(k, ""), ""))
        rows.append([f"<td><code>{_e(k)}</code></td>", _value_html(v, nl_docs), unit,
                     f'<td class="wrap">{_e(meaning)}</td>'])
    return "<h3>Parameters</h3>" + _table(["field", "value", "unit", "meaning"], rows)


def metric_name(m: str) -> str:
    """A metric's human-readable name (`metrics.METRIC_NAMES`), its key where it has none."""
    from .metrics import METRIC_NAMES

    return METRIC_NAMES.get(m, m)


def metric_units(doc: dict) -> dict[str, str]:
    """Each metric's unit: the JSON's own (``definitions.metrics``), else `metrics.METRICS`'."""
    from .metrics import CORNER_METRICS, METRICS

    units = {m: u for m, (u, _) in {**CORNER_METRICS, **METRICS}.items()}
    units.update({m: d["unit"] for m, d in
                  ((doc.get("definitions") or {}).get("metrics") or {}).items() if "unit" in d})
    return units


def _metric_cell(m: str) -> str:
    """A metric's name, its JSON key below it."""
    return f'<td>{_e(metric_name(m))} <code class="key">{_e(m)}</code></td>'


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
                          [[_metric_cell(m), d.get("unit", ""),
                            f'<td class="wrap">{_e(d.get("definition", ""))}</td>']
                           for m, d in metrics.items()],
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
            ("command", d["command"] if d.get("command") else
             "none: written from Python, not from a command line" if "command" in d else
             "not recorded in the JSON (written before suspensionlab recorded it)")]
    rows += list(extra)
    scen = d.get("scenarios")
    if isinstance(scen, dict):
        for name, sc in scen.items():
            if isinstance(sc, dict) and "seeds" in sc:
                rows.append((f"road seeds, {name}", _seeds_text(sc.get("seeds"))))
    return "<h3>Provenance</h3>" + _table(
        ["", ""], [[k, f'<td class="wrap">{_e(v)}</td>'] for k, v in rows])


def _corner_table(names: Sequence[str], corners: Sequence[dict], caption: str) -> str:
    """A car's per-corner metrics, as the console's: a row per name, under each metric of
    `report.CORNER_COLUMNS` (display units) a column per corner, then the other per-corner
    metrics the JSON holds (`metrics.CORNER_METRICS`). `corners`: {corner: {metric: value}}
    per name."""
    from .metrics import CORNER_METRICS
    from .report import CORNER_COLUMNS

    corner_names = list(dict.fromkeys(c for cs in corners for c in cs))
    held = {m for cs in corners for ms in cs.values() for m in ms}
    columns = [(m, h, scale, unit, fmt) for m, h, scale, unit, fmt in CORNER_COLUMNS]
    columns += [(m, metric_name(m), 1.0, CORNER_METRICS[m][0], "") for m in CORNER_METRICS
                if m in held and m not in {c[0] for c in CORNER_COLUMNS}]
    n = len(corner_names)
    head1 = "<tr><th rowspan=2></th>" + "".join(
        f"<th colspan={n}>{_e(h)} [{_e(u)}]</th>" for _, h, _, u, _ in columns) + "</tr>"
    head2 = "<tr>" + "".join(f"<th>{_e(c)}</th>" for _ in columns for c in corner_names) + "</tr>"
    body = []
    for name, cs in zip(names, corners, strict=True):
        cells = []
        for m, _, scale, _, fmt in columns:
            for c in corner_names:
                v = (cs.get(c) or {}).get(m)
                txt = "n/a" if not _finite(v) else format(v * scale, fmt) if fmt else _num(v)
                cells.append(f'<td class="num">{txt}</td>')
        body.append(f'<tr><td class="name">{_e(name)}</td>{"".join(cells)}</tr>')
    return (f'<table class="corners"><caption>{_e(caption)}</caption>'
            f"<thead>{head1}{head2}</thead><tbody>{''.join(body)}</tbody></table>")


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


def _nan(v) -> float:
    return float(v) if _finite(v) else float("nan")


def _sci(v) -> str:
    return f"{v:.1e}" if _finite(v) else "—"
