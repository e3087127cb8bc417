"""One vocabulary: every command spells each shared idea the same way, old names are
deprecated aliases that still work and say so once, and every command ends by listing the
files it wrote (`suspensionlab.commands.options`)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import pytest

from suspensionlab import cli
from suspensionlab.commands.options import (
    DEPRECATED,
    SHARED,
    SYNONYMS,
    deprecated_aliases,
    figure_file,
    written_since,
)

COMMANDS = ("simulate", "evaluate", "reproduce", "train", "compare", "frontier", "export",
            "report", "sweep")

USES = {
    "controller": {"simulate", "evaluate", "export"},
    "controllers": {"compare"},
    "out": set(COMMANDS),
    "json": {"evaluate", "compare"},
    "figures": {"simulate", "evaluate", "compare"},
    "k": {"evaluate", "reproduce", "compare", "frontier"},
    "seed": {"simulate", "evaluate", "train"},
    "vehicle": {"simulate", "evaluate", "compare", "export"},
    "protocol": {"evaluate", "compare"},
    "road_set": {"evaluate", "compare"},
    "progress": {"evaluate", "reproduce", "train", "compare", "frontier", "sweep"},
    "cache": {"compare", "frontier"},
}
"""Which commands have each shared idea: this test's own table, so that a command that
loses an option, or gains one under another name, fails here."""

ALIASES = [(c, old) for c in COMMANDS for old in {
    "simulate": ("--plot",), "evaluate": ("--policy",), "export": ("--policy",),
    "compare": ("--figure", "--oracle-cache", "--no-oracle-cache"),
    "frontier": ("--oracle-cache",)}.get(c, ())]
"""Every deprecated alias, per command."""


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser, _ = cli.build_parser(None, everything=True)
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_the_table_covers_every_command_and_idea():
    assert set(subcommands()) == set(COMMANDS)
    assert set(USES) == set(SHARED) == set(SYNONYMS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_shared_idea_has_its_shared_name_and_no_synonym(command):
    sub = subcommands()[command]
    options = sub._option_string_actions
    aliases = deprecated_aliases(sub)
    for idea, names in SHARED.items():
        has = [n for n in names if n in options]
        if command in USES[idea]:
            assert has == list(names), (command, idea, has)
            dests = {options[n].dest for n in names if n.startswith("--no-") == names[0]
                     .startswith("--no-")}
            assert len(dests) == 1, (command, idea, dests)      # --no-progress = --quiet
        else:
            assert not has, (command, idea, has)
        for synonym in SYNONYMS[idea]:
            if synonym in options:                              # only as a deprecated alias
                assert aliases.get(synonym) in names, (command, idea, synonym)
    for old, new in aliases.items():
        assert DEPRECATED[old] == new and new in options, (command, old)
        assert options[old].dest == options[new].dest, (command, old)
        assert options[old].help is argparse.SUPPRESS         # hidden from --help


@pytest.mark.parametrize("command", ["evaluate", "reproduce", "train", "compare", "frontier",
                                     "sweep"])
def test_quiet_and_no_progress_are_one_option(command):
    parser, _ = cli.build_parser(command, everything=False)
    for flag in ("--quiet", "--no-progress"):
        args, _ = parser.parse_known_args([command, flag])
        assert args.no_progress is True
    args, _ = parser.parse_known_args([command])
    assert args.no_progress is False


def _parse(argv: list[str]) -> argparse.Namespace:
    parser, _ = cli.build_parser(argv[0], everything=False)
    return parser.parse_args(argv)


@pytest.mark.parametrize(("command", "old"), ALIASES, ids=[f"{c} {o}" for c, o in ALIASES])
def test_an_alias_stores_as_its_new_name_and_notes_it_once(command, old, capsys):
    new = DEPRECATED[old]
    flag = old.startswith("--no-")
    first, second = ([old], [old]) if flag else ([old, "a.png"], [old, "b.png"])
    argv = [command, *first, *second]
    if command == "export":
        argv += ["--format", "c", "--out", "x"]
    capsys.readouterr()
    via_old = _parse(argv)
    err = capsys.readouterr().err
    assert err == f"note: {old} is deprecated; use {new}\n"          # one line, once
    via_new = _parse([a if a != old else new for a in argv])
    assert capsys.readouterr().err == ""                               # the new name: no note
    assert vars(via_old) == vars(via_new)


def test_the_aliases_still_run_the_command(tmp_path, capsys, monkeypatch):
    """simulate --plot, evaluate --policy, compare --figure and --oracle-cache, export
    --policy: the old command lines still do what they did (and say so once)."""
    monkeypatch.chdir(tmp_path)
    runs = [
        (["simulate", "--duration", "0.5", "--plot", "sim.png"], ["sim.png"]),
        (["evaluate", "--policy", "passive", "--k", "1", "--json", "ev.json", "--quiet"],
         ["ev.json"]),
        (["compare", "--controllers", "passive,skyhook", "--k", "1", "--figure", "cmp.png",
          "--oracle-cache", "oc", "--no-progress"], ["cmp.png"]),
        (["export", "--policy", "pretrained", "--format", "c", "--no-verify", "--out", "c"],
         ["c/policy.c", "c/policy.h", "c/policy_manifest.json"]),
    ]
    for argv, files in runs:
        assert cli.main(argv) == 0, argv
        out, err = capsys.readouterr()
        olds = [a for a in argv if a in DEPRECATED]
        assert err.splitlines() == [f"note: {o} is deprecated; use {DEPRECATED[o]}"
                                    for o in olds], argv
        wrote = [ln.split()[1] for ln in out.splitlines() if ln.startswith("wrote ")]
        assert sorted(wrote) == sorted(files), (argv, wrote)
        assert all(Path(f).is_file() for f in files)
    assert not Path("oc").exists()            # no oracle row: the cache was not touched
    assert not Path("results").exists()       # nothing written where nobody said


def _wrote(out: str) -> list[str]:
    lines = out.rstrip("\n").splitlines()
    tail = []
    for ln in reversed(lines):               # the listing ends the output
        if not ln.startswith("wrote "):
            break
        tail.append(ln.split()[1])
    return tail[::-1]


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def test_commands_end_by_listing_every_file_they_wrote(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runs = [
        ["simulate", "--duration", "0.5", "--out", "s/rec.npz", "--figures", "s/"],
        ["evaluate", "--controller", "skyhook", "--k", "1", "--out", "e", "--quiet"],
        ["compare", "--controllers", "passive,skyhook", "--k", "1", "--out", "c", "--quiet"],
        ["report", "e/evaluation_paper.json", "c/comparison_paper.json", "--out", "r.html"],
    ]
    for argv in runs:
        before = _files(tmp_path)
        assert cli.main(argv) == 0, argv
        wrote = _wrote(capsys.readouterr().out)
        assert wrote, argv
        assert set(wrote) == _files(tmp_path) - before, argv
    assert sorted(_files(tmp_path / "e")) == ["evaluation_paper.json", "figures/hump.png",
                                              "figures/iso_E.png", "figures/multihump.png"]
    assert _files(tmp_path / "c") == {"comparison_paper.json", "figures/tradeoff.png"}
    assert _files(tmp_path / "s") == {"rec.npz", "simulate.png"}


def test_quiet_hides_the_bar_not_the_listing(tmp_path, capsys):
    argv = ["evaluate", "--controller", "passive", "--k", "1", "--json",
            str(tmp_path / "a.json")]
    assert cli.main(argv) == 0
    loud = capsys.readouterr()
    assert cli.main([*argv, "--quiet"]) == 0
    quiet = capsys.readouterr()
    assert "evaluate:" in loud.err and quiet.err == ""
    assert _wrote(quiet.out) == _wrote(loud.out) == [str(tmp_path / "a.json")]


def test_written_since_lists_new_files_and_folders_once(tmp_path):
    old = tmp_path / "old.txt"
    old.write_text("x")
    os.utime(old, (1.0, 1.0))
    (tmp_path / "tb").mkdir()
    (tmp_path / "tb" / "events").write_text("x")
    (tmp_path / "new.json").write_text("x")
    (tmp_path / ".lock").write_text("x")
    assert written_since(tmp_path, 100.0) == [tmp_path / "new.json", tmp_path / "tb"]


def test_figures_takes_a_file_or_a_folder(tmp_path):
    assert figure_file(str(tmp_path / "a.png"), "x.png") == str(tmp_path / "a.png")
    assert figure_file(str(tmp_path), "x.png") == str(tmp_path / "x.png")
    assert figure_file("new/", "x.png") == str(Path("new") / "x.png")
    assert figure_file("", "x.png") == ""          # refused later as empty, not "./x.png"


def test_the_oracle_cache_defaults_to_the_user_cache_folder(monkeypatch, tmp_path):
    from suspensionlab.agents.oracle import default_cache_dir
    from suspensionlab.commands.options import cache_dir

    monkeypatch.setenv("SUSPENSIONLAB_CACHE_DIR", str(tmp_path))
    assert default_cache_dir() == tmp_path / "oracle"
    args = _parse(["compare"])
    assert cache_dir(args) == tmp_path / "oracle"
    assert cache_dir(_parse(["compare", "--cache-dir", "here"])) == Path("here")
    assert cache_dir(_parse(["compare", "--no-cache"])) is None
    monkeypatch.delenv("SUSPENSIONLAB_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "suspensionlab" / "oracle"


def test_top_level_help_names_every_command(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert f"    {name}" in out and name in out.split("positional arguments")[0], name
    assert "9 commands" in out


def test_train_steps_says_it_is_per_episode():
    sub = subcommands()["train"]
    text = sub._option_string_actions["--steps"].help
    assert "each episode" in text and "not the total" in text


def test_the_cli_reference_shows_the_shared_options():
    from test_docs_reference import HOOK

    text = HOOK.cli_markdown()
    shared = text.split("## Shared options", 1)[1].split("\n## ", 1)[0]
    for idea, names in SHARED.items():
        assert f"| {idea} | " + ", ".join(f"`{n}`" for n in names) in shared, idea
    for old in DEPRECATED:
        assert f"`{old}`" in shared, old
