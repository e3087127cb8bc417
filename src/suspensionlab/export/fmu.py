"""An FMI 2.0 Co-Simulation FMU from a model's variables and C code: XML, build, zip.

A `FmuModel` is what differs between FMUs: its real variables (inputs, outputs,
parameters, in value-reference order) and its C (``model.c`` and any helper files, written
against the ``model.h`` this module generates). `write_fmu` adds the rest:

====================================  ==============================================
file in the .fmu (a zip)              content
====================================  ==============================================
``modelDescription.xml``              FMI 2.0, Co-Simulation; units, variables,
                                      model structure, default experiment
``sources/fmi2_cs.c``                 the FMI API (`fmi2_source.WRAPPER`)
``sources/model.h``                   value references (``VR_<name>``), kinds, counts
``sources/model_variables.c``         start values, kinds and names by value reference
``sources/model.c`` …                 the model's own C
``binaries/<platform>/<id>.<ext>``    those sources built with the system C compiler
                                      (`BUILD_FLAGS`), for this platform only
====================================  ==============================================

Variables: inputs are continuous with a start value; outputs continuous, calculated,
listed in ModelStructure with the inputs they depend on; parameters fixed, exact. Units
are written in Modelica's ASCII notation (``N.s/m``, ``m/s2``) with their SI base units.
The GUID is a SHA-256 of everything the FMU is built from (variables and C), so the same
export gives the same GUID and any change of weights, gains or layout a new one. The zip
has fixed timestamps and no date in the XML: an export is reproducible byte for byte up
to the compiler's output.
"""

from __future__ import annotations

import hashlib
import io
import os
import platform as _platform
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .._version import __version__
from ..common.files import atomic_write_bytes, check_output_file
from ..common.validation import InputError
from ..roads.paper_grid import PAPER_DT
from .fmi2_source import WRAPPER, WRAPPER_NAME

BUILD_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared",
               "-fvisibility=hidden")
"""Flags of the binary in the FMU (no fused multiply-add, so float64 results are the
same as numpy's operation by operation; only the FMI functions are exported)."""
UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1}, "W": {"kg": 1, "m": 2, "s": -3},
    "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2}, "rad": {"rad": 1},
    "s": {"s": 1}, "kg": {"kg": 1}, "kg.m2": {"kg": 1, "m": 2},
}
"""FMI unit name → SI base-unit exponents (`<UnitDefinitions>`)."""
_KINDS = {"input": 0, "output": 1, "parameter": 2}


@dataclass(frozen=True)
class Variable:
    """One real variable of an FMU."""

    name: str
    """Variable name (flat naming: a C identifier here, so also the ``VR_`` macro)."""
    causality: str
    """"input", "output" or "parameter"."""
    unit: str
    """FMI unit name (a key of `UNITS`), or "" for a dimensionless value."""
    description: str
    """One line: what it is."""
    start: float | None = None
    """Start value (inputs and parameters; None for outputs)."""
    depends: tuple[str, ...] = ()
    """Outputs: the inputs it depends on directly in step mode (ModelStructure/Outputs)."""
    initial_depends: tuple[str, ...] | None = None
    """Outputs: the inputs it depends on at initialization (InitialUnknowns; a state set
    from an input at initialization depends on it); None: as `depends`."""


@dataclass(frozen=True)
class FmuModel:
    """What one FMU computes: its variables and its C."""

    identifier: str
    """modelIdentifier: the binary's file stem and the FMU's name (a C identifier)."""
    model_name: str
    """modelName, shown by the importing tool."""
    description: str
    """The model's description attribute (one paragraph)."""
    variables: tuple[Variable, ...]
    """All real variables; the value reference of each is its index."""
    sources: dict[str, str]
    """C file name → text (``model.c`` and helpers) besides the generated ones."""
    n_states: int = 0
    """Continuous state size of the model (0: a stateless map)."""
    step_size: float = PAPER_DT
    """DefaultExperiment stepSize [s]: the seed's control step unless the model says."""
    stop_time: float = 10.0
    """DefaultExperiment stopTime [s]."""
    extra_files: dict[str, bytes] = field(default_factory=dict)
    """Further files of the zip (e.g. documentation/…) by path."""

    def index(self, name: str) -> int:
        """Value reference of the named variable."""
        return [v.name for v in self.variables].index(name)


def platform_folder() -> tuple[str, str]:
    """(binaries/ folder name, shared-library suffix) of this platform, FMI 2.0 names."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    machine = _platform.machine().lower()
    if sys.platform.startswith("win"):
        return f"win{bits}", ".dll"
    if sys.platform == "darwin":
        return ("darwin64" if machine in ("x86_64", "amd64") else f"{machine}-darwin"), ".dylib"
    if machine in ("x86_64", "amd64", "i386", "i686"):
        return f"linux{bits}", ".so"
    return f"{machine}-linux", ".so"


def guid(model: FmuModel) -> str:
    """``{8-4-4-4-12}`` hex of the SHA-256 of the model's variables and C."""
    h = hashlib.sha256()
    h.update(f"{model.identifier}\0{model.n_states}\0".encode())
    for v in model.variables:
        h.update(repr((v.name, v.causality, v.unit, v.start, v.depends,
                       v.initial_depends)).encode())
    for name in sorted(model.sources):
        h.update(f"\0{name}\0{model.sources[name]}".encode())
    d = h.hexdigest()
    return "{" + f"{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}" + "}"


