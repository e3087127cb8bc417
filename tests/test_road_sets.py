"""Road sets of the evaluation protocols (`roads.seeds.road_set_base`): the protocols' own
set ("test") unchanged, held-out sets disjoint from it and from every training, validation
and tuning seed, and bad names refused in one line."""

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.evaluation.defaults import MAX_K
from suspensionlab.evaluation.protocols import (
    STANDARD_CLASSES,
    STANDARD_SEED_OFFSET,
    paper_scenarios,
    robustness_scenarios,
    scenarios,
    standard_scenarios,
)
from suspensionlab.roads.seeds import (
    EVALUATION_SEED_BASE,
    RESERVED,
    ROAD_SET_SPAN,
    ROAD_SETS,
    road_set_base,
)


def _seeds(scs):
    return {s for sc in scs for s in (sc.seeds or ())}


def test_a_protocols_offsets_and_k_fit_in_one_span():
    assert STANDARD_SEED_OFFSET + 1000 * len(STANDARD_CLASSES) + MAX_K <= ROAD_SET_SPAN


def test_named_sets_are_disjoint_and_outside_the_reserved_ranges():
    spans = sorted((b, b + ROAD_SET_SPAN) for b in ROAD_SETS.values())
    for (_, hi), (lo, _) in zip(spans, spans[1:], strict=False):
        assert hi <= lo
    for b in ROAD_SETS.values():
        for lo, hi in RESERVED:
            assert b + ROAD_SET_SPAN <= lo or hi <= b
    assert ROAD_SETS["test"] == EVALUATION_SEED_BASE


def test_the_test_set_is_the_protocols_own():
    """The default set's seeds are the ones every table was measured on."""
    assert [sc.seeds for sc in paper_scenarios(3) if sc.seeds] == [(2_000_000, 2_000_001,
                                                                      2_000_002)]
    iso = [sc for sc in standard_scenarios(2) if sc.seeds]
    assert iso[0].seeds == (2_100_000, 2_100_001) and iso[-1].seeds == (2_104_000, 2_104_001)
    assert _seeds(scenarios("standard", 2)) == _seeds(scenarios("standard", 2, "test"))


@pytest.mark.parametrize("name", [n for n in ROAD_SETS if n != "test"])
def test_a_fresh_set_draws_other_roads(name):
    base = ROAD_SETS[name]
    test, fresh = paper_scenarios(2), paper_scenarios(2, name)
    assert _seeds(fresh) == {base, base + 1}
    a = next(sc for sc in test if sc.name == "iso_E").roads[0].height
    b = next(sc for sc in fresh if sc.name == "iso_E").roads[0].height
    assert a.shape == b.shape and not np.allclose(a, b)
    std = _seeds(standard_scenarios(2, name))
    assert std and all(base <= s < base + ROAD_SET_SPAN for s in std)
    assert not std & _seeds(standard_scenarios(2))
    assert _seeds(robustness_scenarios(2, name)) <= std | {base, base + 1}


def test_a_seed_base_is_a_road_set():
    assert road_set_base(9_000_000) == road_set_base("9000000") == 9_000_000
    assert _seeds(paper_scenarios(1, 9_000_000)) == {9_000_000}


@pytest.mark.parametrize("bad", ["fresh-9", "-5", "1.5e6", "", "0", "1500000", "2999999",
                                 str(2**63)])
def test_bad_road_sets_are_refused_in_one_line(bad):
    with pytest.raises(InputError) as e:
        road_set_base(bad)
    assert "\n" not in str(e.value) and "roads" in str(e.value)


def test_evaluate_runs_on_the_road_set_asked_for():
    from suspensionlab.controllers.registry import make_controller
    from suspensionlab.evaluation.runner import evaluate

    r = evaluate(make_controller("skyhook"), "paper", k=1, roads="fresh-2")
    assert r["iso_E"].scenario.seeds == (ROAD_SETS["fresh-2"],)
    assert r["iso_E"].passive_record is not None


def test_the_cli_takes_a_road_set_and_records_it(tmp_path):
    import json

    from suspensionlab import cli

    out = tmp_path / "e.json"
    assert cli.main(["evaluate", "--controller", "skyhook", "--k", "1", "--road-set",
                     "fresh-3", "--json", str(out), "--quiet"]) == 0
    doc = json.loads(out.read_text())
    assert doc["road_set"] == "fresh-3"
    assert doc["scenarios"]["iso_E"]["seeds"] == [ROAD_SETS["fresh-3"]]


@pytest.mark.parametrize("command", ["evaluate", "compare"])
def test_a_bad_road_set_is_one_line_before_any_work(command, capsys):
    from suspensionlab import cli

    assert cli.main([command, "--road-set", "1500000", "--k", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--road-set" in err[0]
