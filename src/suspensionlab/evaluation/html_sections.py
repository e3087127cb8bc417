"""The dedicated sections of the HTML report: an evaluation and a comparison.

Each shows every table the console prints for its JSON (`report.format_report`,
`compare.format_comparison`), built from the same constants: Table II seed-sampled and in
true time (`report.TABLE_II_ROWS`, `EXTRA_ROWS`, `TRUE_TIME_ROWS`), every metric by name
with its unit, a car's per-corner table (`report.CORNER_COLUMNS`), the Wk-RMS grid of the
standard protocol; a comparison's columns are the console's for the JSON's vehicle
(`compare.standard_columns`: seat a_w, We pitch and roll and the vibration total value for
a car), its oracle rows' evidence and the seed's row like for like (`report.SEED_KEY`).
"""

from __future__ import annotations

import json
from types import SimpleNamespace

from .html_blocks import (
    Source,
    _corner_table,
    _definitions_block,
    _draw,
    _e,
    _figure_or_note,
    _finite,
    _img,
    _metric_cell,
    _nan,
    _num,
    _params_block,
    _pct,
    _pct_cell,
    _pretrained_provenance,
    _provenance_block,
    _sci,
    _table,
    _tradeoff_png,
    metric_name,
    metric_units,
)

# ---- evaluation -------------------------------------------------------------------------

def _seed_values(doc: dict) -> dict[str, dict]:
    """Per scenario the seed's Table II values keyed by our like-for-like metric: the JSON's
    ``seed_change_pct``, else (paper protocol) `SEED_TABLE_II` through `report.SEED_KEY`."""
    from .protocols import SEED_TABLE_II
    from .report import SEED_KEY

    out = {}
    for n, sc in (doc.get("scenarios") or {}).items():
        seed = sc.get("seed_change_pct")
        if not seed and doc.get("protocol") == "paper" and n in SEED_TABLE_II:
            seed = {m: SEED_TABLE_II[n].get(k) for m, k in SEED_KEY.items()}
        out[n] = seed or {}
    return out


def _table_ii(doc: dict, rows, seed: dict | None, caption: str) -> str:
    """The Table II layout: a row per (metric, label) of `rows`, a column per scenario (ours,
    and the seed's where `seed` has values), % change vs passive."""
    scen = doc.get("scenarios") or {}
    names = list(scen)
    with_seed = seed is not None and any(_finite(v) for x in seed.values() for v in x.values())
    sub = ["ours", "seed"] if with_seed else ["ours"]
    head1 = "<tr><th rowspan=2>metric</th>" + "".join(
        f'<th colspan={len(sub)}>{_e(scen[n].get("label", n))}</th>' for n in names) + "</tr>"
    head2 = "<tr>" + "".join(f"<th>{s}</th>" for _ in names for s in sub) + "</tr>"
    body = []
    for key, label in rows:
        cells = []
        for n in names:
            cells.append(_pct_cell(((scen[n].get("metrics") or {}).get(key) or {})
                                   .get("change_pct")))
            if with_seed:
                v = seed[n].get(key)
                cells.append(f'<td class="num seed">{_pct(v) if _finite(v) else "—"}</td>')
        body.append(f"<tr><td>{_e(label)}</td>{''.join(cells)}</tr>")
    caption += "; seed = the seed paper's Table II" if with_seed else ""
    return (f'<table class="table2"><caption>{_e(caption)}</caption>'
            f"<thead>{head1}{head2}</thead><tbody>{''.join(body)}</tbody></table>")


def _wk_cells(doc: dict) -> tuple[list[str], list[float], list, list]:
    """The standard protocol's ISO cells as (classes, speeds, controller, passive) Wk-RMS
    [m/s²] per class (rows) and speed (columns); empty lists off that protocol."""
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
    ours = [[_nan(cells.get((c, v), (None, None))[0]) for v in speeds] for c in classes]
    ref = [[_nan(cells.get((c, v), (None, None))[1]) for v in speeds] for c in classes]
    return classes, speeds, ours, ref


def _wk_table(doc: dict) -> str:
    """The console's Wk-RMS grid: controller / passive (% change) per ISO class and speed."""
    from ..common.numbers import percent_change

    classes, speeds, ours, ref = _wk_cells(doc)
    if not classes or not speeds:
        return ""
    def cell(c: float, p: float) -> str:
        if not (_finite(c) and _finite(p)):
            return '<td class="num">—</td>'
        return f'<td class="num">{c:.3f} / {p:.3f} ({_pct(percent_change(c, p))})</td>'

    rows = [[f"<td>{_e(c)}</td>"] + [cell(ours[i][j], ref[i][j]) for j in range(len(speeds))]
            for i, c in enumerate(classes)]
    return _table(["class"] + [f"{_num(v)} m/s" for v in speeds], rows,
                  caption=f"Wk-weighted RMS a_w [m/s²], {doc.get('controller')} / passive "
                          "(% change)")


