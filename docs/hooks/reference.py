"""MkDocs hook: the CLI and API reference pages, generated at build time.

Nothing generated is written into ``docs/``: `on_files` adds the pages in memory
(``File.generated``), so they cannot drift from the code. `on_config` drops nav
entries whose page does not exist yet (a guide page another developer is writing),
so that ``mkdocs build --strict`` passes before and after it lands.

The two generators are plain functions (`cli_markdown`, `api_markdown`) so that the
tests can call them without building the site.
"""

from __future__ import annotations

import argparse
import sys
import types
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"

GENERATED = {
    "reference/cli.md": "cli_markdown",
    "reference/api.md": "api_markdown",
}
"""Generated page → the function of this module that writes it."""

# Where each public subpackage's names are presented, in this order.
API_SECTIONS = (
    ("vehicle", "Vehicle models"),
    ("roads", "Roads"),
    ("rollout", "Closed loop and simulation"),
    ("controllers", "Controllers"),
    ("envs", "Gymnasium environments"),
    ("evaluation", "Evaluation"),
)


# --------------------------------------------------------------------------- CLI
def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _default(action: argparse.Action) -> str:
    if action.default in (None, argparse.SUPPRESS) or isinstance(
            action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
        return ""
    return f"`{action.default}`"


def _argument_rows(parser: argparse.ArgumentParser) -> list[str]:
    from suspensionlab.commands.options import deprecated_aliases

    aliases: dict[str, list[str]] = {}
    for old, new in deprecated_aliases(parser).items():
        aliases.setdefault(new, []).append(old)
    rows = ["| argument | default | help |", "|---|---|---|"]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or any(
                s in deprecated_aliases(parser) for s in action.option_strings):
            continue
        if action.option_strings:
            names = ", ".join(action.option_strings)
            if action.nargs != 0:
                metavar = action.metavar or (action.dest.upper() if not action.choices else
                                             "{" + ",".join(map(str, action.choices)) + "}")
                names += f" {metavar}"
        else:
            names = action.metavar or action.dest
        help_text = "" if action.help in (None, argparse.SUPPRESS) else action.help
        if "%(" in help_text:
            help_text = help_text % {**vars(action), "prog": parser.prog}
        old = [o for s in action.option_strings for o in aliases.get(s, [])]
        also = f" (deprecated alias: {', '.join(f'`{o}`' for o in old)})" if old else ""
        rows.append(f"| `{_cell(names)}`{also} | {_cell(_default(action))} | "
                    f"{_cell(help_text)} |")
    return rows


def _shared_rows(subs: dict[str, argparse.ArgumentParser]) -> list[str]:
    """The shared vocabulary (`suspensionlab.commands.options.SHARED`): each idea's option
    names, the commands that take them, and the old names kept as deprecated aliases."""
    from suspensionlab.commands.options import DEPRECATED, SHARED

    rows = ["| idea | option | commands | deprecated aliases |", "|---|---|---|---|"]
    for idea, names in SHARED.items():
        users = [n for n, sub in subs.items()
                 if any(s in sub._option_string_actions for s in names)]
        old = [f"`{o}`" for o, new in DEPRECATED.items() if new in names]
        rows.append(f"| {idea} | {', '.join(f'`{n}`' for n in names)} | "
                    f"{', '.join(users)} | {', '.join(old)} |")
    return rows


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def cli_markdown() -> str:
    """The CLI reference: every command of `suspensionlab.cli` with its arguments."""
    from suspensionlab import cli

    parser, _ = cli.build_parser(None, everything=True)
    parser.formatter_class = lambda prog: argparse.HelpFormatter(prog, width=88)
    lines = [
        "# Command-line reference",
        "",
        "Generated from the argparse definitions of `suspensionlab.cli` when the site is "
        "built, so it always matches the installed code. Bad input prints one line naming "
        "the value and what is allowed, and exits with status 2.",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
        "## Shared options",
        "",
        "The same idea has the same option in every command that has it (declared once, in "
        "`suspensionlab.commands.options`; `tests/test_cli_vocabulary.py` checks every "
        "command). An old name still works as a deprecated alias and prints one line, once: "
        "`note: --policy is deprecated; use --controller`. `--quiet` hides progress only: "
        "every command ends by listing the files it wrote, one `wrote PATH` line each.",
        "",
        *_shared_rows(_subparsers(parser)),
        "",
    ]
    for name, sub in _subparsers(parser).items():
        sub.formatter_class = lambda prog: argparse.HelpFormatter(prog, width=88)
        lines += [f"## `suspensionlab {name}`", ""]
        if sub.description:
            lines += [sub.description.strip(), ""]
        lines += ["```text", sub.format_usage().strip(), "```", ""]
        lines += _argument_rows(sub)
        if sub.epilog:
            lines += ["", sub.epilog.strip()]
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- API
def _defining_module(name: str, obj: object) -> str:
    """The dotted name of the module whose source defines `obj` under `name`.

    Classes and functions know it (``__module__``). For constants and instances
    (``PAPER``, ``CONTROLLER_NAMES``), the candidates are the loaded suspensionlab modules
    holding the same object under that name; griffe (the reader mkdocstrings uses) tells
    which of them assigns it rather than imports it.
    """
    module = getattr(obj, "__module__", None)
    if isinstance(module, str) and module.startswith("suspensionlab") and getattr(
            sys.modules.get(module), name, None) is obj:
        return module
    candidates = sorted(m for m, mod in list(sys.modules.items())
                        if m.startswith("suspensionlab.") and mod is not None
                        and mod.__dict__.get(name) is obj)
    import griffe

    package = griffe.load("suspensionlab", search_paths=[str(SRC)], resolve_aliases=False)
    for m in candidates:
        try:
            member = package[m.removeprefix("suspensionlab.")].members.get(name)
        except KeyError:
            continue
        if member is not None and not member.is_alias:
            return m
    raise LookupError(f"suspensionlab.{name}: no module of the package defines it")


def public_names() -> dict[str, str]:
    """Public name → the dotted path of its definition, for mkdocstrings.

    The package root is lazy (``__getattr__``), so a static reader cannot see its
    names; each is imported and mapped to the module that defines it. A public
    subpackage (``envs``) maps to itself; ``__version__`` is left out (a string).
    """
    import suspensionlab as pkg

    out = {}
    for name in pkg.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(pkg, name)
        if isinstance(obj, types.ModuleType):
            out[name] = obj.__name__
        else:
            out[name] = f"{_defining_module(name, obj)}.{name}"
    return out


def api_markdown() -> str:
    """The API reference: every name in ``suspensionlab.__all__``, grouped by subpackage."""
    import suspensionlab as pkg

    names = public_names()
    sections: dict[str, list[tuple[str, str]]] = {key: [] for key, _ in API_SECTIONS}
    modules = []
    for name, path in sorted(names.items(), key=lambda kv: kv[0].lower()):
        if path == f"suspensionlab.{name}":        # a public subpackage, e.g. envs
            modules.append(name)
            continue
        sub = path.split(".")[1]
        sections.setdefault(sub, []).append((name, path))
    lines = [
        "# API reference",
        "",
        f"Every public name of `suspensionlab` {pkg.__version__} (its `__all__`), generated "
        "from the docstrings when the site is built. Import them from the package root, "
        "e.g. `from suspensionlab import simulate`; the heading of each entry is the module "
        "that defines it. Units are SI and given in brackets.",
        "",
    ]
    titles = dict(API_SECTIONS)
    for sub, entries in sections.items():
        if not entries:
            continue
        lines += [f"## {titles.get(sub, sub)}", "",
                  "Names: " + ", ".join(f"`{n}`" for n, _ in entries) + ".", ""]
        for name, path in entries:
            lines += [f"::: {path}", "    options:", "      heading_level: 3",
                      "      show_root_full_path: false", ""]
    for name in modules:
        lines += [f"## Module `suspensionlab.{name}`", "", f"::: suspensionlab.{name}",
                  "    options:", "      heading_level: 3", "      members: false",
                  "      show_root_heading: false", ""]
    lines += ["## Version", "", f"`suspensionlab.__version__` = `\"{pkg.__version__}\"`."]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- hooks
def _prune_nav(nav, docs_dir: Path):
    """The nav without entries whose page is neither on disk nor generated."""
    out = []
    for item in nav:
        if isinstance(item, dict):
            kept = {}
            for title, target in item.items():
                if isinstance(target, list):
                    target = _prune_nav(target, docs_dir)
                    if target:
                        kept[title] = target
                elif _present(target, docs_dir):
                    kept[title] = target
            if kept:
                out.append(kept)
        elif _present(item, docs_dir):
            out.append(item)
    return out


# --------------------------------------------------------------------------- layout
LAYOUT_MARKER = "<!-- package-layout -->"
"""Where a page gets the generated package layout and layer list (`layout_markdown`)."""


def _summary(path: Path) -> str:
    """The first sentence of a module's docstring (read, not imported)."""
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    first = " ".join(doc.split("\n\n")[0].split())
    return first.split(". ")[0].rstrip(".") + "."


def layout_markdown() -> str:
    """The package's folders and modules in layer order, each with its docstring's first
    sentence, and the direction imports flow (`suspensionlab._layers.LAYERS`)."""
    if str(SRC) not in sys.path:
        sys.path.insert(0, str(SRC))
    from suspensionlab._layers import LAYERS

    pkg = SRC / "suspensionlab"
    lines = ["```text", "src/suspensionlab/"]
    for name in sorted(LAYERS, key=lambda n: (LAYERS[n], n)):
        folder = pkg / name
        path = folder / "__init__.py" if folder.is_dir() else pkg / f"{name}.py"
        if not path.is_file():
            continue
        label = f"{name}/" if folder.is_dir() else f"{name}.py"
        lines.append(f"  {label:<16} layer {LAYERS[name]:<4g} {_summary(path)}")
        if folder.is_dir():
            for sub in sorted(q for q in folder.iterdir() if (q / "__init__.py").is_file()):
                lines.append(f"    {sub.name + '/':<14} {_summary(sub / '__init__.py')}")
    lines.append("```")
    ranks: dict[float, list[str]] = {}
    for name, rank in LAYERS.items():
        if not name.startswith("_"):
            ranks.setdefault(rank, []).append(name)
    chain = " → ".join(", ".join(sorted(ranks[r])) for r in sorted(ranks))
    lines += ["", f"Imports flow one way: {chain}. A module may import its own layer or a "
              "lower one, never a higher one, lazy imports included (`tests/test_layering.py` "
              "checks every import against `suspensionlab/_layers.py`, which this list is "
              "generated from)."]
    return "\n".join(lines)


def on_page_markdown(markdown, page, config, files):
    if LAYOUT_MARKER in markdown:
        markdown = markdown.replace(LAYOUT_MARKER, layout_markdown())
    return markdown


def _present(target: str, docs_dir: Path) -> bool:
    if "://" in target or not target.endswith(".md"):
        return True
    return target in GENERATED or (docs_dir / target).is_file()


def on_config(config):
    if config.nav:
        config.nav = _prune_nav(config.nav, Path(config.docs_dir))
    return config


def on_files(files, config):
    from mkdocs.structure.files import File

    for uri, func in GENERATED.items():
        generator = globals()[func]
        files.append(File.generated(config, uri, content=generator()))
    return files