def _check(model: FmuModel) -> None:
    names = [v.name for v in model.variables]
    if len(set(names)) != len(names):
        raise ValueError(f"FMU {model.identifier}: duplicate variable names")
    inputs = {v.name for v in model.variables if v.causality == "input"}
    for v in model.variables:
        if v.causality not in _KINDS or (v.unit and v.unit not in UNITS):
            raise ValueError(f"variable {v.name}: causality {v.causality!r}, unit {v.unit!r}")
        if (v.start is None) != (v.causality == "output"):
            raise ValueError(f"variable {v.name}: a start value is for inputs and parameters")
        extra = (set(v.depends) | set(v.initial_depends or ())) - inputs
        if extra:
            raise ValueError(f"variable {v.name}: depends on {extra}, not inputs")


def _real(x: float) -> str:
    return repr(float(x))


def model_description(model: FmuModel) -> str:
    """The modelDescription.xml text (FMI 2.0, Co-Simulation)."""
    _check(model)
    files = [WRAPPER_NAME, "model_variables.c", *sorted(n for n in model.sources
                                                         if n.endswith(".c"))]
    units = sorted({v.unit for v in model.variables if v.unit})
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(model.model_name)}'
           f' guid="{guid(model)}" description={quoteattr(model.description)}'
           f' generationTool="suspensionlab {__version__}" variableNamingConvention="flat"'
           ' numberOfEventIndicators="0">',
           f'  <CoSimulation modelIdentifier="{model.identifier}"'
           ' canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"'
           ' maxOutputDerivativeOrder="0" canRunAsynchronuously="false"'
           ' canBeInstantiatedOnlyOncePerProcess="false"'
           ' canNotUseMemoryManagementFunctions="false" canGetAndSetFMUstate="true"'
           ' canSerializeFMUstate="true" providesDirectionalDerivative="false">',
           '    <SourceFiles>',
           *(f'      <File name="{f}"/>' for f in files),
           '    </SourceFiles>',
           '  </CoSimulation>',
           '  <UnitDefinitions>']
    for u in units:
        base = " ".join(f'{k}="{e}"' for k, e in UNITS[u].items())
        out.append(f'    <Unit name="{u}"><BaseUnit {base}/></Unit>')
    out += ['  </UnitDefinitions>',
            '  <LogCategories>',
            '    <Category name="logStatusError" description="errors, always logged"/>',
            '    <Category name="logAll" description="every message"/>',
            '  </LogCategories>',
            f'  <DefaultExperiment startTime="0" stopTime="{_real(model.stop_time)}"'
            f' stepSize="{_real(model.step_size)}"/>',
            '  <ModelVariables>']
    for vr, v in enumerate(model.variables):
        attrs = {"input": 'causality="input" variability="continuous"',
                 "output": 'causality="output" variability="continuous" initial="calculated"',
                 "parameter": 'causality="parameter" variability="fixed" initial="exact"'}
        real = (f' unit="{v.unit}"' if v.unit else "") + (
            f' start="{_real(v.start)}"' if v.start is not None else "")
        out += [f'    <!-- {vr + 1} -->',
                f'    <ScalarVariable name="{v.name}" valueReference="{vr}"'
                f' description={quoteattr(v.description)} {attrs[v.causality]}>',
                f'      <Real{real}/>',
                '    </ScalarVariable>']
    index = {v.name: i + 1 for i, v in enumerate(model.variables)}
    outputs = [v for v in model.variables if v.causality == "output"]
    deps = {v.name: " ".join(str(index[d]) for d in v.depends) for v in outputs}
    init = {v.name: deps[v.name] if v.initial_depends is None else
            " ".join(str(index[d]) for d in v.initial_depends) for v in outputs}
    out += ['  </ModelVariables>', '  <ModelStructure>', '    <Outputs>',
            *(f'      <Unknown index="{index[v.name]}" dependencies="{deps[v.name]}"/>'
              for v in outputs),
            '    </Outputs>', '    <InitialUnknowns>',
            *(f'      <Unknown index="{index[v.name]}" dependencies="{init[v.name]}"/>'
              for v in outputs),
            '    </InitialUnknowns>', '  </ModelStructure>', '</fmiModelDescription>']
    return "\n".join(out) + "\n"