def _evaluation_tables(doc: dict) -> str:
    from .report import EXTRA_ROWS, TABLE_II_ROWS, TRUE_TIME_ROWS

    scen = doc.get("scenarios") or {}
    what = (f"{doc.get('controller')} vs passive, % change on the same roads (negative = "
            f"reduction), protocol {doc.get('protocol')}, K = {doc.get('k')}")
    out = ["<h3>Table II layout</h3>",
           _table_ii(doc, (*TABLE_II_ROWS, *EXTRA_ROWS), _seed_values(doc),
                     f"Table II, seed-sampled (ẍ_b at the instant each setting switches in, as "
                     f"the seed measures it: like for like with its numbers): {what}"),
           _table_ii(doc, TRUE_TIME_ROWS, None,
                     f"Table II in true time (ẍ_b on the integrator's grid, time averages): "
                     f"{what}")]
    units = metric_units(doc)
    for n, sc in scen.items():
        rows = [[_metric_cell(m), units.get(m, ""),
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
        corners = sc.get("corners") or {}
        if corners:
            out.append(_corner_table(
                [doc.get("controller", "controller"), "passive"],
                [{c: {m: v.get(side) for m, v in ms.items()} for c, ms in corners.items()}
                 for side in ("controller", "passive")],
                f"{sc.get('label', n)} ({n}): per corner, {doc.get('controller', 'controller')} "
                "and passive (the metrics above pool the corners)"))
    wk = _wk_table(doc)
    if wk:
        out += ["<h3>Wk-weighted RMS per ISO class and speed</h3>", wk]
    return "\n".join(out)


def _wk_png(doc: dict) -> bytes | None:
    from . import plots

    classes, speeds, ours, ref = _wk_cells(doc)
    if not classes or not speeds:
        return None
    import numpy as np

    return _draw(lambda path: plots.wk_rms_figure(classes, speeds, np.array(ours),
                                                  np.array(ref), path,
                                                  label=doc.get("controller", "controller")))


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
    out.append(_params_block(doc.get("params"), doc.get("vehicle")))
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

def _comparison_columns(doc: dict) -> tuple:
    """The console's absolute columns for the JSON's vehicle (`compare.standard_columns`:
    for a car also the seat a_w, We pitch (and roll) and the vibration total value)."""
    from ..vehicle.registry import VEHICLES
    from .compare import STANDARD_COLUMNS, standard_columns

    model = VEHICLES.get(str(doc.get("vehicle") or "quarter").strip().lower())
    return STANDARD_COLUMNS if model is None else standard_columns(model())


def _oracle_block(doc: dict) -> str:
    """The console's account of the road-aware optimum rows: per row and scenario the
    optimisation time, cache use and optimality evidence."""
    oracle = [c for c in doc.get("controllers") or [] if c.get("kind") == "oracle"]
    rows = []
    for c in oracle:
        info = c.get("info") or {}
        per = info.get("scenarios")
        for n, v in (per if isinstance(per, dict) else {}).items():
            if not isinstance(v, dict):
                continue
            rows.append([f"<td>{_e(c.get('name'))}</td>", f"<td>{_e(n)}</td>",
                         f"<td>{_e(info.get('optimised_column', ''))}</td>",
                         f'<td class="num">{_num(v.get("seconds"))}</td>',
                         "yes" if v.get("cached") else "no"]
                        + [f'<td class="num">{_sci(v.get(k))}</td>'
                           for k in ("start_gap_median", "start_gap_max",
                                     "projected_gradient_median", "projected_gradient_max")])
    if not rows:
        return ""
    return ("<h3>Road-aware optimum (best found)</h3>" + _table(
        ["row", "scenario", "optimised column", "time [s]", "cached",
         "start spread, median [rel.]", "start spread, max [rel.]", "|projected gradient|∞, "
         "median", "|projected gradient|∞, max"], rows,
        caption="Per scenario: optimisation time, the spread of the optimised starts' results "
                "over roads and the projected-gradient ∞-norm (per unit of the scaled setting)"))


def _heading_cell(m: str, unit: str) -> str:
    """A column heading: the metric's name (its key on hover) and the unit shown."""
    return f'<span title="{_e(m)}">{_e(metric_name(m))}</span> [{_e(unit)}]'


def _comparison_section(src: Source) -> str:
    from .compare import PAPER_COLUMNS
    from .protocols import SEED_TABLE_II
    from .report import SEED_KEY

    doc = src.doc
    scen = doc.get("scenarios") or {}
    kinds = {c.get("name"): c.get("kind", "") for c in doc.get("controllers") or []}
    names = list(kinds) or sorted({r for sc in scen.values() for r in (sc.get("rows") or {})})
    out = [f"<p>{len(names)} controllers on the <b>{_e(doc.get('protocol'))}</b> protocol, "
           f"K = {_e(doc.get('k'))} runs per scenario, on the same roads. The seed's four "
           "metrics are % change against passive (negative = reduction), ẍ_b in true time and "
           "seed-sampled (as the seed's Table II); the standard metrics are absolute, in true "
           "time. Oracle rows are the road-aware optimum (each road optimised with the road "
           "known; the best found, not a limit), not controllers.</p>"]
    columns = _comparison_columns(doc)
    if len(columns) > len(_comparison_columns({})):
        out.append("<p>Car: ẋ_b, ẍ_b, Wk a_w and VDV are the body's heave at the centre of "
                   "gravity; deflection and tyre load pooled over the corners (each per "
                   "corner below each table).</p>")
    paper_head = ["controller", "kind"] + [_heading_cell(m, "%") for m, _ in PAPER_COLUMNS]
    std_head = ["controller", "kind"] + [_heading_cell(m, u) for m, _, _, u in columns]
    for n, sc in scen.items():
        paper_rows, std_rows = [], []
        for name in names:
            r = (sc.get("rows") or {}).get(name)
            if r is None:
                continue
            ch, met = r.get("change_pct") or {}, r.get("metrics") or {}
            first = (f'<td class="name">{_e(name)}</td>'
                     f"<td>{_e(kinds.get(name, ''))}</td>")
            cls = ' class="limit"' if kinds.get(name) == "oracle" else ""
            paper_rows.append(f"<tr{cls}>{first}"
                              + "".join(_pct_cell(ch.get(m)) for m, _ in PAPER_COLUMNS)
                              + "</tr>")
            std_rows.append(f"<tr{cls}>{first}" + "".join(
                f'<td class="num">{_num(met.get(m), s)}</td>' for m, _, s, _ in columns)
                + "</tr>")
        if doc.get("protocol") == "paper" and n in SEED_TABLE_II:
            cells = ['<td class="name">seed\'s Table II (DDPG)</td>', "<td>paper</td>"]
            for m, _ in PAPER_COLUMNS:       # the seed samples ẍ_b: its values sit under s:
                v = SEED_TABLE_II[n].get(SEED_KEY.get(m, ""))
                cells.append(f'<td class="num seed">{_pct(v) if _finite(v) else "—"}</td>')
            paper_rows.append(f"<tr>{''.join(cells)}</tr>")
        cap = (f"{sc.get('label', n)} ({n}): {_num(sc.get('speed'))} m/s, {sc.get('steps')} "
               f"steps of {_num(sc.get('dt'))} s, {sc.get('substeps')} road sample(s) per step, "
               f"K = {sc.get('k')}")
        out.append(f"<h3>{_e(sc.get('label', n))}</h3>")
        for what, head, rows in (("the seed's metrics, % change vs passive", paper_head,
                                  paper_rows),
                                 ("standard metrics, absolute", std_head, std_rows)):
            out.append(f'<table class="comparison"><caption>{_e(cap)}; {_e(what)}</caption>'
                       "<thead><tr>" + "".join(f"<th>{h}</th>" for h in head)
                       + f"</tr></thead><tbody>{''.join(rows)}</tbody></table>")
        with_corners = [name for name in names
                        if ((sc.get("rows") or {}).get(name) or {}).get("corners")]
        if with_corners:
            out.append(_corner_table(with_corners,
                                     [sc["rows"][name]["corners"] for name in with_corners],
                                     f"{sc.get('label', n)} ({n}): per corner, every "
                                     "controller"))
    out.append(_oracle_block(doc))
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
    out.append(_params_block(doc.get("params"), doc.get("vehicle")))
    out.append(_definitions_block(doc.get("definitions")))
    extra = [("protocol", doc.get("protocol")), ("runs per scenario K", doc.get("k"))]
    for c in doc.get("controllers") or []:
        info = {k: v for k, v in (c.get("info") or {}).items() if k != "scenarios"}
        if info:
            extra.append((f"controller {c.get('name')}", json.dumps(info, sort_keys=True)))
    out.append(_provenance_block(src, extra))
    return "\n".join(out)
