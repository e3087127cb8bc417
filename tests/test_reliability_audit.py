"""The hostile-user audit in the suite: bad input to every command, one row per case.

Each case runs the CLI's `main` in this process and must give exit 2, one line on stderr
that starts ``suspensionlab <command>: error:`` and holds the row's needle (the option,
or the file and field, that the user wrote), nothing on stdout, no folder left behind,
within `LIMIT_S` (a hang is a failure, not a stuck suite). The rows are generated per
command from the audit's classes:

- ``path``: output paths that cannot be written (empty, a NUL byte, a file's child, a
  folder for a file, a file for a folder, a named pipe with no reader);
- ``read``: input files that are not what they must be (missing, a folder, a named pipe,
  a device, empty, random bytes, JSON of the right kind with wrong types, deep nesting);
- ``value``: values out of range (NaN, infinity, negative, zero, huge, seeds beyond
  2**63 − 1, implausible physics, thread and CPU counts beyond the machine) and
  problems too big for memory, estimated before any work;
- ``parse``: values argparse refuses (a bad type or choice, an unknown option): one line
  without the usage block.

`COUNTS` tallies the rows per command and class (the issue's note reports them).
"""

from __future__ import annotations

import collections
import copy
import json
import os
import time
from pathlib import Path

import pytest

from deadline import within
from suspensionlab.cli import main
from suspensionlab.common import limits

GIB = 2**30
LIMIT_S = 60.0
"""Longest a refusal may take in this process (a machine shared by a suite: generous)."""

EVAL = {"format": "suspensionlab-evaluation", "format_version": 2, "protocol": "paper",
        "controller": "passive", "policy": "passive", "k": 1,
        "params": {"m_b": 450.0}, "definitions": {"comfort_scale": [[0.0, 0.315, "not"]],
                                                  "metrics": {"mean_abs_v_b": {"unit": "m/s"}}},
        "scenarios": {"hump": {"label": "single hump", "speed": 1.0, "dt": 0.01, "steps": 10,
                               "k": 1, "seeds": None,
                               "metrics": {"mean_abs_v_b": {"controller": 1.0, "passive": 1.0,
                                                            "change_pct": 0.0}},
                               "comfort": {"controller": "a", "passive": "b"},
                               "settling": {"humps": [[0, 1, 2]], "controller_s": [1.0],
                                            "passive_s": [1.0], "change_pct": [0.0]},
                               "figure": None}}}
COMP = {"format": "suspensionlab-comparison", "format_version": 2, "protocol": "paper", "k": 1,
        "controllers": [{"name": "passive", "kind": "passive", "info": {}}],
        "scenarios": {"hump": {"label": "single hump", "speed": 1.0, "rows": {"passive": {
            "metrics": {"mean_abs_v_b": 1.0}, "change_pct": {"mean_abs_v_b": 0.0}}}}}}


def _variant(doc: dict, path: tuple, value) -> dict:
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


