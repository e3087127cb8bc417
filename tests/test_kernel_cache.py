"""Numba's cache cannot go stale: it is keyed on every source a kernel can inline
(`common.kernel_cache`)."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from suspensionlab.common import kernel_cache
from test_layering import FILES, SRC, _imports

# The fused env step (rollout/fused.py) and the general path (the quarter car's own kernel)
# after 20 steps of an ISO road felt through the tyre damping c_w = 80.
SCRIPT = textwrap.dedent("""
    import json, os, sys
    from dataclasses import replace
    import numpy as np
    from suspensionlab.envs import SuspensionVectorEnv
    from suspensionlab.vehicle import PAPER

    kw = dict(max_steps=30, params=replace(PAPER, c_w=80.0))
    fast, general = SuspensionVectorEnv(4, "iso", **kw), SuspensionVectorEnv(4, "iso", **kw)
    assert fast._batch.loop.fused
    general._batch.loop.fused = False
    o1, _ = fast.reset(seed=5)
    o2, _ = general.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1.0, 1.0, (4, 2)).astype(np.float32)
        o1, o2 = fast.step(a)[0], general.step(a)[0]
    json.dump({"fused": o1.tolist(), "general": o2.tolist(),
               "cache": os.environ["NUMBA_CACHE_DIR"]}, sys.stdout)
""")


def _entries(folder: str) -> set[str]:
    return {str(p) for p in Path(folder).rglob("*.nbc")}


def test_an_edited_physics_function_reaches_every_kernel(tmp_path):
    """Edit the tyre damping's sign in the quarter car's derivative in a copy of the tree with
    warm caches: the fused step (which inlines it from another module) and the general path
    both change, and still agree to the bit."""
    src = tmp_path / "src"
    shutil.copytree(SRC, src / "suspensionlab", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(src), kernel_cache.ENV_VAR: str(tmp_path / "cache"),
           "SUSPENSIONLAB_NUM_THREADS": "1"}

    def run():
        out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                             text=True, timeout=900, check=True)
        return json.loads(out.stdout)

    before = run()
    assert before["fused"] == before["general"]
    entries = _entries(before["cache"])
    assert entries, "the kernels were not cached where configure() points numba"
    again = run()
    assert again == before
    assert _entries(before["cache"]) == entries, "the second run was not served by the cache"

    model = src / "suspensionlab" / "vehicle" / "quarter_car.py"
    text = model.read_text(encoding="utf-8")
    linear = "return v_b, v_w, F / m_b, (-F + f_r - k_w * x_w - c_w * v_w) / m_w"
    assert text.count(linear) == 1
    model.write_text(text.replace(linear, linear.replace("- c_w * v_w", "+ c_w * v_w")),
                     encoding="utf-8")
    after = run()
    assert after["cache"] != before["cache"]
    assert after["fused"] == after["general"]
    assert after["fused"] != before["fused"]


def _module(path: Path) -> str:
    return ".".join(path.relative_to(SRC.parent).with_suffix("").parts)


def test_every_cached_kernel_and_what_it_imports_is_in_the_keyed_sources():
    """A module that caches a kernel, and every module of the package it imports (lazily
    too, and so on), lies in `KERNEL_PACKAGES`, whose sources key the cache."""
    keyed = {f"suspensionlab.{p}" for p in kernel_cache.KERNEL_PACKAGES}
    by_name = {_module(p): p for p in FILES}
    cached = [p for p in FILES if "cache=True" in p.read_text(encoding="utf-8")]
    assert cached
    seen, todo = set(), [_module(p) for p in cached]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = by_name.get(name) or by_name.get(name + ".__init__")
        if path is None:
            continue                     # a name imported from a module, not a module
        for module, _ in _imports(path):
            if module.startswith("suspensionlab.") and module != "suspensionlab._version":
                todo.append(module)
    outside = sorted(n for n in seen if (n in by_name or n + ".__init__" in by_name)
                     and not n.startswith(tuple(k + "." for k in keyed)) and n not in keyed)
    assert not outside, f"kernel sources outside {kernel_cache.KERNEL_PACKAGES}: {outside}"


def test_the_cache_directory_follows_the_sources(tmp_path, monkeypatch):
    pkg = tmp_path / "suspensionlab"
    for sub in kernel_cache.KERNEL_PACKAGES:
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "m.py").write_text("x = 1\n")
    (pkg / "other.py").write_text("y = 1\n")
    first = kernel_cache.sources_digest(pkg)
    (pkg / "other.py").write_text("y = 2\n")             # outside the kernel packages
    assert kernel_cache.sources_digest(pkg) == first
    (pkg / "vehicle" / "m.py").write_text("x = 2\n")
    assert kernel_cache.sources_digest(pkg) != first
    (pkg / "vehicle" / "m.py").write_text("x = 1\n")
    assert kernel_cache.sources_digest(pkg) == first

    monkeypatch.setenv(kernel_cache.ENV_VAR, str(tmp_path / "root"))
    path = kernel_cache.configure()
    assert path.parent == tmp_path / "root" and path.is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(path)
    if "numba" in sys.modules:
        from numba.core import config
        assert config.CACHE_DIR == str(path)


def test_old_cache_directories_are_pruned(tmp_path):
    root = tmp_path / "root"
    old = [root / f"{kernel_cache.PREFIX}{i:02d}" for i in range(kernel_cache.KEEP + 3)]
    for i, p in enumerate(old):
        p.mkdir(parents=True)
        os.utime(p, (1e9 + i, 1e9 + i))                  # 2001: unused for years
    (root / "notes.txt").write_text("a user's file\n")
    kernel_cache._prune(root, keep=root / "new")
    assert sorted(p.name for p in root.iterdir()) == ["notes.txt"]


def test_all_but_the_most_recent_are_pruned(tmp_path):
    count = kernel_cache.KEEP + 2
    root = tmp_path / "root"
    now = time.time()
    for i in range(count):
        p = root / f"{kernel_cache.PREFIX}{i:02d}"
        p.mkdir(parents=True)
        os.utime(p, (now - i, now - i))
    kernel_cache._prune(root, keep=root / "new")
    assert sorted(p.name for p in root.iterdir()) == [
        f"{kernel_cache.PREFIX}{i:02d}" for i in range(kernel_cache.KEEP)]
