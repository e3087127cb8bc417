"""`suspensionlab evaluate` / `reproduce` end to end, and the JSON against the documented keys.

The key table lives in docs/formats.md, the metrics table in docs/guide/evaluation.md
(they moved there from README.md).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from suspensionlab import __version__, cli
from suspensionlab.evaluation.metrics import METRICS

REPO = Path(__file__).resolve().parents[1]
KEYS_DOC = ("docs/formats.md", "Evaluation JSON")
OPTIONAL_KEYS = {"vehicle_fmu.<field>"}
"""Documented keys that only some results have (a vehicle FMU's paths)."""
"""Where the evaluation JSON's key table lives: (file, section heading)."""
METRICS_DOC = ("docs/guide/evaluation.md", "Metrics")
"""Where the metrics table lives."""


def doc_tables(path: str, section: str) -> dict[str, set[str]]:
    """{first header cell: the `key`s of its first column} of the tables in a "## section"."""
    text = (REPO / path).read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(section)}\s*$(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert m, f"{path} has no '## {section}' section"
    tables: dict[str, set[str]] = {}
    header = None
    for line in m.group(1).splitlines():
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if header is None:
            header = cells[0]
            tables[header] = set()
        elif not set(cells[0]) <= set("-: "):
            name = re.fullmatch(r"`([^`]+)`", cells[0])
            assert name, f"{path}: table row without a `key` in its first cell: {line}"
            tables[header].add(name.group(1))
    return tables


def documented_keys() -> tuple[set[str], set[str]]:
    """(key patterns, metric names) from the docs' evaluation JSON and metrics tables."""
    return doc_tables(*KEYS_DOC)["key"], doc_tables(*METRICS_DOC)["metric"]


def leaf_paths(doc, prefix=""):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from leaf_paths(v, f"{prefix}.{k}" if prefix else k)
    else:
        yield prefix


def matches(path: str, pattern: str) -> bool:
    p, q = path.split("."), pattern.split(".")
    return len(p) == len(q) and all(b.startswith("<") or a == b for a, b in zip(p, q, strict=True))


def check_against_docs(doc: dict) -> None:
    patterns, metric_names = documented_keys()
    leaves = list(leaf_paths(doc))
    unmatched = [p for p in leaves if not any(matches(p, q) for q in patterns)]
    assert not unmatched, f"JSON keys not documented in {KEYS_DOC[0]}: {unmatched[:5]}"
    unused = [q for q in patterns if q not in OPTIONAL_KEYS
              and not any(matches(p, q) for p in leaves)]
    assert not unused, f"{KEYS_DOC[0]} documents keys the JSON lacks: {unused}"
    assert metric_names == set(METRICS)
    for sc in doc["scenarios"].values():
        assert set(sc["metrics"]) == metric_names
    assert set(doc["definitions"]["metrics"]) == metric_names


def test_evaluate_passive_end_to_end(tmp_path, capsys):
    out, figs = tmp_path / "e.json", tmp_path / "figs"
    assert cli.main(["evaluate", "--controller", "passive", "--protocol", "paper", "--k", "2",
                     "--json", str(out), "--figures", str(figs)]) == 0
    text = capsys.readouterr().out
    assert "Table II" in text and "-44.40" in text and "Wk-weighted RMS" in text
    doc = json.loads(out.read_text(encoding="utf-8"))
    check_against_docs(doc)
    assert (doc["format"], doc["protocol"], doc["k"], doc["suspensionlab_version"]) == (
        "suspensionlab-evaluation", "paper", 2, __version__)
    assert list(doc["scenarios"]) == ["hump", "multihump", "iso_E"]
    assert doc["scenarios"]["iso_E"]["seeds"] == [2_000_000, 2_000_001]
    for sc in doc["scenarios"].values():
        assert all(m["change_pct"] == 0.0 for m in sc["metrics"].values())
        assert Path(sc["figure"]).is_file() and Path(sc["figure"]).stat().st_size > 10_000
    assert doc["scenarios"]["hump"]["seed_change_pct"]["mean_abs_v_b"] == -44.40
    assert doc["scenarios"]["hump"]["settling"]["change_pct"] == [0.0]
    assert sorted(p.name for p in figs.iterdir()) == ["hump.png", "iso_E.png", "multihump.png"]


def test_reproduce_writes_table_json_and_figures(tmp_path, capsys):
    assert cli.main(["reproduce", "--out", str(tmp_path / "results"), "--k", "1"]) == 0
    captured = capsys.readouterr()
    doc = json.loads((tmp_path / "results" / "evaluation_paper.json").read_text())
    check_against_docs(doc)
    if doc["policy"] == "passive":                 # no pretrained policy shipped yet
        assert "NOTICE" in captured.err and "NOTICE" in captured.out
    assert "Table II" in captured.out and "reproduce finished" in captured.out
    assert len(list((tmp_path / "results" / "figures").glob("*.png"))) == 3


def test_evaluate_authors_pt_end_to_end(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    gen = torch.Generator().manual_seed(5)
    shapes = {"hidden1.weight": (16, 6), "hidden1.bias": (16,), "hidden2.weight": (16, 16),
              "hidden2.bias": (16,), "output.weight": (2, 16), "output.bias": (2,)}
    torch.save({k: 0.3 * torch.randn(s, generator=gen) for k, s in shapes.items()},
               tmp_path / "actor.pt")
    out = tmp_path / "a.json"
    assert cli.main(["evaluate", "--controller", str(tmp_path / "actor.pt"), "--k", "1",
                     "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["controller"] == "actor" and doc["scenarios"]["hump"]["figure"] is None
    changes = [m["change_pct"] for m in doc["scenarios"]["iso_E"]["metrics"].values()]
    assert any(c not in (0.0, None) for c in changes)


@pytest.mark.parametrize("argv, message", [
    (["evaluate", "--controller", "missing.safetensors"], "not found"),
    (["evaluate", "--controller", "passive", "--k", "0"], "--k"),
    (["evaluate", "--controller", "BAD_PT"], "missing keys"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, message):
    if "BAD_PT" in argv:
        torch = pytest.importorskip("torch")
        torch.save({"fc.weight": torch.zeros(2, 6)}, tmp_path / "bad.pt")
        argv = [str(tmp_path / "bad.pt") if a == "BAD_PT" else a for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("suspensionlab evaluate:")
