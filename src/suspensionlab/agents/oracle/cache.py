"""Oracle sequences for a batch of roads: identical roads optimised once, results cached.

A cache file ``<cache_dir>/<label>_<objective>_K<K>_<hash>.npz`` holds the
optimised actions and objectives; the hash covers everything the result
depends on: the road inputs themselves (so the road seeds, the generator and
the sampling), the vehicle parameters, dt, steps, substeps, the optimiser
settings, any warm-start sequences and `CACHE_VERSION`. Files are written atomically (temp file,
fsync, rename, folder fsync). A file that cannot be read (truncated, not a zip,
a missing or malformed array, non-finite numbers, not a regular file: read by
`common.reading`) or does not match the batch's shape is ignored, recomputed and
rewritten: the cache heals (a path that is not a regular file is not written).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import stat
import zipfile
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ...common.files import atomic_write_bytes
from ...common.kernel_cache import cache_root
from ...common.limits import memory_limit
from ...common.reading import open_regular_file
from ...common.validation import require
from ...roads.paper import PAPER_DT, PAPER_STEPS
from ...vehicle.params import PAPER, QuarterCarParams
from .optimize import OracleConfig, OracleResult, optimize_sequences, run_bound

CACHE_VERSION = 3
"""Bumped when the optimiser changes what a cached file would hold."""


def default_cache_dir() -> Path:
    """Where `compare` and `frontier` keep oracle results unless told (``--cache-dir``):
    ``oracle/`` in the user's cache folder, ``$SUSPENSIONLAB_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/suspensionlab``, else ``~/.cache/suspensionlab`` (the folder of the
    compiled kernels, `common.kernel_cache.cache_root`). Every file is keyed on all it
    depends on (`cache_key`), so runs anywhere share it safely."""
    return cache_root() / "oracle"



def cache_key(road: np.ndarray, params: QuarterCarParams, dt: float, steps: int,
              substeps: int, config: OracleConfig, initial: Sequence[np.ndarray] = (),
              vehicle=None) -> str:
    """Hex digest (16 characters) of everything an oracle result depends on (a half or
    full car: its name and parameters instead of `params`)."""
    h = hashlib.sha256()
    for a in (road, *initial):
        a = np.ascontiguousarray(a, dtype=np.float64)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    meta = {"params": asdict(params), "dt": float(dt), "steps": int(steps),
            "substeps": int(substeps), "config": asdict(config), "version": CACHE_VERSION}
    if _is_car(vehicle):
        meta["params"], meta["vehicle"] = asdict(vehicle.params), vehicle.name
    h.update(json.dumps(meta, sort_keys=True).encode())
    return h.hexdigest()[:16]


def _is_car(vehicle) -> bool:
    return vehicle is not None and getattr(vehicle, "n_corners", 1) > 1


def cache_path(cache_dir: str | Path, label: str, road: np.ndarray, params: QuarterCarParams,
               dt: float, steps: int, substeps: int, config: OracleConfig,
               initial: Sequence[np.ndarray] = (), vehicle=None) -> Path:
    """File name for one batch of roads (label, e.g. "paper_hump", is sanitised)."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "-", f"{label}_{config.objective}").strip("-")
    key = cache_key(road, params, dt, steps, substeps, config, initial, vehicle)
    return Path(cache_dir) / f"{safe}_K{road.shape[0]}_{key}.npz"


def _load(path: Path, shape: tuple[int, ...] | None = None) -> OracleResult | None:
    """The cached result, or None if the file is unreadable, malformed or of another shape."""
    try:
        with open_regular_file(path, "an oracle cache file", memory_limit()) as fh, \
                np.load(fh, allow_pickle=False) as z:
            res = OracleResult(actions=np.asarray(z["actions"], dtype=np.float64),
                               objective=np.asarray(z["objective"], dtype=np.float64),
                               passive_objective=np.asarray(z["passive_objective"],
                                                            dtype=np.float64),
                               history=np.asarray(z["history"]), seconds=float(z["seconds"]),
                               **{f: np.asarray(z[f], dtype=np.float64)
                                  for f in ("start_gap", "projected_gradient") if f in z})
    except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile,
            zipfile.LargeZipFile):
        return None
    k = res.actions.shape[0] if res.actions.ndim else -1
    if shape is not None and res.actions.shape != shape:
        return None
    ok = (res.objective.shape == (k,) and res.passive_objective.shape == (k,)
          and np.isfinite(res.actions).all() and np.isfinite(res.objective).all())
    return res if ok else None