REPORT_VARIANTS = {                 # file name → (document, the field the message names)
    "scen_list": (_variant(EVAL, ("scenarios",), [1, 2]), "scenarios = "),
    "scen_str": (_variant(EVAL, ("scenarios", "hump"), "x"), "scenarios.hump = 'x'"),
    "metrics_str": (_variant(EVAL, ("scenarios", "hump", "metrics"), "abc"),
                    "scenarios.hump.metrics = 'abc'"),
    "cell_str": (_variant(EVAL, ("scenarios", "hump", "metrics", "mean_abs_v_b"), "x"),
                 "scenarios.hump.metrics.mean_abs_v_b = 'x'"),
    "change_str": (_variant(EVAL, ("scenarios", "hump", "metrics", "mean_abs_v_b",
                                   "change_pct"), "x"), "change_pct = 'x'"),
    "settling_short": (_variant(EVAL, ("scenarios", "hump", "settling", "controller_s"), []),
                       "settling.controller_s"),
    "settling_str": (_variant(EVAL, ("scenarios", "hump", "settling", "passive_s"), "1"),
                     "settling.passive_s = '1'"),
    "params_list": (_variant(EVAL, ("params",), [1, 2]), "params = "),
    "defs_list": (_variant(EVAL, ("definitions",), [1]), "definitions = "),
    "scale_row": (_variant(EVAL, ("definitions", "comfort_scale"), [[1]]),
                  "definitions.comfort_scale[0]"),
    "comfort_list": (_variant(EVAL, ("scenarios", "hump", "comfort"), [1]),
                     "scenarios.hump.comfort = "),
    "seeds_int": (_variant(EVAL, ("scenarios", "hump", "seeds"), 5), "scenarios.hump.seeds = 5"),
    "speed_str": (_variant(EVAL, ("scenarios", "hump", "speed"), "fast"),
                  "scenarios.hump.speed = 'fast'"),
    "figure_int": (_variant(EVAL, ("scenarios", "hump", "figure"), 5),
                   "scenarios.hump.figure = 5"),
    "k_str": (_variant(EVAL, ("k",), "one"), "k = 'one'"),
    "controller_list": (_variant(EVAL, ("controller",), ["a"]), "controller = "),
    "c_controllers_obj": (_variant(COMP, ("controllers",), {"a": 1}), "controllers = "),
    "c_controller_int": (_variant(COMP, ("controllers",), [5]), "controllers[0] = 5"),
    "c_name_missing": (_variant(COMP, ("controllers",), [{"kind": "x"}]),
                       "controllers[0].name: missing"),
    "c_info_list": (_variant(COMP, ("controllers", 0, "info"), [1]), "controllers[0].info = "),
    "c_rows_list": (_variant(COMP, ("scenarios", "hump", "rows"), [1]),
                    "scenarios.hump.rows = "),
    "c_metric_str": (_variant(COMP, ("scenarios", "hump", "rows", "passive", "metrics"),
                              {"mean_abs_v_b": "x"}), "rows.passive.metrics.mean_abs_v_b = 'x'"),
    "c_scenarios_missing": ({k: v for k, v in COMP.items() if k != "scenarios"},
                            "scenarios: missing"),
}

SWEEP_HEAD = '[sweep]\nname = "x"\ntrainer = "ddpg"\npreset = "fast"\n'
SWEEP_FILES = {                     # file name → (text, the field the message names)
    "k_big": (SWEEP_HEAD + "[space]\nseed = [0]\n[evaluation]\nk = 100000\n",
              "evaluation.k = 100000"),
    "select_metric": (SWEEP_HEAD + '[space]\nseed = [0]\n[evaluation]\nselect = '
                      '"iso_E.mean_abs_vb"\n', "evaluation.select = 'iso_E.mean_abs_vb'"),
    "select_scenario": (SWEEP_HEAD + '[space]\nseed = [0]\n[evaluation]\nselect = '
                        '"iso_Z.mean_abs_v_b"\n', "evaluation.select = 'iso_Z.mean_abs_v_b'"),
    "cpus": (SWEEP_HEAD + "[space]\nseed = [0]\n[resources]\ncpus_per_trial = 64\n",
             "resources.cpus_per_trial = 64"),
    "set_type": (SWEEP_HEAD + '[space]\nseed = [0]\n[set]\ngamma = "abc"\n',
                 "[set]: gamma = 'abc'"),
    "space_type": (SWEEP_HEAD + '[space]\ngamma = [0.9, "abc"]\n',
                   "[space] trial t0001 (gamma=abc): gamma = 'abc'"),
    "threads": (SWEEP_HEAD + "[space]\nseed = [0]\n[set]\ntorch_threads = 100000\n",
                "torch_threads = 100000"),
    "validation": (SWEEP_HEAD + "[space]\nseed = [0]\n[set]\nvalidation_roads = 100000000\n",
                   "validation_roads = 100000000"),
    "seed_big": (SWEEP_HEAD.replace('preset = "fast"\n', 'preset = "fast"\nseed = '
                                    f'{2**63}\n') + "[space]\nseed = [0]\n",
                 f"sweep.seed = {2**63}"),
    "grid_huge": (SWEEP_HEAD + "[space]\n" + "\n".join(
        f"{name} = [{', '.join(str(1e-4 + i * 1e-9) for i in range(1600))}]"
        for name in ("actor_lr", "critic_lr", "tau")) + "\n", "4.096e+09 trials"),
    "samples_huge": (SWEEP_HEAD.replace('preset = "fast"\n', 'preset = "fast"\nsearch = '
                                        '"random"\nsamples = 1000000000000\n')
                     + "[space]\nseed = [0]\n", "1e+12 trials"),
    "not_toml": ("[sweep\n", "not a valid TOML file"),
    "unknown_section": ("[sweeps]\n", "section = 'sweeps'"),
    "empty": ("", "space = {}"),
}

