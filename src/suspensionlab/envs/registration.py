"""The Gymnasium ids of the envs (the quarter car, ISO and the seed's set-up; half and full
car), and how they are registered without importing Gymnasium early.

Only each id's current version is registered (docs/changelog.md, "Environment versions"):
``gymnasium.make("suspensionlab/HalfCar-v0")`` then fails with Gymnasium's own
``DeprecatedEnv`` error naming ``HalfCar-v1`` (v0 had pitch positive nose up; ISO 8855's
nose down is v1), as Gymnasium does for its own retired versions.

Gymnasium 1.x knows a third-party id only once something has called `gymnasium.register`
for it: it reads no plugin entry points (0.26–0.29 called the ``gymnasium.envs``
entry-point group at import; 1.0 removed that loader, and nothing in 1.x reads the group).
Importing Gymnasium costs about 0.5 s, which the command line and ``import suspensionlab``
should not pay, so:

- `register_when_imported` (run by importing ``suspensionlab`` or ``suspensionlab.envs``)
  registers the ids at once if Gymnasium is imported already, else the moment it is (a
  one-shot import hook, `_RegisterOnImport`); it imports nothing itself. So
  ``import suspensionlab`` and ``import gymnasium``, in either order, then
  ``gymnasium.make(id)`` work as they always did;
- with nothing of ours imported, Gymnasium's own ``"module:id"`` form imports the module
  first: ``gymnasium.make("suspensionlab:suspensionlab/QuarterCar-v0")``.
"""

from __future__ import annotations

import importlib.util
import sys
import warnings

ENTRY_POINT = "suspensionlab.envs.suspension_env:SuspensionEnv"
VECTOR_ENTRY_POINT = "suspensionlab.envs.vector_env:SuspensionVectorEnv"

ENV_IDS: dict[str, str] = {
    "suspensionlab/QuarterCar-v0": "iso",
    "suspensionlab/QuarterCarPaper-v0": "paper",
    "suspensionlab/HalfCar-v1": "half",
    "suspensionlab/FullCar-v1": "full",
}
"""Registered id → `EnvConfig` preset."""

GYMNASIUM = "gymnasium"
"""The module whose import `register_when_imported` waits for."""


def register_envs() -> None:
    """Register `ENV_IDS` with Gymnasium (single and vector entry points); idempotent.

    Imports Gymnasium. No ``max_episode_steps``: the envs truncate at their own
    ``max_steps``, which a keyword argument to `gymnasium.make` may change.
    """
    import gymnasium as gym

    for env_id, preset in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                     kwargs={"config": preset})


def register_when_imported() -> None:
    """Register `ENV_IDS` now if Gymnasium is imported, else right after it is; idempotent.

    Imports nothing: while Gymnasium is not imported this only puts a `_RegisterOnImport`
    at the front of ``sys.meta_path`` (once), which removes itself at Gymnasium's import.
    """
    if GYMNASIUM in sys.modules:
        register_envs()
    elif not any(isinstance(f, _RegisterOnImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnImport())


class _RegisterOnImport:
    """A one-shot meta-path finder: at the import of Gymnasium it takes itself out of
    ``sys.meta_path``, lets the other finders find Gymnasium as usual and has its loader
    call `register_envs` once Gymnasium's ``__init__`` has run. Every other import is
    passed on untouched (``find_spec`` returns None)."""

    def find_spec(self, fullname: str, path=None, target=None):
        if fullname != GYMNASIUM:
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        exec_module = loader.exec_module

        def exec_then_register(module) -> None:
            exec_module(module)
            del loader.exec_module                  # back to the loader's own method
            try:
                register_envs()
            except Exception as exc:  # a bug of ours must not make Gymnasium unimportable
                warnings.warn(f"suspensionlab: registering the Gymnasium ids failed: "
                              f"{type(exc).__name__}: {exc}", RuntimeWarning, stacklevel=2)

        loader.exec_module = exec_then_register
        return spec
