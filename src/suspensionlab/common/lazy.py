"""Lazy package namespaces (PEP 562): a package's public names imported on first use.

A subpackage whose ``__init__`` imports every module costs what its heaviest module
costs (numba, scipy) for any import of any of its modules, even a module of constants:
``suspensionlab.evaluation.defaults`` would pay for the whole evaluation. With
`lazy_exports` the ``__init__`` only names where each public name lives;
``from suspensionlab.roads import iso8608_road`` imports ``roads.iso8608`` then, and
``suspensionlab.roads.paper`` (a submodule by attribute) still resolves.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, public: dict[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of `package`.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    public : dict
        Public name → the module that defines it, relative to `package` (``"iso8608"``,
        or ``"..rollout.rewards"`` with leading dots for a module elsewhere).

    A name is imported at its first access and then kept in the package's namespace (the
    next access is a plain attribute). Any other name that is a submodule of `package` is
    imported as such; anything else is an ``AttributeError``.
    """

    def __getattr__(name: str) -> Any:
        if name in public:
            target = public[name]
            module = importlib.import_module(target if target.startswith(".")
                                             else f".{target}", package)
            value = getattr(module, name)
            setattr(sys.modules[package], name, value)
            return value
        if not name.startswith("__"):
            try:
                return importlib.import_module(f".{name}", package)
            except ModuleNotFoundError as exc:
                if exc.name != f"{package}.{name}":
                    raise                       # the submodule exists but fails to import
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(public) | set(vars(sys.modules[package])))

    return __getattr__, __dir__