SAVED_SPECS = {                     # sweep folder → (sweep.json content, needle)
    "sw_corrupt": ('{"name": ', "not valid JSON"),
    "sw_empty": ("", "empty"),
    "sw_list": ("[1, 2]", "a JSON list"),
    "sw_unknown": ('{"name": "x", "bogus": 1}', "bogus"),
    "sw_k": (None, "evaluation.k = 'ten'"),
    "sw_deep": ("[" * 100_000 + "]" * 100_000, "sweep.json"),
}


def _ws_files(root: Path) -> None:
    """The work folder's bad inputs."""
    (root / "afile").write_text("x")
    (root / "adir").mkdir()
    (root / "empty.csv").write_text("")
    (root / "bytes.csv").write_bytes(os.urandom(200))
    (root / "bytes.json").write_bytes(b"\xff\xfe" + os.urandom(100))
    (root / "empty.json").write_text("")
    (root / "list.json").write_text("[1, 2]")
    (root / "deep.json").write_text("[" * 200_000 + "]" * 200_000)
    (root / "deep150.json").write_text("[" * 150 + "]" * 150)
    (root / "policy_dir.safetensors").mkdir()
    (root / "bytes.safetensors").write_bytes(os.urandom(300))
    (root / "empty.safetensors").write_bytes(b"")
    (root / "bytes.pt").write_bytes(os.urandom(300))
    for name, (doc, _) in REPORT_VARIANTS.items():
        (root / f"{name}.json").write_text(json.dumps(doc))
    for name, (text, _) in SWEEP_FILES.items():
        (root / f"{name}.toml").write_text(text)
    from suspensionlab.sweep.spec import parse_spec

    spec = json.loads(parse_spec({"space": {"seed": [0]}}, "s.toml").to_json())
    for name, (text, _) in SAVED_SPECS.items():
        (root / name).mkdir()
        body = text if text is not None else json.dumps({**spec, "k": "ten"})
        (root / name / "sweep.json").write_text(body)
    (root / "sw_fifo").mkdir()
    os.mkfifo(root / "sw_fifo" / "sweep.json")
    (root / "sw_none").mkdir()
    for name, config in (("run_abc", {"actor_hidden": "abc"}), ("run_list", [1, 2]),
                         ("run_deep", None), ("run_threads", {"torch_threads": "many"})):
        (root / name).mkdir()
        text = "[" * 100_000 + "]" * 100_000 if config is None else json.dumps(config)
        (root / name / "config.json").write_text(text)
    (root / "run_lock").mkdir()
    (root / "run_lock" / "config.json").write_text("{}")
    (root / "run_lock" / ".lock").symlink_to(root / "afile")
    os.mkfifo(root / "pipe")
    os.mkfifo(root / "pipe.csv")
    os.mkfifo(root / "pipe.toml")
    os.mkfifo(root / "pipe.json")
    os.mkfifo(root / "pipe.html")
    os.mkfifo(root / "pipe.safetensors")
    (root / "bundle").mkdir()
    os.mkfifo(root / "bundle" / "policy.h")
    for name in ("split", "sx", "sy", "pairdir", "run_split"):     # pairs that cannot be
        (root / name).mkdir()                                    # replaced as a whole
    for stem in ("pretrained", "pretrained-preview"):
        (root / "split" / f"{stem}.safetensors").symlink_to(root / "sx" / "p.safetensors")
        (root / "split" / f"{stem}.json").symlink_to(root / "sy" / "p.json")
    (root / "pairdir" / "pretrained.json").mkdir()
    (root / "run_split" / "config.json").write_text("{}")
    (root / "run_split" / "best_policy.safetensors").symlink_to(root / "sx" / "b.safetensors")
    (root / "run_split" / "summary.json").symlink_to(root / "sy" / "summary.json")


