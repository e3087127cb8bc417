"""Where numba caches the compiled kernels: a directory keyed on every source they can inline.

Numba checks a cached kernel against the file that defines it, and nothing else. The kernels
inline functions of other modules (the fused env step in `rollout.fused` inlines the quarter
car's derivative, the rewards, the road store), so after an edit of one of those the cache
would hand back the old physics. `configure` points numba's cache (``NUMBA_CACHE_DIR``) at a
directory named by a hash of every source file of the packages that hold kernels
(`KERNEL_PACKAGES`): an edit of any of them starts an empty cache, which numba fills again on
first use. The layering rule (``tests/test_layering.py``) keeps those packages closed under
imports, and ``tests/test_kernel_cache.py`` checks that every cached kernel is defined in one
of them.

The package calls `configure` on import, before any kernel module imports numba; it imports
nothing heavy. Cache directories live under ``$SUSPENSIONLAB_CACHE_DIR`` (default
``$XDG_CACHE_HOME/suspensionlab`` or ``~/.cache/suspensionlab``); when a new one is made,
those unused for `KEEP_DAYS` days and all but the `KEEP` most recently used are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent
"""The suspensionlab package folder."""
KERNEL_PACKAGES = ("common", "vehicle", "roads", "actuation", "rollout")
"""The subpackages that define kernels and everything they import (the layers up to rollout)."""
ENV_VAR = "SUSPENSIONLAB_CACHE_DIR"
"""The folder that holds the cache directories (one per state of the kernel sources)."""
PREFIX = "kernels-"
KEEP = 8
"""Cache directories kept besides the one in use (editing the sources makes a new one)."""
KEEP_DAYS = 14.0
"""A cache directory unused this long is removed when a new one is made."""


def sources_digest(package: Path = PACKAGE) -> str:
    """sha256 over the relative path and bytes of every ``.py`` file of `KERNEL_PACKAGES`."""
    h = hashlib.sha256()
    for sub in KERNEL_PACKAGES:
        for path in sorted((package / sub).rglob("*.py")):
            h.update(path.relative_to(package).as_posix().encode() + b"\0")
            h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def cache_root() -> Path:
    """The folder of the cache directories (`ENV_VAR`, else the user's cache folder)."""
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "suspensionlab"


def _prune(root: Path, keep: Path) -> None:
    """Remove the cache directories beside `keep` unused for KEEP_DAYS or beyond the KEEP
    most recent (best effort: another process may be removing them too)."""
    try:
        others = [p for p in root.iterdir() if p.name.startswith(PREFIX) and p != keep]
        others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    old = time.time() - KEEP_DAYS * 86400.0
    for i, p in enumerate(others):
        try:
            if i >= KEEP or p.stat().st_mtime < old:
                shutil.rmtree(p, ignore_errors=True)
        except OSError:
            pass


def _usable(path: Path) -> bool:
    """Make `path` (and mark it used now); False if it cannot be written."""
    try:
        new = not path.is_dir()
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)
        if new:
            _prune(path.parent, path)
        return os.access(path, os.W_OK)
    except OSError:
        return False


def configure() -> Path | None:
    """Point numba's cache at the directory of the current kernel sources; returns it (None
    if no folder can be written: numba then caches beside the sources, as it does alone)."""
    name = PREFIX + sources_digest()[:20]
    user = getattr(os, "getuid", lambda: 0)()
    for root in (cache_root(), Path(tempfile.gettempdir()) / f"suspensionlab-{user}"):
        path = root / name
        if _usable(path):
            os.environ["NUMBA_CACHE_DIR"] = str(path)
            config = sys.modules.get("numba.core.config")
            if config is not None:          # numba imported before us: it read the variable
                config.CACHE_DIR = str(path)
            return path
    return None
