"""A light start: what ``import suspensionlab`` and every ``--help`` import, and how the
Gymnasium ids get registered without importing Gymnasium early.

Each check runs in a fresh interpreter and looks at ``sys.modules`` at its end: a test of
the import list, not of time (benchmarks/bench_start.py times it).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from suspensionlab.cli import build_parser
from suspensionlab.envs.registration import ENV_IDS

HEAVY = ("gymnasium", "numba", "scipy", "torch", "matplotlib")
"""Packages that the start must not import (0.3–2 s each on a 2-core machine)."""
COMMANDS = ("simulate", "evaluate", "reproduce", "train", "compare", "frontier", "export",
            "report", "sweep")
"""Every command of the CLI (pinned to the parser below, so a new one is covered)."""

_REPORT = ("\nimport sys as _sys\n"
           f"print('HEAVY:' + ','.join(sorted({{m.split('.')[0] for m in _sys.modules}} "
           f"& set({HEAVY!r}))))\n")


def _heavy_after(code: str) -> list[str]:
    """The `HEAVY` packages in ``sys.modules`` after running `code` in a new interpreter."""
    out = subprocess.run([sys.executable, "-c", code + _REPORT], capture_output=True,
                         text=True, check=True).stdout
    line = [ln for ln in out.splitlines() if ln.startswith("HEAVY:")][-1]
    return [m for m in line.removeprefix("HEAVY:").split(",") if m]


def _cli(argv: list[str]) -> str:
    """Code that runs ``suspensionlab ARGV`` in-process (the help text swallowed)."""
    return ("import contextlib, io\n"
            "from suspensionlab.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n"
            f"        main({argv!r})\n"
            "    except SystemExit:\n"
            "        pass\n")


def test_the_command_list_is_the_parsers():
    _, runners = build_parser(None, everything=False)
    assert tuple(runners) == COMMANDS


def test_import_suspensionlab_is_light():
    assert _heavy_after("import suspensionlab\nsuspensionlab.__version__") == []


def test_top_level_help_is_light():
    assert _heavy_after(_cli(["--help"])) == []


@pytest.mark.parametrize("command", COMMANDS)
def test_command_help_is_light(command):
    assert _heavy_after(_cli([command, "--help"])) == []


def test_main_with_argv_leaves_the_collector_alone(capsys):
    import gc

    from suspensionlab.cli import main

    before = gc.get_freeze_count()
    assert main(["--help"]) == 0                 # --help returns its status, no SystemExit
    assert main(["report", "/nonexistent/evaluation.json", "--out", "/nonexistent/r.html"]) == 2
    assert gc.get_freeze_count() == before


def test_main_as_the_program_freezes_the_collector():
    code = ("import gc, sys\n"
            "sys.argv = ['suspensionlab', 'report', '/nonexistent/e.json',\n"
            "            '--out', '/nonexistent/r.html']\n"
            "from suspensionlab.cli import main\n"
            "status = main()\n"
            "print(status, gc.get_freeze_count() > 0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.split() == ["2", "True"]


def test_top_level_help_names_every_command():
    parser, runners = build_parser(None, everything=False)
    text = " ".join(parser.format_help().split())
    assert f"{len(runners)} commands ({', '.join(runners)})" in text


def test_the_light_name_lists_are_the_registrys():
    from suspensionlab.controllers import names, registry

    assert tuple(registry.LAWS) == (*names.CLASSIC_NAMES, *names.PREVIEW_NAMES,
                                    *names.CAR_NAMES)
    assert registry.CONTROLLER_NAMES is names.CONTROLLER_NAMES


def test_the_light_protocol_constants_are_the_evaluations():
    from suspensionlab.evaluation import compare, defaults, protocols

    assert protocols.ALL_PROTOCOLS is defaults.ALL_PROTOCOLS
    assert protocols.DEFAULT_K is defaults.DEFAULT_K and protocols.MAX_K == defaults.MAX_K
    assert compare.DEFAULT_ORACLE_OBJECTIVES is defaults.DEFAULT_ORACLE_OBJECTIVES


_MAKE_ALL = ("import gymnasium as gym\n"
             f"ids = {sorted(ENV_IDS)!r}\n"
             "missing = [i for i in ids if i not in gym.registry]\n"
             "assert not missing, missing\n"
             "env = gym.make('suspensionlab/QuarterCarPaper-v0')\n"
             "assert type(env.unwrapped).__name__ == 'SuspensionEnv'\n"
             "vec = gym.make_vec('suspensionlab/QuarterCar-v0', num_envs=2)\n"
             "assert type(vec).__name__ == 'SuspensionVectorEnv'\n")


@pytest.mark.parametrize("first", ["import suspensionlab", "import suspensionlab.envs",
                                   "import gymnasium\nimport suspensionlab"],
                         ids=["package-then-gymnasium", "envs-then-gymnasium",
                              "gymnasium-then-package"])
def test_the_ids_are_registered_whichever_is_imported_first(first):
    assert "gymnasium" in _heavy_after(first + "\n" + _MAKE_ALL)


def test_gymnasium_module_prefix_needs_no_import_of_ours():
    code = ("import gymnasium as gym\n"
            "env = gym.make('suspensionlab:suspensionlab/QuarterCar-v0')\n"
            "assert type(env.unwrapped).__name__ == 'SuspensionEnv'\n")
    _heavy_after(code)


def test_the_import_hook_is_one_shot():
    code = ("import sys\n"
            "import suspensionlab, suspensionlab.envs\n"
            "from suspensionlab.envs.registration import _RegisterOnImport, "
            "register_when_imported\n"
            "register_when_imported()\n"
            "hooks = lambda: sum(isinstance(f, _RegisterOnImport) for f in sys.meta_path)\n"
            "assert hooks() == 1, hooks()\n"
            "assert 'gymnasium' not in sys.modules\n"
            "import gymnasium\n"
            "assert hooks() == 0, hooks()\n"
            "assert 'exec_module' not in vars(gymnasium.__spec__.loader)\n"
            "register_when_imported()\n"
            "assert hooks() == 0\n")
    _heavy_after(code)


def test_a_failing_registration_warns_and_leaves_gymnasium_importable():
    code = ("import warnings\n"
            "import suspensionlab.envs.registration as reg\n"
            "def boom():\n"
            "    raise RuntimeError('boom')\n"
            "reg.register_envs = boom\n"
            "with warnings.catch_warnings(record=True) as seen:\n"
            "    warnings.simplefilter('always')\n"
            "    import gymnasium\n"
            "assert gymnasium.make is not None\n"
            "assert any('boom' in str(w.message) for w in seen), seen\n")
    _heavy_after(code)


def test_the_fft_length_is_scipys():
    scipy_fft = pytest.importorskip("scipy.fft")
    from suspensionlab.rollout.iso2631 import _next_fast_len

    rng = np.random.default_rng(0)
    sizes = [*range(1, 5000), *rng.integers(5000, 10**9, 500).tolist()]
    assert [_next_fast_len(n) for n in sizes] == [
        int(scipy_fft.next_fast_len(n, real=True)) for n in sizes]


# --------------------------------------------------------------------------- reproduce's path
# Its shortcuts (scenarios batched side by side, one figure redrawn) must change nothing.

def _paper_jobs(k: int = 3):
    from suspensionlab.controllers import Passive, Skyhook
    from suspensionlab.controllers.policy import load_policy
    from suspensionlab.evaluation.protocols import scenarios

    scs = scenarios("paper", k)
    policy = load_policy("pretrained")
    jobs = [(Passive(), sc, None) for sc in scs] + [(policy, sc, None) for sc in scs]
    return jobs + [(Skyhook(), scs[0], np.random.default_rng(0))]     # not stateless: alone


def test_batched_scenarios_are_the_scenarios_run_one_by_one():
    from suspensionlab.evaluation.protocols import _batch_key, run_scenario, run_scenarios

    jobs = _paper_jobs()
    assert len({_batch_key(c, sc) for c, sc, _ in jobs[:6]}) == 1      # one batch of six
    assert _batch_key(*jobs[6][:2]) is None
    done = []
    got = run_scenarios(jobs, done=lambda n, label: done.append(n))
    assert sorted(done) == [1, 6]
    for (controller, sc, rng), rec in zip(jobs, got, strict=True):
        ref = run_scenario(controller, sc, None, rng)
        assert rec.names == ref.names and rec.dt == ref.dt
        np.testing.assert_array_equal(rec.t, ref.t)
        np.testing.assert_array_equal(rec.rewards, ref.rewards)
        assert set(rec.signals) == set(ref.signals)
        for name, value in ref.signals.items():
            assert rec.signals[name].flags.c_contiguous
            assert rec.signals[name].dtype == value.dtype
            np.testing.assert_array_equal(rec.signals[name], value, err_msg=name)


def _six_panel_reference(records, labels, path, title, params):
    """The six-panel figure drawn the plain way: a new figure, ``savefig`` (matplotlib's own
    PNG writer), nothing reused."""
    import matplotlib.pyplot as plt

    from suspensionlab.evaluation import plots

    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True, dpi=plots.SIX_PANEL_DPI)
    ax = axes.ravel()
    ax[0].plot(records[0].t, records[0].x_r[0], color="0.3")
    ax[0].set_ylabel("road $x_r$ [m]")
    panels = [(1, "x_b", "body displacement $x_b$ [m]", 0.0),
              (2, "v_b", "body velocity $\\dot x_b$ [m/s]", 0.0),
              (3, "a_b", "body acceleration $\\ddot x_b$ [m/s²]", 0.0),
              (4, "c_a", "damping $c_b + c_a$ [N·s/m]", params.c_b),
              (5, "k_a", "stiffness $k_b + k_a$ [N/m]", params.k_b)]
    for rec, label in zip(records, labels, strict=True):
        for i, key, _, offset in panels:
            ax[i].plot(rec.t, getattr(rec, key)[0] + offset, label=label, lw=1.0)
    for i, _, ylabel, _ in panels:
        ax[i].set_ylabel(ylabel)
    for a in ax:
        a.grid(alpha=0.3)
    ax[1].legend(loc="best")
    ax[4].set_xlabel("time [s]")
    ax[5].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=plots.SIX_PANEL_DPI)
    plt.close(fig)


def test_six_panels_draws_the_plain_figure(tmp_path):
    from PIL import Image

    from suspensionlab.evaluation import plots
    from suspensionlab.evaluation.protocols import run_scenarios
    from suspensionlab.vehicle import PAPER

    jobs = _paper_jobs(k=1)
    recs = run_scenarios(jobs[:6])
    titles = ["scenario 0", "scenario 1", ""]          # a title, the same again, none
    figures = [([recs[i], recs[i + 3]], ["passive", "pretrained"], tmp_path / f"a{i}.png",
                titles[i]) for i in range(3)]
    figures.append(([recs[2]], ["passive"], tmp_path / "a3.png", "one record"))
    plots.six_panels(figures)
    for i, (records, labels, path, title) in enumerate(figures):
        _six_panel_reference(records, labels, tmp_path / f"b{i}.png", title, PAPER)
        a, b = (np.asarray(Image.open(p).convert("RGBA")) for p in (path, tmp_path / f"b{i}.png"))
        assert a.shape == (960, 1320, 4)
        np.testing.assert_array_equal(a, b, err_msg=str(path))


def test_every_command_module_is_in_the_entry_points_list():
    """A module of `commands/` with a ``COMMANDS`` table is a command the CLI must list."""
    import pkgutil

    from suspensionlab import commands
    from suspensionlab.cli import COMMAND_MODULES

    found = set()
    for info in pkgutil.iter_modules(commands.__path__):
        text = (Path(commands.__path__[0]) / f"{info.name}.py").read_text()
        if "\nCOMMANDS" in text:
            found.add(f"suspensionlab.commands.{info.name}")
    assert found == set(COMMAND_MODULES)
    assert len(COMMAND_MODULES) == len(set(COMMAND_MODULES))