def _paths_for_a_file(command: list[str], option: str) -> list[tuple]:
    """Rows for an option that names an output file."""
    return [("path", [*command, option, value], needle) for value, needle in (
        ("", f"{option} = '': empty"), (" ", f"{option} = ' ': empty"),
        ("afile/x.out", "afile is a file"), ("adir", f"{option} = 'adir': is a folder"),
        ("pipe", f"{option} = 'pipe': a named pipe that nothing reads"))]


def _paths_for_a_figure(command: list[str], option: str) -> list[tuple]:
    """Rows for an option that names one figure file, or a folder to put it in (a folder
    is therefore not refused; a file in the way of one is)."""
    return [row for row in _paths_for_a_file(command, option) if "is a folder" not in row[2]]


def _paths_for_a_folder(command: list[str], option: str) -> list[tuple]:
    """Rows for an option that names an output folder."""
    return [("path", [*command, option, value], needle) for value, needle in (
        ("", f"{option} = '': empty"), ("afile", f"{option} = 'afile': is a file"),
        ("afile/sub", "afile is a file"), ("pipe", f"{option} = 'pipe': is a file"))]


def _reads(command: list[str], option: str | None, kinds: dict[str, str]) -> list[tuple]:
    """Rows for an input file (`option` None: a positional argument)."""
    rows = []
    for value, needle in kinds.items():
        argv = [*command, value] if option is None else [*command, option, value]
        rows.append(("read", argv, needle))
    return rows


def _values(command: list[str], option: str, values: dict[str, str]) -> list[tuple]:
    return [("value", [*command, option, v], needle) for v, needle in values.items()]


def _parse(command: list[str], items: list[list[str]]) -> list[tuple]:
    return [("parse", [*command, *argv], needle) for argv, needle in items]


NUMBERS = {"nan": "nan", "inf": "inf", "-1": "-1", "0": "0"}
SEEDS = {"-1": "= -1", str(2**63): f"= {2**63}", str(2**64): f"= {2**64}"}

SIM = ["simulate", "--duration", "1"]
EV = ["evaluate", "--controller", "passive", "--k", "1"]
CMP = ["compare", "--k", "1", "--controllers", "passive"]
TRAIN = ["train", "--no-progress", "--preset", "fast"]
NEW = [*TRAIN, "--out", "newrun"]
FRONT = ["frontier", "--quick", "--no-oracle", "--no-progress"]
EXPORT = ["export", "--format", "c", "--no-verify"]
REPORT_IN = ["report", "--out", "r.html"]

