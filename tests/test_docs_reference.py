"""The generated references cover the code, and the docs' links and nav point at real pages.

The CLI and API pages are written by ``docs/hooks/reference.py`` when the site is built
(`mkdocs build --strict` in `make test` builds them); here the generators are called
directly, so a command, option or public name they miss fails fast.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
from pathlib import Path

import pytest
import yaml

import suspensionlab
from suspensionlab import cli

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"


def load_hook():
    spec = importlib.util.spec_from_file_location("docs_reference_hook",
                                                  DOCS / "hooks" / "reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


HOOK = load_hook()


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser, _ = cli.build_parser(None, everything=True)
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_cli_reference_has_every_command_and_option():
    text = HOOK.cli_markdown()
    subs = subcommands()
    assert len(subs) >= 5
    for name, sub in subs.items():
        assert f"## `suspensionlab {name}`" in text, name
        section = text.split(f"## `suspensionlab {name}`", 1)[1].split("\n## ", 1)[0]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for option in action.option_strings:
                assert f"`{option}" in section or f", {option}" in section, (name, option)
            if action.help and action.help is not argparse.SUPPRESS and "%(" not in action.help:
                assert " ".join(action.help.split())[:40].replace("|", "\\|") in section


def test_api_reference_has_every_public_name_at_its_definition():
    names = HOOK.public_names()
    public = {n for n in suspensionlab.__all__ if not n.startswith("__")}
    assert set(names) == public
    text = HOOK.api_markdown()
    for name, path in names.items():
        assert f"::: {path}" in text, name
        module_name = path.rpartition(".")[0]      # the defining module holds the object
        assert getattr(importlib.import_module(module_name), name) is getattr(
            suspensionlab, name), path


def nav_pages(nav) -> list[str]:
    out = []
    for item in nav:
        values = item.values() if isinstance(item, dict) else [item]
        for v in values:
            out += nav_pages(v) if isinstance(v, list) else [v]
    return out


def test_nav_lists_every_page_and_only_pages_that_exist_or_are_generated():
    config = yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))
    pages = nav_pages(config["nav"])
    on_disk = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "hooks" not in p.parts}
    optional = {"guide/export.md"}        # written by another issue; pruned while absent
    assert set(pages) - on_disk <= set(HOOK.GENERATED) | optional
    assert on_disk <= set(pages), f"pages missing from the nav: {on_disk - set(pages)}"


def test_prune_nav_drops_only_missing_pages(tmp_path):
    (tmp_path / "a.md").write_text("# a")
    nav = [{"A": "a.md"}, {"Guide": [{"X": "missing.md"}, {"CLI": "reference/cli.md"}]},
           {"Empty": [{"Y": "gone.md"}]}]
    assert HOOK._prune_nav(nav, tmp_path) == [{"A": "a.md"},
                                              {"Guide": [{"CLI": "reference/cli.md"}]}]


@pytest.mark.parametrize("page", ["README.md"])
def test_readme_links_resolve(page):
    text = (REPO / page).read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if "://" not in t]
    assert len(local) >= 10
    missing = [t for t in local if not (REPO / t).exists()]
    assert not missing, f"{page} links to missing files: {missing}"


def test_package_layout_is_generated_from_the_layers():
    """The docs' package layout lists every top-level folder and module of the package in
    `_layers.LAYERS` order, and the layer list names every layer: both come from the code."""
    from suspensionlab._layers import LAYERS

    text = HOOK.layout_markdown()
    pkg = Path(suspensionlab.__file__).resolve().parent
    tops = sorted(p.name for p in pkg.iterdir()
                  if (p / "__init__.py").is_file() or (p.suffix == ".py" and p.stem != "__init__"))
    assert {Path(t).stem for t in tops} <= set(LAYERS)
    listed = [re.match(r"\s+(\S+?)/?(\.py)?\s", line).group(1)
              for line in text.splitlines() if re.match(r"  \S", line)]
    assert sorted(listed) == sorted(Path(t).stem for t in tops)
    assert [LAYERS[n] for n in listed] == sorted(LAYERS[n] for n in listed)
    chain = text.split("Imports flow one way: ")[1].split(". A module")[0]
    assert {n for n in LAYERS if not n.startswith("_")} == {
        n.strip() for part in chain.split("→") for n in part.split(",")}
    page = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    assert HOOK.LAYOUT_MARKER in page
