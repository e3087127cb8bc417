"""One FMU export, as ``suspensionlab export --format fmu`` runs it: write, validate, verify.

The FMU is written first (it needs only a C compiler); with FMPy installed (the ``fmi``
extra) it is then validated by FMPy and run in FMPy: a controller beside the numpy
controller, a plant beside the native vehicle model on a closed loop (`fmu_check`).
Without FMPy both checks are reported as skipped.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class FmuExport:
    """What an FMU export wrote and what the checks found."""

    path: Path
    """The .fmu file."""
    size: int
    """Its size [bytes]."""
    validation: list[str] | None
    """FMPy's problems (empty: valid); None if not checked."""
    verification: dict | None
    """`fmu_check.verify_controller`'s or `verify_plant`'s result; None if not run."""
    skipped: str = ""
    """Why the checks did not run, if they did not."""

    @property
    def passed(self) -> bool:
        """True unless a check ran and failed."""
        return not self.validation and (self.verification or {}).get("passed", True)

    def report(self) -> list[str]:
        """The lines the CLI prints."""
        lines = [f"{'fmu':<20} {self.path} ({self.size} bytes)"]
        if self.skipped:
            return [*lines, f"validation, verification: skipped ({self.skipped})"]
        if self.validation is not None:
            lines.append("validation (FMPy): " + ("no problems" if not self.validation else
                                                  "; ".join(self.validation)))
        v = self.verification
        if v is not None and "driver" in v:
            lines.append(f"verification ({v['runtime']}): max |FMU − native| = "
                         f"{v['max_abs_error']:.3g} (relative to max(1, |signal|); worst "
                         f"{v['worst']} of {v['outputs']} outputs) over {v['observations']} "
                         f"steps of {v['driver']} on a class-E road, tolerance "
                         f"{v['tolerance']:g}: {'ok' if v['passed'] else 'FAILED'}")
        elif v is not None:
            lines.append(f"verification ({v['runtime']}): max |FMU − numpy| = "
                         f"{v['max_abs_error']:.3g} (action units) on {v['observations']} "
                         f"observations, tolerance {v['tolerance']:g}: "
                         f"{'ok' if v['passed'] else 'FAILED'}")
        return lines


def export_fmu(policy: str, out: str | Path, name: str = "policy",
               verify: bool = True) -> FmuExport:
    """Write the controller FMU of --controller `policy` to `out`; check it if FMPy is there."""
    from .fmu_controller import export_controller_fmu

    path = Path(export_controller_fmu(policy, out, name))
    return _checked(path, verify, lambda check: check.verify_controller(path, policy))


def export_plant(vehicle, out: str | Path, name: str = "plant",
                 verify: bool = True) -> FmuExport:
    """Write the plant FMU of `vehicle` to `out`; check it if FMPy is there (validation,
    and the FMU against the native model on a closed loop, `fmu_check.verify_plant`)."""
    from .fmu_plant import export_plant_fmu

    path = Path(export_plant_fmu(vehicle, out, name))
    return _checked(path, verify, lambda check: check.verify_plant(path, vehicle))


def _checked(path: Path, verify: bool, run) -> FmuExport:
    """The export at `path` with FMPy's validation and `run(fmu_check)`'s verification."""
    size = path.stat().st_size
    if not verify:
        return FmuExport(path, size, None, None, "--no-verify")
    try:
        import fmpy  # noqa: F401
    except ImportError:
        return FmuExport(path, size, None, None,
                         "FMPy not installed: pip install 'suspensionlab[fmi]'")
    from . import fmu_check

    problems = fmu_check.validate(path)
    return FmuExport(path, size, problems, None if problems else run(fmu_check))