CASES: list[tuple[str, list[str], str]] = [
    # ---- simulate
    *_paths_for_a_file(SIM, "--out"), *_paths_for_a_figure(SIM, "--figures"),
    ("path", [*SIM, "--figures", "figure.out"],
     "--figures = 'figure.out': must be a figure file"),
    ("path", [*SIM, "--figures", "afile/"], "afile is a file"),
    *_reads(SIM, "--road", {"csv:missing.csv": "missing.csv", "csv:adir": "adir: is a folder",
                            "csv:pipe.csv": "is a named pipe", "csv:/dev/zero": "character device",
                            "csv:empty.csv": "empty.csv", "csv:bytes.csv": "bytes.csv"}),
    *_reads(SIM, "--controller", {"policy_dir.safetensors": "is a folder",
                                  "pipe.safetensors": "is a named pipe",
                                  "bytes.safetensors": "not a readable safetensors",
                                  "empty.safetensors": "not a readable safetensors",
                                  "bytes.pt": "not a readable PyTorch state_dict",
                                  "missing.safetensors": "not found"}),
    *_values(SIM, "--speed", {**NUMBERS, "1e12": "--speed 1e+12"}),
    *_values(SIM, "--duration", {**NUMBERS, "1e9": "--duration 1e+09"}),
    *_values(SIM, "--dt", {**NUMBERS, "1e-9": "--dt 1e-09"}),
    *_values(SIM, "--substeps", {"0": "--substeps", "-3": "--substeps",
                                 "1000000000": "--substeps 1000000000"}),
    *_values(SIM, "--seed", {k: f"--seed {v}" for k, v in SEEDS.items()}),
    *_values(SIM, "--set", {"m_w=1e-300": "--set m_w = 1e-300", "m_b=1e308": "--set m_b = ",
                            "m_b=nan": "--set m_b = nan", "k_w=-1": "--set k_w = -1",
                            "c_b=1e300": "--set c_b = ", "g=0": "--set g = 0",
                            "k_a_max=1e300": "--set k_a_max = ", "m_b=abc": "m_b = 'abc'",
                            "k_w=1e9": "the simulation diverged", "bogus=1": "--set = 'bogus=1'",
                            "m_b": "--set = 'm_b'", "nonlinear.bump_stop_gap=-1": "bump_stop_gap",
                            "force_max=-5": "force_max = -5"}),
    *_values(SIM, "--preview-bias", {"1e308": "--preview-bias = 1e+308", "nan": "nan"}),
    *_values(SIM, "--preview-noise", {"-1": "--preview-noise = -1", "1e300": "--preview-noise",
                                      "inf": "inf"}),
    *_values(SIM, "--preview-seed", {k: f"--preview-seed {v}" for k, v in SEEDS.items()}),
    *_values(SIM, "--preview-spacing", {"-1": "--preview-spacing = -1", "0": "= 0",
                                        "nan": "nan"}),
    *_values(SIM, "--preview-range", {"-1": "--preview-range = -1", "0": "= 0"}),
    *_values([*SIM, "--controller", "preview-lqr"], "--preview-spacing",
             {"0.05": "--preview-spacing 0.05: 'preview-lqr' needs the time basis"}),
    *_values(SIM, "--vehicle", {"truck": "truck", "": "''"}),
    *_values(SIM, "--road", {"iso:Z": "iso:Z", "iso:1e300": "1e+300", "paper:Q": "paper:Q",
                             "nope": "nope", "csv:": "csv:"}),
    *_parse(SIM, [(["--duration", "x"], "argument --duration: invalid float value: 'x'"),
                  (["--substeps", "1.5"], "argument --substeps: invalid int value"),
                  (["--seed", "one"], "argument --seed: invalid int value"),
                  (["--preview-basis", "space"], "argument --preview-basis: invalid choice"),
                  (["--preview-beyond", "x"], "argument --preview-beyond: invalid choice"),
                  (["--bogus"], "unrecognized arguments: --bogus")]),
    # ---- evaluate
    *_paths_for_a_file(EV, "--json"), *_paths_for_a_folder(EV, "--figures"),
    *_paths_for_a_folder(EV, "--out"),
    ("path", [*EV, "--out", "rep_bad"],
     "--out (its evaluation_paper.json) = 'rep_bad/evaluation_paper.json': is a folder"),
    *_reads(["evaluate", "--k", "1"], "--controller", {
        "policy_dir.safetensors": "is a folder", "pipe.safetensors": "is a named pipe",
        "bytes.safetensors": "not a readable safetensors", "bytes.pt": "not a readable PyTorch",
        "missing.safetensors": "not found", "adir": "controller = 'adir'"}),
    *_values(["evaluate", "--controller", "passive"], "--k", {"0": "--k = 0", "-1": "--k = -1",
                                                          "1001": "k = 1001"}),
    *_values(EV, "--preview-seed", {str(2**64): f"--preview-seed = {2**64}"}),
    *_values(EV, "--vehicle", {"boat": "boat"}),
    *_parse(EV, [(["--k", "x"], "argument --k: invalid int value"),
                 (["--protocol", "iso"], "argument --protocol: invalid choice"),
                 (["--json"], "argument --json: expected one argument")]),
    # ---- reproduce
    *_paths_for_a_folder(["reproduce", "--k", "1"], "--out"),
    *_values(["reproduce"], "--k", {"0": "--k = 0", "-5": "--k = -5"}),
    ("path", ["reproduce", "--k", "1", "--out", "rep_bad"],
     "--out (its evaluation_paper.json) = 'rep_bad/evaluation_paper.json': is a folder"),
    *_parse(["reproduce"], [(["--k", "1.5"], "argument --k: invalid int value")]),
    # ---- compare
    *_paths_for_a_file(CMP, "--json"), *_paths_for_a_figure(CMP, "--figures"),
    *_paths_for_a_folder(CMP, "--out"),
    ("path", [*CMP, "--figures", "f.txt"], "--figures = 'f.txt': must be a figure file"),
    *_paths_for_a_folder(["compare", "--k", "1", "--controllers", "passive,oracle"],
                         "--cache-dir"),
    *_values(["compare", "--controllers", "passive"], "--k", {"0": "--k = 0", "-2": "--k = -2"}),
    *_values(CMP, "--oracle-iterations", {"0": "--oracle-iterations = 0"}),
    *_values(CMP, "--oracle-restarts", {"0": "--oracle-restarts = 0"}),
    *_values(CMP, "--oracle-objectives", {"": "--oracle-objectives = ''",
                                          "x_b": "x_b", "mix:nan": "mix:nan"}),
    *_values(["compare", "--k", "1"], "--controllers", {"nope": "nope",
                                                        "policy_dir.safetensors": "is a folder",
                                                        "pipe.safetensors": "named pipe"}),
    *_values(CMP, "--figure-scenarios", {"iso_Z": "--figure-scenarios = 'iso_Z'"}),
    *_values(CMP, "--preview-bias", {"1e308": "--preview-bias = 1e+308"}),
    *_parse(CMP, [(["--protocol", "x"], "argument --protocol: invalid choice"),
                  (["--oracle-iterations", "many"], "argument --oracle-iterations: invalid")]),
    # ---- train
    *_paths_for_a_folder(TRAIN, "--out"),
    *_paths_for_a_folder(NEW, "--export"),
    *_reads(["train", "--no-progress"], "--resume", {
        "afile": "--resume = 'afile'", "missing": "--resume = 'missing'",
                                "run_abc": "run_abc/config.json: actor_hidden = 'abc'",
                                "run_list": "run_list/config.json: holds a list",
                                "run_deep": "run_deep/config.json: nested deeper",
                                "run_threads": "torch_threads = 'many'",
                                "run_lock": "its lock file"}),
    *_values(NEW, "--seed", {k: f"seed = {k}" for k in SEEDS}),
    *_values(NEW, "--episodes", {"0": "episodes = 0", "-1": "episodes = -1"}),
    *_values(NEW, "--envs", {"0": "envs = 0", "1000000": "envs = 1000000"}),
    *_values(NEW, "--steps", {"0": "steps = 0"}),
    *_values(NEW, "--minutes", {"0": "minutes = 0", "nan": "minutes = nan", "-1": "minutes"}),
    *_values(NEW, "--set", {
        "torch_threads=100000": "torch_threads = 100000", "torch_threads=0": "torch_threads",
        "validation_roads=100000000": "validation_roads = 100000000",
        "validation_roads=200000": "validation_roads = 200000",
        "buffer_size=1e12": "buffer_size = 1000000000000", "gamma=nan": "gamma = nan",
        "gamma=1": "gamma = 1", "tau=0": "tau = 0", "actor_lr=-1": "actor_lr = -1",
        "actor_hidden=[0]": "actor_hidden = [0]", "critic_hidden=[]": "critic_hidden",
        "actor_hidden=[1000000000]": "hidden widths", "batch_size=0": "batch_size = 0",
        "seed=-1": "seed = -1", f"seed={2**63}": f"seed = {2**63}", "w_v=True": "w_v = True",
        "save_replay=maybe": "save_replay = 'maybe'", "episodes=2.5": "episodes = 2.5",
        "reward=nope": "reward = 'nope'", "noise=pink": "noise = 'pink'",
        "observation=nope": "nope", "bogus=1": "--set = 'bogus=1'", "gamma": "--set = 'gamma'"}),
    *_values(["train", "--no-progress", "--preset", "apg-preview", "--out", "newrun"], "--set",
             {"torch_threads=64": "torch_threads = 64", "roads=0": "roads = 0",
              "validation_roads=10000000": "validation_roads = 10000000"}),
    ("value", [*NEW, "--resume", "run_abc"], "--out"),
    ("path", [*NEW, "--export", "split"], "--export = 'split': the files "
     "pretrained.safetensors, pretrained.json are replaced together, so they must lead to "
     "one folder"),
    ("path", ["train", "--no-progress", "--preset", "apg-preview", "--out", "newrun",
              "--export", "split"], "the files pretrained-preview.safetensors, "
     "pretrained-preview.json are replaced together"),
    ("path", [*NEW, "--export", "pairdir"], "--export = 'pairdir': pretrained.json is a "
                                            "folder"),
    ("path", ["train", "--no-progress", "--resume", "run_split"], "--resume = 'run_split': "
     "the files best_policy.safetensors, summary.json are replaced together"),
    ("value", [*NEW, "--until", "3"], "--until = 3"),
    *_parse(TRAIN, [(["--preset", "slow"], "argument --preset: invalid choice"),
                    (["--episodes", "ten"], "argument --episodes: invalid int value"),
                    (["--minutes", "x"], "argument --minutes: invalid float value")]),
    # ---- frontier
    *_paths_for_a_folder(FRONT, "--out"),
    *_values(FRONT, "--train-dir", {"afile": "--train-dir = 'afile'", "": "--train-dir = ''",
                                    "missing_dir": "--train-dir = 'missing_dir'"}),
    *_values(FRONT, "--k", {"0": "--k = 0", "-1": "--k = -1"}),
    *_values(FRONT, "--only", {"nope": "nope"}),
    *_parse(FRONT, [(["--k", "two"], "argument --k: invalid int value")]),
    # ---- export
    *_paths_for_a_folder([*EXPORT, "--controller", "pretrained"], "--out"),
    ("path", [*EXPORT, "--controller", "pretrained", "--out", "bundle"], "bundle/policy.h: is a "
                                                                      "named pipe"),
    *_reads([*EXPORT, "--out", "exp"], "--controller", {
        "policy_dir.safetensors": "is a folder", "pipe.safetensors": "is a named pipe",
        "bytes.safetensors": "not a readable safetensors", "missing.safetensors": "not found",
        "skyhook": "classic law"}),
    *_values([*EXPORT, "--controller", "pretrained", "--out", "exp"], "--name", {
        "policy\n": "--name = 'policy\\n'", "9lives": "--name = '9lives'", "": "--name = ''",
        "a-b": "--name = 'a-b'", "x" * 64: "--name"}),
    *_parse(["export", "--out", "exp"], [(["--format", "tflite"], "argument --format: invalid"),
                                         ([], "the following arguments are required: --format"),
                                         (["--format", "onnx", "--dtype", "float16"],
                                          "argument --dtype: invalid choice")]),
    # ---- report
    *_reads(REPORT_IN, None, {
        "missing.json": "missing.json: result file not found", "adir": "'adir': is a folder",
        "pipe.json": "is a named pipe", "/dev/zero": "is a character device",
        "empty.json": "empty", "bytes.json": "not UTF-8", "list.json": "a JSON object",
        "deep.json": "nested deeper than 100", "deep150.json": "nested deeper than 100",
        **{f"{name}.json": needle for name, (_, needle) in REPORT_VARIANTS.items()}}),
    *_paths_for_a_file(["report", "list.json"], "--out")[:2],
    ("path", ["report", "cell_str.json", "--out", "pipe.html"],
     "--out = 'pipe.html': a named pipe that nothing reads"),
    ("path", ["report", "cell_str.json", "--out", "afile/r.html"], "afile is a file"),
    ("path", ["report", "cell_str.json", "--out", "r.txt"], "--out = 'r.txt'"),
    *_parse(["report"], [(["x.json"], "the following arguments are required: --out")]),
    # ---- sweep
    *_reads(["sweep", "--out", "swout"], None, {
        **{f"{name}.toml": needle for name, (_, needle) in SWEEP_FILES.items()},
        "pipe.toml": "is a named pipe", "/dev/zero": "is a character device",
        "adir": "adir: is a folder", "missing.toml": "missing.toml"}),
    *_reads(["sweep"], "--resume", {
        **{name: needle for name, (_, needle) in SAVED_SPECS.items()},
        "sw_fifo": "is a named pipe", "sw_none": "no sweep.json", "afile": "--resume = 'afile'"}),
    *_paths_for_a_folder(["sweep", "examples_fast.toml"], "--out"),
    ("path", ["sweep", "examples_fast.toml", "--out", "swout", "--export", "split"],
     "--export = 'split': the files pretrained.safetensors, pretrained.json are replaced "
     "together"),
    *_values(["sweep", "examples_fast.toml", "--out", "swout"], "--cpus",
             {"0": "--cpus = 0", "100000": "--cpus = 100000"}),
    *_parse(["sweep"], [(["--cpus", "all"], "argument --cpus: invalid int value")]),
]
COUNTS = collections.Counter((argv[0], cls) for cls, argv, _ in CASES)
"""Rows per (command, class)."""


