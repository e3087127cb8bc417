"""The architecture's one-way imports, checked on the source (DESIGN: layers).

common → vehicle, roads → rollout → evaluation.metrics → controllers, envs, export → agents →
evaluation → commands → cli (`suspensionlab._layers`: the metrics module sits below the
trainers that select with it): a module may import its own layer or those below, never above. Inside
functions too (a lazy import is still a dependency). Nothing imports the package root
from inside the package; torch only under agents/ (and `TORCH_ALLOWED`), matplotlib only in
evaluation/plots.py.
"""

import ast
from pathlib import Path

import pytest

from suspensionlab._layers import LAYERS, layer_of

SRC = Path(__file__).resolve().parent.parent / "src" / "suspensionlab"
RANK = LAYERS
"""Layer of each top-level module or subpackage (`suspensionlab._layers`)."""


def _imports(path: Path):
    """(imported suspensionlab module, line) of every import in the file, lazy ones too."""
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    package = parts[:-1] if parts[-1] != "__init__" else parts[:-1]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ((node.module,) if node.module else ()))
            else:
                mod = node.module or ""
            names = [a.name for a in node.names]
            if mod.startswith("suspensionlab"):
                for n in names:         # `from . import envs` imports a module by name
                    yield (f"{mod}.{n}" if mod.count(".") < 1 else mod), node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno


_layer = layer_of


TORCH_ALLOWED = {"controllers/policy.py", "rollout/differentiable.py"}
"""Outside agents/, torch is imported lazily only to read the authors' .pt file format, and by
the closed loop's differentiable twin (DESIGN: rollout/)."""

FILES = sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_imports_flow_one_way(path):
    own = _layer(".".join(path.relative_to(SRC.parent).with_suffix("").parts))
    if own == "__init__" or path == SRC / "__init__.py":
        return                                     # the root re-exports the public API
    bad = []
    for module, line in _imports(path):
        target = _layer(module)
        if target is None:
            if (module.split(".")[0] == "torch" and own != "agents"
                    and str(path.relative_to(SRC)) not in TORCH_ALLOWED):
                bad.append(f"line {line}: torch outside agents/")
            if module.split(".")[0] == "matplotlib" and path.name != "plots.py":
                bad.append(f"line {line}: matplotlib outside evaluation/plots.py")
            continue
        if target in ("", "__init__"):
            bad.append(f"line {line}: imports the package root")
        elif RANK[target] > RANK[own]:
            bad.append(f"line {line}: {own} (layer {RANK[own]}) imports {module} "
                       f"(layer {RANK[target]})")
    assert not bad, "\n".join(bad)


def test_every_top_level_module_has_a_layer():
    tops = {p.stem if p.is_file() else p.name for p in SRC.iterdir()
            if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    assert tops - {"__init__"} <= set(RANK), tops - set(RANK)


def _module_file(module: str) -> Path | None:
    """The .py file of a module name (None for a package or a name inside a module)."""
    path = SRC.parent.joinpath(*module.split(".")).with_suffix(".py")
    return path if path.is_file() and path.name != "__init__.py" else None


def test_no_import_loops_between_modules():
    """No cycle among the modules' imports, lazy ones included: a loop held by a lazy import
    means two modules each need the other, and belongs in a third both import."""
    graph: dict[Path, set[Path]] = {}
    for path in FILES:
        if path.name == "__init__.py":
            continue
        edges = set()
        for module, _ in _imports(path):
            for name in (module, module.rpartition(".")[0]):   # a module, or a name in one
                target = _module_file(name) if name.startswith("suspensionlab") else None
                if target is not None and target != path:
                    edges.add(target)
                    break
        graph[path] = edges
    done: set[Path] = set()
    loops = []

    def visit(node: Path, stack: list[Path]) -> None:
        if node in stack:
            loops.append(" → ".join(str(p.relative_to(SRC)) for p in
                                    stack[stack.index(node):] + [node]))
            return
        if node in done:
            return
        for nxt in sorted(graph.get(node, ())):
            visit(nxt, stack + [node])
        done.add(node)

    for node in sorted(graph):
        visit(node, [])
    assert not loops, "\n".join(loops)
