"""A running sweep's progress: one line per finished trial, with the best trial so far.

::

    sweep tiny: 4 of 4 trials to run (0 finished before), 2 at a time on the local Ray
    trial t0001 [1/4] seed 1 tau=0.01: iso_E.mean_abs_v_b -12.31 %, 41.2 s; best -12.31 % t0001
    trial t0000 [2/4] seed 0 tau=0.01: iso_E.mean_abs_v_b -14.02 %, 43.0 s; best -14.02 % t0000
    trial t0002 [3/4] failed: ValueError: ...

The score is the trial's value of the sweep's selection metric (`results.selection_metric`:
% vs passive, lower is better); the time is its training wall-clock (over resumes).
`TrialLog` keeps the count and the best and makes the lines. `Watcher` feeds it while Ray
Tune runs: a thread of the driver that looks for new ``result.json`` files in the trials'
folders (`trial.run_trial` writes one, atomically, as a trial finishes), so the lines do
not depend on Tune's callbacks (a restored Tune experiment would bring back the ones it
pickled) and come out the same on a cluster with a shared sweep folder. The trials a
resumed sweep finished before are written first, marked so.
"""

from __future__ import annotations

import math
import os
import sys
import threading
from pathlib import Path
from typing import Any, TextIO

from .results import selection_metric
from .spec import SweepSpec


def _params(result: dict[str, Any]) -> str:
    """The trial's searched point without its seed, as ``name=value`` (fixed fields are the
    same for all; the group label names just the searched ones)."""
    group = result.get("group", "")
    return "" if group in ("", "default") else " " + group.replace(",", " ")


class TrialLog:
    """Counts a sweep's finished trials and keeps the best; `line` is each one's line."""

    def __init__(self, spec: SweepSpec, total: int, stream: TextIO | None = None) -> None:
        self.spec = spec
        self.total = total
        self.stream = stream
        self.done = 0
        self.seen: set[str] = set()
        self.best: tuple[float, str] | None = None

    def line(self, result: dict[str, Any], before: bool = False) -> str:
        """The line of a finished trial's result (`trial.run_trial`'s dict); counts it."""
        key = str(result.get("key", "?"))
        self.seen.add(key)
        self.done += 1
        select = selection_metric(self.spec, [result])
        score = result.get("metrics", {}).get(select)
        seed = result.get("params", {}).get("seed")
        head = (f"trial {key} [{self.done}/{self.total}]"
                + ("" if seed is None else f" seed {seed}") + _params(result))
        if score is None or not math.isfinite(score):
            text = f"{select} n/a"
        else:
            text = f"{select} {score:+.2f} %"
            if self.best is None or score < self.best[0]:
                self.best = (float(score), key)
        wall = result.get("wall_s")
        text += "" if wall is None else f", {float(wall):.1f} s"
        if before:
            text += " (finished before)"
        best = "" if self.best is None else f"; best {self.best[0]:+.2f} % {self.best[1]}"
        return f"{head}: {text}{best}"

    def failed(self, key: str, error: str) -> str:
        """The line of a trial that failed (its error's first line); counts it."""
        self.seen.add(key)
        self.done += 1
        return f"trial {key} [{self.done}/{self.total}] failed: {error}"

    def write(self, text: str) -> None:
        """`text` as one line on the stream (stderr if none was given), at once."""
        stream = self.stream or sys.stderr
        print(text, file=stream, flush=True)


class Watcher:
    """Writes `log`'s line for each trial folder's result as it appears (every `every_s`
    seconds, and once more at `stop`), in the order the results were written."""

    def __init__(self, log: TrialLog, folders: list[Path], every_s: float = 0.5) -> None:
        self.log = log
        self.folders = list(folders)
        self.every_s = every_s
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    def scan(self) -> None:
        """Write the line of every result that appeared since the last scan."""
        from .trial import RESULT_FILE, stored_result

        with self._lock:
            new = []
            for folder in self.folders:
                path = folder / RESULT_FILE
                if folder.name in self.log.seen or not path.is_file():
                    continue
                result = stored_result(folder)
                if result is not None:
                    new.append((os.stat(path).st_mtime_ns, result))
            for _, result in sorted(new, key=lambda item: item[0]):
                self.log.write(self.log.line(result))

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            self.scan()

    def start(self) -> None:
        """Watch in a daemon thread."""
        self._thread = threading.Thread(target=self._run, name="sweep-progress", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop watching, after a last scan."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.scan()


def start_line(spec: SweepSpec, total: int, finished: int, at_once: int | None,
               where: str) -> str:
    """The sweep's first line: how many trials, how many done before, how many at once."""
    at = "" if at_once is None else f", {at_once} at a time"
    return (f"sweep {spec.name}: {total - finished} of {total} trials to run ({finished} "
            f"finished before){at} on {where}")