@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    root = tmp_path_factory.mktemp("audit")
    _ws_files(root)
    (root / "rep_bad").mkdir()
    (root / "rep_bad" / "evaluation_paper.json").mkdir()
    example = Path(__file__).resolve().parent.parent / "examples" / "sweep_fast.toml"
    (root / "examples_fast.toml").write_text(example.read_text())
    return root


@pytest.mark.parametrize(("cls", "argv", "needle"), CASES,
                         ids=[f"{c[1][0]}-{c[0]}-{' '.join(c[1][1:])[:50]}" for c in CASES])
def test_bad_input_is_one_line_exit_2_before_any_work(ws, monkeypatch, capsys, cls, argv,
                                                       needle):
    monkeypatch.chdir(ws)
    monkeypatch.setattr(limits, "available_memory", lambda: 10 * GIB)
    monkeypatch.setattr(limits, "machine_cores", lambda: 2)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    before = set(os.listdir(ws))
    capsys.readouterr()
    start = time.perf_counter()
    rc = within(LIMIT_S, main, argv)
    elapsed = time.perf_counter() - start
    captured = capsys.readouterr()
    err = captured.err.strip()
    command = argv[0]
    assert rc == 2, (argv, captured.out[-500:], err[-2000:])
    assert err.count("\n") == 0, err
    assert err.startswith(f"suspensionlab {command}: error: "), err
    assert needle in err, err
    assert not captured.out.strip(), captured.out[-500:]
    assert set(os.listdir(ws)) == before, "bad input left something behind"
    assert elapsed < LIMIT_S