def model_header(model: FmuModel) -> str:
    """sources/model.h: value references, counts and the model's three functions."""
    n = len(model.variables)
    vrs = "\n".join(f"#define VR_{v.name} {i}" for i, v in enumerate(model.variables))
    return f"""/* model.h: the variables of FMU {model.identifier}. Generated file; do not edit. */
#ifndef SUSPENSIONLAB_MODEL_H
#define SUSPENSIONLAB_MODEL_H

#define MODEL_IDENTIFIER "{model.identifier}"
#define MODEL_GUID "{guid(model)}"
#define MODEL_N_REAL {n}
#define MODEL_N_STATE {model.n_states}
#define MODEL_N_STATE_ALLOC {max(1, model.n_states)}
#define MODEL_INPUT 0
#define MODEL_OUTPUT 1
#define MODEL_PARAMETER 2

/* Value references (index into the model's real values r[]). */
{vrs}

extern const unsigned char model_kind[MODEL_N_REAL];
extern const double model_start[MODEL_N_REAL];
extern const char *const model_name[MODEL_N_REAL];

/* Outputs into r[] from the inputs, parameters (r[]) and state x[]: -1, or the value
   reference of a value that is not allowed, with *why saying what is allowed. */
int model_outputs(double r[], const double x[], const char **why);
/* The state at the end of initialization. */
void model_initialize(const double r[], double x[]);
/* Advance x[] from t to t + h with the inputs held: -1, or as model_outputs. */
int model_step(const double r[], double x[], double t, double h, const char **why);

#endif
"""


def model_variables_source(model: FmuModel) -> str:
    """sources/model_variables.c: kinds, start values and names by value reference."""
    kinds = ", ".join(str(_KINDS[v.causality]) for v in model.variables)
    starts = ",\n    ".join(f"{v.start if v.start is not None else 0.0!r}  /* {v.name} */"
                            for v in model.variables)
    names = ",\n    ".join(f'"{v.name}"' for v in model.variables)
    return f"""/* model_variables.c: FMU {model.identifier}. Generated file; do not edit. */
#include "model.h"

const unsigned char model_kind[MODEL_N_REAL] = {{{kinds}}};
const double model_start[MODEL_N_REAL] = {{
    {starts}
}};
const char *const model_name[MODEL_N_REAL] = {{
    {names}
}};
"""


def all_sources(model: FmuModel) -> dict[str, str]:
    """Every file of sources/ by name."""
    return {WRAPPER_NAME: WRAPPER, "model.h": model_header(model),
            "model_variables.c": model_variables_source(model), **model.sources}


def build_binary(sources: dict[str, str], identifier: str, workdir: Path,
                 flags: tuple[str, ...] = BUILD_FLAGS) -> Path:
    """Compile `sources` in `workdir` into the FMU's shared library; returns its path.

    Raises `InputError` when there is no C compiler and RuntimeError with the compiler's
    message when the build fails.
    """
    from .c_export import find_compiler

    cc = find_compiler()
    if cc is None:
        raise InputError("--format fmu: no C compiler found; set CC or install cc, gcc or "
                         "clang (the FMU's binary is built from its C sources)")
    src = workdir / "sources"
    src.mkdir(parents=True, exist_ok=True)
    for name, text in sources.items():
        (src / name).write_text(text, encoding="utf-8")
    out = workdir / f"{identifier}{platform_folder()[1]}"
    cmd = [cc, *flags, "-I", str(src), *(str(src / n) for n in sorted(sources)
                                         if n.endswith(".c")), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return out


def _zip(entries: dict[str, tuple[bytes, int]]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(entries):
            data, mode = entries[name]
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100000 | mode) << 16
            zf.writestr(info, data)
    return buf.getvalue()


def check_fmu_path(path: str | os.PathLike[str]) -> Path:
    """Raise `InputError` unless `path` can be written as a .fmu file."""
    given = Path(path)
    if given.is_dir():
        raise InputError(f"--out = {os.fspath(path)!r}: is a folder; must be the .fmu file "
                         "to write (e.g. out/policy.fmu)")
    if given.suffix.lower() != ".fmu":
        raise InputError(f"--out = {os.fspath(path)!r}: must end in .fmu (the FMU file to "
                         "write)")
    return check_output_file(given, "--out")


def write_fmu(model: FmuModel, path: str | os.PathLike[str]) -> Path:
    """Build `model`'s binary for this platform and write the .fmu zip atomically."""
    path = check_fmu_path(path)
    xml = model_description(model)
    sources = all_sources(model)
    folder, suffix = platform_folder()
    with tempfile.TemporaryDirectory(prefix="suspensionlab-fmu-") as tmp:
        binary = build_binary(sources, model.identifier, Path(tmp)).read_bytes()
    entries = {"modelDescription.xml": (xml.encode("utf-8"), 0o644),
               f"binaries/{folder}/{model.identifier}{suffix}": (binary, 0o755),
               **{f"sources/{n}": (t.encode("utf-8"), 0o644) for n, t in sources.items()},
               **{n: (b, 0o644) for n, b in model.extra_files.items()}}
    return atomic_write_bytes(path, _zip(entries))
