"""One FMU export, as ``suspensionlab export --format fmu`` runs it: write, validate, verify.

The FMU is written first (it needs only a C compiler); with FMPy installed (the ``fmi``
extra) it is then validated by FMPy and, for a controller, run in FMPy beside the numpy
controller (`fmu_check`). Without FMPy both checks are reported as skipped.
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
    """`fmu_check.verify_controller`'s result; None if not run."""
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
        if v is not None:
            lines.append(f"verification ({v['runtime']}): max |FMU − numpy| = "
                         f"{v['max_abs_error']:.3g} (action units) on {v['observations']} "
                         f"observations, tolerance {v['tolerance']:g}: "
                         f"{'ok' if v['passed'] else 'FAILED'}")
        return lines


def export_fmu(policy: str, out: str | Path, name: str = "policy",
               verify: bool = True) -> FmuExport:
    """Write the controller FMU of --policy `policy` to `out`; check it if FMPy is there."""
    from .fmu_controller import export_controller_fmu

    path = Path(export_controller_fmu(policy, out, name))
    size = path.stat().st_size
    if not verify:
        return FmuExport(path, size, None, None, "--no-verify")
    try:
        import fmpy  # noqa: F401
    except ImportError:
        return FmuExport(path, size, None, None,
                         "FMPy not installed: pip install 'suspensionlab[fmi]'")
    from .fmu_check import validate, verify_controller

    problems = validate(path)
    return FmuExport(path, size, problems,
                     None if problems else verify_controller(path, policy))