def _save(path: Path, res: OracleResult) -> None:
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return                              # a pipe or folder in its place: not cached
    except (FileNotFoundError, NotADirectoryError):
        pass
    buf = io.BytesIO()
    np.savez(buf, actions=res.actions, objective=res.objective,
             passive_objective=res.passive_objective, history=res.history,
             seconds=np.float64(res.seconds),
             **{f: getattr(res, f) for f in ("start_gap", "projected_gradient")
                if getattr(res, f) is not None})
    atomic_write_bytes(path, buf.getvalue())


def _car_result(vehicle, heights: np.ndarray, dt: float, steps: int, substeps: int,
                config: OracleConfig, initial: Sequence[np.ndarray]) -> OracleResult:
    from .lbfgs import car_bound_sequences

    return run_bound(lambda bound: car_bound_sequences(vehicle, heights, dt, steps, substeps,
                                                       bound, initial=initial), config)


def oracle_sequences(road: np.ndarray, params: QuarterCarParams = PAPER, dt: float = PAPER_DT,
                     steps: int = PAPER_STEPS, substeps: int = 1,
                     config: OracleConfig | None = None, cache_dir: str | Path | None = None,
                     label: str = "oracle", initial: Sequence[np.ndarray] = (),
                     vehicle=None) -> tuple[OracleResult, bool]:
    """`optimize_sequences` on the distinct roads of a batch, through an optional cache.

    Parameters
    ----------
    road : ndarray, shape (K, steps·substeps + 1), [m]
        As `simulation.road_inputs` returns it.
    params, dt, steps, substeps, config
        As `optimize_sequences`.
    cache_dir : str or Path, optional
        Read and write results here (no caching if None).
    label : str
        Prefix of the cache file name (protocol and scenario).
    initial : sequence of ndarray, each (K, steps, 2)
        Warm-start action sequences (e.g. a classic law's on the same roads), one
        more restart each.
    vehicle : HalfCar or FullCar, optional
        A car instead of the quarter car `params`: road is then the heights under each
        corner (K, C, steps·substeps + 1) (`rollout.engine.sample_roads`), the actions
        (K, steps, 2·C), and only the L-BFGS-B method runs (`lbfgs.car_bound_sequences`).

    Returns
    -------
    result : OracleResult
        For all K roads (rows of identical roads share one optimisation).
    cached : bool
        True if read from the cache.
    """
    config = OracleConfig() if config is None else config
    road = np.asarray(road, dtype=np.float64)
    car = _is_car(vehicle)
    require(not car or config.method == "lbfgsb", "oracle method", config.method,
            "lbfgsb on a half or full car")
    path = None
    if cache_dir is not None:
        path = cache_path(cache_dir, label, road, params, dt, steps, substeps, config, initial,
                          vehicle)
        res = (_load(path, (road.shape[0], steps, 2 * (vehicle.n_corners if car else 1)))
               if path.is_file() else None)
        if res is not None:
            return res, True
    unique, first, inverse = np.unique(road, axis=0, return_index=True, return_inverse=True)
    inverse = np.asarray(inverse).reshape(-1)
    init = [np.asarray(a)[first] for a in initial]
    if car:
        res = _car_result(vehicle, unique, dt, steps, substeps, config, init)
    else:
        res = optimize_sequences(unique, params, dt, steps, substeps, config, initial=init)
    per_road = {f: None if getattr(res, f) is None else getattr(res, f)[inverse]
                for f in ("start_gap", "projected_gradient")}
    res = OracleResult(actions=res.actions[inverse], objective=res.objective[inverse],
                       passive_objective=res.passive_objective[inverse], history=res.history,
                       seconds=res.seconds, **per_road)
    if path is not None:
        _save(path, res)
    return res, False