def test_the_table_covers_every_command_and_class():
    from suspensionlab.cli import build_parser

    _, runners = build_parser()
    assert {c for c, _ in COUNTS} == set(runners)
    for command in runners:
        classes = {cls for c, cls in COUNTS if c == command}
        assert classes & {"path", "read"} and classes & {"value", "parse"}, (command, classes)
        assert "parse" in classes, command       # argparse's errors: one line too
    assert sum(COUNTS.values()) >= 300


def test_a_figure_is_embedded_only_if_it_is_a_png_file(tmp_path):
    from suspensionlab.evaluation.html_report import PNG_SIGNATURE, _figure_or_note

    secret = tmp_path / "secret.txt"
    secret.write_text("not for the page")
    (tmp_path / "link.png").symlink_to(secret)
    (tmp_path / "real.png").write_bytes(PNG_SIGNATURE + b"rest")
    os.mkfifo(tmp_path / "pipe.png")
    import base64

    for name in ("link.png", "pipe.png", "missing.png"):
        html = _figure_or_note(name, tmp_path, "figure", "caption")
        assert "data:image/png" not in html and "not found (or not a PNG)" in html, name
    html = _figure_or_note("real.png", tmp_path, "figure", "caption")
    assert base64.b64encode(PNG_SIGNATURE + b"rest").decode() in html
