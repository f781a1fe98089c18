"""Build an FMI 2.0 or FMI 3.0 co-simulation FMU from a [`ModelSpec`][auvlab.fmu.spec.ModelSpec].

Steps ([`build_fmu()`][auvlab.fmu.build.build_fmu]):

1. write ``model_vars.h`` (value-reference macros and the variable table for the C layer)
   and ``modelDescription.xml`` from the same Python table; one writer serves both FMI
   versions, what differs between them is the table [`FMI`][auvlab.fmu.build.FMI];
2. gather the C sources: the FMI adapter ``fmi2_cs.c`` (or ``fmi3_cs.c``), the
   version-neutral layer core ``fmu_core.c`` + ``fmu_core.h`` and ``model_api.h`` from
   [`sources_dir()`][auvlab.fmu.build.sources_dir] (the repository's top-level ``fmu/``
   folder, installed as ``auvlab.fmu.sources``), the model core from the same folder or
   from the ``core_dir`` given, plus the FMI standard headers of the version copied from
   the installed fmpy package (``fmpy/c-code/``) — they are not kept in this repository;
3. compile them with the system C compiler
   ([`compiler_command()`][auvlab.fmu.build.compiler_command]: ``$CC`` or ``gcc``;
   ``-shared -fPIC -O2 -std=c99 -fvisibility=hidden``, linked with ``-lm``);
4. zip ``modelDescription.xml``, ``sources/`` and ``binaries/<platform>/<id>.<ext>`` into
   ``<model_identifier>.fmu`` (FMI 3.0: ``<model_identifier>_fmi3.fmu``), written atomically.

The GUID (FMI 3.0: instantiation token) is a hash of the FMI 2.0 model description and
the sources, so a rebuild of the same model gives the same GUID.
"""

from __future__ import annotations

import math
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from auvlab.errors import ParameterError
from auvlab.fmu.spec import UNITS, ModelSpec, Scalar, arrays, expand
from auvlab.results.io import atomic_open

#: The version-neutral core shared by both adapters (state machine, get/set, stepping, FMU state).
CORE_SOURCES = ("fmu_core.c", "fmu_core.h", "model_api.h")
#: Defined for the binary auvlab ships: bind libm's exp/log/pow to their glibc 2.2.5
#: (x86_64) versions, so the FMU needs no glibc newer than 2.17 (model_api.h).
SHIPPED_DEFINES = ("AUVLAB_GLIBC_COMPAT",)
#: CMake settings a rebuild through fmpy.build.build_platform_binary needs: fmpy's
#: CMakeLists.txt links no libraries (it ignores buildDescription.xml's <Library>).
REBUILD_CMAKE_OPTIONS = {"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm",
                         "CMAKE_C_FLAGS:STRING": "-ffp-contract=off"}
GENERATION_TOOL = "auvlab.fmu"

#: The fixed time stamp written into the zip, so that equal inputs give equal archives.
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)


class FMUBuildError(RuntimeError):
    """The C compiler (or the environment it needs) failed; the message holds its output."""


def sources_dir() -> Path:
    """The folder holding the C sources of the FMI layer and of the closed-loop cores.

    They live in the repository's top-level ``fmu/`` folder; a wheel installs them as the
    data package ``auvlab/fmu/sources`` (pyproject's package-dir mapping).
    """
    installed = Path(__file__).resolve().parent / "sources"
    if (installed / "closed_loop.c").is_file():
        return installed
    return Path(__file__).resolve().parents[2] / "fmu"


def platform_dir() -> tuple[str, str]:
    """FMI 2.0 platform folder name and shared-library suffix for this machine."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return f"linux{bits}", ".so"
    if system == "Darwin":
        return f"darwin{bits}", ".dylib"
    if system == "Windows":
        return f"win{bits}", ".dll"
    raise FMUBuildError(f"unsupported platform {system!r}")


def platform_tuple() -> tuple[str, str]:
    """FMI 3.0 platform tuple (e.g. x86_64-linux) and shared-library suffix."""
    arch = platform.machine().lower()
    arch = {"amd64": "x86_64", "arm64": "aarch64", "i686": "x86", "i386": "x86"}.get(arch, arch)
    _, ext = platform_dir()
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "windows"}[platform.system()]
    return f"{arch}-{system}", ext


# --------------------------------------------------------------------------------------
# what differs between FMI 2.0 and FMI 3.0
# --------------------------------------------------------------------------------------
#: Stands for the model's internal step in FmiVersion.co_simulation (FMI 3.0 only).
_INTERNAL_STEP = "<internal step>"


@dataclass(frozen=True)
class FmiVersion:
    """Everything the build does differently for one FMI version; the rest is shared.

    Attributes:
        version: ``fmiVersion`` of the model description.
        adapter: the C adapter onto ``fmu_core.c``.
        headers: the standard headers copied from fmpy.
        platform: the binary folder name and library suffix for this machine.
        fmu_suffix: appended to the model identifier in the archive's name.
        token_attribute: the root attribute holding the GUID.
        root_extra: further root attributes, after ``variableNamingConvention``.
        co_simulation: the ``<CoSimulation>`` attributes after ``modelIdentifier``
            (``_INTERNAL_STEP`` is replaced by the model's internal step).
        lists_source_files: ``<SourceFiles>`` inside ``<CoSimulation>`` (2.0); 3.0 lists
            them in ``sources/buildDescription.xml`` instead.
        log_categories: names of the declared log categories (of ``_LOG_CATEGORIES``).
        type_names: spec type -> element name (Real, Integer, Boolean -> Float64, Int32, ...).
        scalar_variable: each variable is a ``<ScalarVariable>`` holding a type element with
            unit, range and start (2.0); else one type element with every attribute (3.0).
        time_variable: declare the independent variable ``time`` first (3.0).
        structure: ``(group, element)`` of the outputs and of the initial unknowns in
            ``<ModelStructure>``; ``group`` None: elements directly under it.
        structure_reference: attribute naming a variable there, and the offset added to
            its value reference (2.0: 1-based ``index``; 3.0: ``valueReference``).
    """

    version: str
    adapter: str
    headers: tuple[str, ...]
    platform: Callable[[], tuple[str, str]]
    fmu_suffix: str
    token_attribute: str
    root_extra: tuple[tuple[str, str], ...]
    co_simulation: tuple[tuple[str, str], ...]
    lists_source_files: bool
    log_categories: tuple[str, ...]
    type_names: dict[str, str]
    scalar_variable: bool
    time_variable: bool
    structure: tuple[tuple[str | None, str], tuple[str | None, str]]
    structure_reference: tuple[str, int]

    @property
    def layer_sources(self) -> tuple[str, ...]:
        """The layer's files in ``sources_dir()``: the adapter and the shared core."""
        return (self.adapter,) + CORE_SOURCES


FMI: dict[str, FmiVersion] = {
    "2.0": FmiVersion(
        version="2.0",
        adapter="fmi2_cs.c",
        headers=("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
        platform=platform_dir,
        fmu_suffix="",
        token_attribute="guid",
        root_extra=(("numberOfEventIndicators", "0"),),
        co_simulation=(
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", "false"),
            ("maxOutputDerivativeOrder", "0"),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "false"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ),
        lists_source_files=True,
        log_categories=("logStatusError", "logStatusWarning", "logCalls"),
        type_names={"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"},
        scalar_variable=True,
        time_variable=False,
        structure=(("Outputs", "Unknown"), ("InitialUnknowns", "Unknown")),
        structure_reference=("index", 1),
    ),
    "3.0": FmiVersion(
        version="3.0",
        adapter="fmi3_cs.c",
        headers=("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
        platform=platform_tuple,
        fmu_suffix="_fmi3",
        token_attribute="instantiationToken",
        root_extra=(),
        co_simulation=(
            ("canHandleVariableCommunicationStepSize", "true"),
            ("fixedInternalStepSize", _INTERNAL_STEP),
            ("maxOutputDerivativeOrder", "0"),
            ("canGetAndSetFMUState", "true"),
            ("canSerializeFMUState", "true"),
            ("providesDirectionalDerivatives", "false"),
            ("providesAdjointDerivatives", "false"),
            ("hasEventMode", "false"),
            ("canReturnEarlyAfterIntermediateUpdate", "false"),
        ),
        lists_source_files=False,
        log_categories=("logStatusError", "logCalls"),
        type_names={"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"},
        scalar_variable=False,
        time_variable=True,
        structure=((None, "Output"), (None, "InitialUnknown")),
        structure_reference=("valueReference", 0),
    ),
}
FMI_VERSIONS = tuple(FMI)


def fmi_version_info(fmi_version: str) -> FmiVersion:
    """The [`FmiVersion`][auvlab.fmu.build.FmiVersion] of ``"2.0"`` or ``"3.0"``.

    Raises:
        ParameterError: any other version.
    """
    try:
        return FMI[fmi_version]
    except (KeyError, TypeError):
        raise ParameterError("fmi_version", fmi_version, "'2.0' or '3.0'") from None


def fmi_header_dir(fmi_version: str = "2.0") -> Path:
    """The folder of the FMI standard headers shipped with fmpy (2.0 and 3.0)."""
    import fmpy

    headers = fmi_version_info(fmi_version).headers
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    missing = [h for h in headers if not (folder / h).is_file()]
    if missing:
        raise FMUBuildError(f"FMI {fmi_version} headers {missing} not found in {folder}")
    return folder


# --------------------------------------------------------------------------------------
# the C compiler
# --------------------------------------------------------------------------------------
def compiler_command() -> list[str]:
    """The C compiler command: ``$CC`` if set, else gcc, else cc.

    ``$CC`` is split into words as a POSIX shell (and so make) would split it, so
    ``CC="ccache gcc"`` or ``CC="gcc -m32"`` work as they do for make; its first word
    must be an executable (a name on ``PATH`` or a path).

    Raises:
        ParameterError: naming ``CC`` when it is set but empty, not splittable or its
            first word is not an executable (never silently replaced by gcc).
        FMUBuildError: ``CC`` is not set and neither gcc nor cc is on ``PATH``.
    """
    cc = os.environ.get("CC")
    if cc is not None:
        try:
            words = shlex.split(cc)
        except ValueError as exc:
            raise ParameterError("CC", cc, f"a compiler command a shell can split ({exc})") \
                from None
        if not words or shutil.which(words[0]) is None:
            raise ParameterError("CC", cc, "a C compiler command whose first word is an "
                                 "executable on PATH or a path to one (or unset CC to use "
                                 "gcc)")
        return words
    for candidate in ("gcc", "cc"):
        if shutil.which(candidate):
            return [candidate]
    raise FMUBuildError("no C compiler found (set CC or install gcc)")


def compile_shared(sources: Sequence[str | Path], output: str | Path,
                   include_dirs: Iterable[str | Path] = (), *, hide_symbols: bool = True,
                   werror: bool = False, defines: Iterable[str] = ()) -> Path:
    """Compile C ``sources`` into the shared library ``output`` (C99, -O2, -lm).

    ``hide_symbols`` exports only what the sources mark visible (the fmi2 / fmi3
    functions); ``werror`` turns -Wall -Wextra warnings into errors. Raises FMUBuildError
    with the compiler's output on failure.
    """
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [*compiler_command(), "-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off",
           "-Wall", "-Wextra"]
    if hide_symbols:
        cmd.append("-fvisibility=hidden")
    if werror:
        cmd.append("-Werror")
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{d}" for d in defines]
    cmd += [str(s) for s in sources if str(s).endswith(".c")]
    cmd += ["-o", str(output), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise FMUBuildError(f"cannot run the C compiler {cmd[0]!r}: {exc}") from None
    if proc.returncode != 0:
        raise FMUBuildError(f"compilation failed: {' '.join(cmd)}\n{proc.stderr}")
    return output


# --------------------------------------------------------------------------------------
# model_vars.h
# --------------------------------------------------------------------------------------
_C_TYPE = {"Real": "MV_REAL", "Integer": "MV_INTEGER", "Boolean": "MV_BOOLEAN"}
_C_CAUS = {"parameter": "MC_PARAMETER", "calculatedParameter": "MC_CALCULATED_PARAMETER",
           "input": "MC_INPUT", "output": "MC_OUTPUT", "local": "MC_LOCAL"}
_C_VARI = {"constant": "MVAR_CONSTANT", "fixed": "MVAR_FIXED", "tunable": "MVAR_TUNABLE",
           "discrete": "MVAR_DISCRETE", "continuous": "MVAR_CONTINUOUS"}
_PREFIX = {"Real": "R", "Integer": "I", "Boolean": "B"}


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_double(x: float) -> str:
    """A C expression for the double ``x`` (repr round-trips; infinities as HUGE_VAL)."""
    if x == math.inf:
        return "HUGE_VAL"
    if x == -math.inf:
        return "-HUGE_VAL"
    return repr(float(x))


def _fmt_bound(s: Scalar, x: float) -> str:
    return str(int(x)) if s.type == "Integer" else repr(float(x))


def _range_attrs(s: Scalar) -> dict[str, str]:
    """The min/max attributes of a scalar (empty when it has no declared range)."""
    out: dict[str, str] = {}
    if s.min is not None:
        out["min"] = _fmt_bound(s, s.min)
    if s.max is not None:
        out["max"] = _fmt_bound(s, s.max)
    return out


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def vars_header(spec: ModelSpec, guid: str) -> str:
    """The C header ``model_vars.h`` for ``spec``: counts, index and value-reference macros
    (``R_<name>``, ``VR_<name>``; arrays get the index of element 0 and ``N_<name>``) and
    the table ``MODEL_VARS`` the layer uses to map value references."""
    scalars = expand(spec)
    counts = {t: sum(1 for s in scalars if s.type == t) for t in _PREFIX}
    lines = [
        f"/* model_vars.h -- generated by {GENERATION_TOOL} from the variable table of",
        f" * '{spec.model_identifier}'. Do not edit: change the Python table instead. */",
        "#ifndef AUVLAB_MODEL_VARS_H",
        "#define AUVLAB_MODEL_VARS_H",
        "",
        f"#define MODEL_IDENTIFIER_STRING {_c_string(spec.model_identifier)}",
        f"#define MODEL_GUID {_c_string(guid)}",
        f"#define MODEL_N_REAL {counts['Real']}",
        f"#define MODEL_N_INTEGER {counts['Integer']}",
        f"#define MODEL_N_BOOLEAN {counts['Boolean']}",
        f"#define MODEL_N_VARS {len(scalars)}",
        "",
    ]
    for cname, value in spec.constants:
        lines.append(f"#define {cname} {_c_double(float(value))}")
        lines.append(f"#define {cname}_TEXT {_c_string(f'{float(value):g}')}")
    if spec.constants:
        lines.append("")
    array_info = arrays(spec)
    for s in scalars:
        base, _, k = s.name.partition("[")
        if base in array_info:
            if k == "0]":
                cb = base.replace(".", "_")
                lines.append(f"#define {_PREFIX[s.type]}_{cb} {s.index}  "
                             f"/* first of {array_info[base][1]}: "
                             f"{_c_comment(s.description)} */")
                lines.append(f"#define VR_{cb} {s.value_reference}")
                lines.append(f"#define N_{cb} {array_info[base][1]}")
            continue
        lines.append(f"#define {_PREFIX[s.type]}_{s.c_name} {s.index}  "
                     f"/* vr {s.value_reference}: {_c_comment(s.description)} */")
        lines.append(f"#define VR_{s.c_name} {s.value_reference}")
    lines += ["", "static const ModelVarInfo MODEL_VARS[MODEL_N_VARS > 0 ? MODEL_N_VARS : 1] = {"]
    for s in scalars:
        start = 0.0 if s.start is None else float(s.start)
        lo = -math.inf if s.min is None else float(s.min)
        hi = math.inf if s.max is None else float(s.max)
        ranged = int(s.min is not None or s.max is not None)
        lines.append(
            f"    {{{_c_string(s.name)}, {_C_TYPE[s.type]}, {s.index}, {_C_CAUS[s.causality]}, "
            f"{_C_VARI[s.variability]}, {start!r}, {int(s.start is not None)}, "
            f"{_c_double(lo)}, {_c_double(hi)}, {ranged}}},")
    if not scalars:
        lines.append('    {"", MV_REAL, 0, MC_LOCAL, MVAR_CONSTANT, 0.0, 0, 0.0, 0.0, 0},')
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# modelDescription.xml
# --------------------------------------------------------------------------------------
_LOG_CATEGORIES = {
    "logStatusError": "errors: rejected parameters, refused calls, model failures",
    "logStatusWarning": "warnings",
    "logCalls": "a trace of the fmi2 calls (debug logging)",
}


def _fmt_start(s: Scalar) -> str:
    if s.type == "Boolean":
        return "true" if s.start else "false"
    if s.type == "Integer":
        return str(int(s.start))  # type: ignore[arg-type]
    return repr(float(s.start))  # type: ignore[arg-type]


def internal_step(spec: ModelSpec) -> float:
    """The FMU's internal step for FMI 3.0 ``fixedInternalStepSize``: the start value of
    the variable ``spec.internal_step_variable`` (closed loop: ``run.guidance_period``), else the
    default experiment's step size."""
    name = spec.internal_step_variable
    if name is not None:
        for v in spec.variables:
            if v.name == name and v.start is not None and not isinstance(v.start, tuple):
                return float(v.start)
        raise ParameterError("fmu.internal_step_variable", name, "a scalar parameter")
    return float(spec.step_size)


def _unit_definitions(root: ET.Element, scalars: Sequence[Scalar]) -> None:
    used_units = sorted({s.unit for s in scalars if s.unit is not None})
    if used_units:
        units = ET.SubElement(root, "UnitDefinitions")
        for name in used_units:
            unit = ET.SubElement(units, "Unit", {"name": name})
            base = {k: (repr(v) if k == "factor" else str(int(v)))
                    for k, v in UNITS[name].items()}
            ET.SubElement(unit, "BaseUnit", base)


def _variable_attrs(s: Scalar) -> dict[str, str]:
    """What names a variable and its role: name, value reference, description,
    causality, variability, initial."""
    attrs = {"name": s.name, "valueReference": str(s.value_reference)}
    if s.description:
        attrs["description"] = s.description
    attrs["causality"] = s.causality
    attrs["variability"] = s.variability
    if s.initial is not None and s.causality != "output":
        attrs["initial"] = s.initial
    return attrs


def _value_attrs(s: Scalar) -> dict[str, str]:
    """What a variable's value is: unit, min, max, start."""
    attrs: dict[str, str] = {}
    if s.unit is not None:
        attrs["unit"] = s.unit
    attrs.update(_range_attrs(s))
    if s.start is not None:
        attrs["start"] = _fmt_start(s)
    return attrs


def _model_variables(root: ET.Element, scalars: Sequence[Scalar], fmi: FmiVersion) -> None:
    mv = ET.SubElement(root, "ModelVariables")
    if fmi.time_variable:  # the value reference after the table's last one
        time = {"name": "time", "valueReference": str(len(scalars)),
                "description": "simulation time", "causality": "independent",
                "variability": "continuous"}
        if "s" in {x.unit for x in scalars}:  # only a unit the UnitDefinitions declare
            time["unit"] = "s"
        ET.SubElement(mv, fmi.type_names["Real"], time)
    for s in scalars:
        if fmi.scalar_variable:
            sv = ET.SubElement(mv, "ScalarVariable", _variable_attrs(s))
            ET.SubElement(sv, fmi.type_names[s.type], _value_attrs(s))
        else:
            ET.SubElement(mv, fmi.type_names[s.type], _variable_attrs(s) | _value_attrs(s))


def _model_structure(root: ET.Element, scalars: Sequence[Scalar], fmi: FmiVersion) -> None:
    ms = ET.SubElement(root, "ModelStructure")
    attr, offset = fmi.structure_reference
    outputs = [s for s in scalars if s.causality == "output"]
    initial = [s for s in scalars if s.causality in ("output", "calculatedParameter")]
    for (group, element), members in zip(fmi.structure, (outputs, initial), strict=True):
        if not members:
            continue
        parent = ms if group is None else ET.SubElement(ms, group)
        for s in members:
            ET.SubElement(parent, element, {attr: str(s.value_reference + offset)})


def _xml_text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"


def model_description(spec: ModelSpec, guid: str, source_files: Sequence[str] = (),
                      fmi_version: str = "2.0") -> str:
    """The ``modelDescription.xml`` text of ``spec`` for co-simulation, FMI 2.0 or 3.0.

    ``source_files``: the ``.c`` files among them are listed in ``<SourceFiles>`` (FMI 2.0;
    FMI 3.0 lists them in [`build_description_fmi3()`][auvlab.fmu.build.build_description_fmi3]).
    FMI 3.0 writes Real, Integer, Boolean as Float64, Int32, Boolean and adds the
    independent variable ``time`` with the value reference after the table's last one.
    """
    fmi = fmi_version_info(fmi_version)
    scalars = expand(spec)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": fmi.version,
        "modelName": spec.model_identifier,
        fmi.token_attribute: guid,
        "description": spec.description,
        "author": spec.author,
        "version": spec.version,
        "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "structured",
        **dict(fmi.root_extra),
    })
    cs_attrs = {"modelIdentifier": spec.model_identifier}
    for name, value in fmi.co_simulation:
        cs_attrs[name] = repr(internal_step(spec)) if value == _INTERNAL_STEP else value
    cs = ET.SubElement(root, "CoSimulation", cs_attrs)
    if fmi.lists_source_files:
        files = ET.SubElement(cs, "SourceFiles")
        for name in source_files:
            if name.endswith(".c"):
                ET.SubElement(files, "File", {"name": name})
    _unit_definitions(root, scalars)
    cats = ET.SubElement(root, "LogCategories")
    for name in fmi.log_categories:
        ET.SubElement(cats, "Category", {"name": name, "description": _LOG_CATEGORIES[name]})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": repr(float(spec.start_time)),
        "stopTime": repr(float(spec.stop_time)),
        "stepSize": repr(float(spec.step_size)),
    })
    _model_variables(root, scalars, fmi)
    _model_structure(root, scalars, fmi)
    return _xml_text(root)


def build_description_fmi3(spec: ModelSpec, source_files: Sequence[str]) -> str:
    """``sources/buildDescription.xml`` (FMI 3.0): the C files to compile."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    cfg = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": spec.model_identifier})
    files = ET.SubElement(cfg, "SourceFileSet", {"language": "C99"})
    for name in source_files:
        if name.endswith(".c"):
            ET.SubElement(files, "SourceFile", {"name": name})
    # the C sources call libm (sin, exp, pow, ...): a rebuild must link it
    ET.SubElement(cfg, "Library", {"name": "m", "description": "the C maths library "
                                   "(link with -lm; fmpy: see auvlab.fmu.build.rebuild_binary)"})
    return _xml_text(root)


# --------------------------------------------------------------------------------------
# the FMU
# --------------------------------------------------------------------------------------
def _source_texts(spec: ModelSpec, fmi_version: str = "2.0",
                  core_dir: str | Path | None = None) -> dict[str, str]:
    """Name -> text of every source file that goes into the FMU (except model_vars.h)."""
    fmi = fmi_version_info(fmi_version)
    layer_dir = sources_dir()
    model_dir = layer_dir if core_dir is None else Path(core_dir)
    wanted = [(layer_dir, n) for n in fmi.layer_sources] + [
        (model_dir, n) for n in (*spec.core_sources, *spec.extra_headers)]
    texts: dict[str, str] = {}
    for folder, name in wanted:
        path = folder / name
        if not path.is_file():
            raise ParameterError("fmu.core_sources", name, f"a file in {folder}")
        texts[name] = path.read_text()
    hdr = fmi_header_dir(fmi_version)
    for name in fmi.headers:
        texts[name] = (hdr / name).read_text()
    return texts


def model_guid(spec: ModelSpec, texts: dict[str, str]) -> str:
    """A GUID derived from the model description (without GUID) and the sources."""
    body = model_description(spec, "{}", sorted(texts)) + "".join(
        f"\n--{name}--\n{texts[name]}" for name in sorted(texts))
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "auvlab-fmu:" + body)) + "}"


def fmu_file_name(spec: ModelSpec, fmi_version: str = "2.0") -> str:
    """The archive's name: ``<model_identifier>.fmu`` (2.0), ``<..>_fmi3.fmu`` (3.0)."""
    return f"{spec.model_identifier}{fmi_version_info(fmi_version).fmu_suffix}.fmu"


def build_fmu(spec: ModelSpec, out_dir: str | Path = ".", *, werror: bool = False,
              fmi_version: str = "2.0", core_dir: str | Path | None = None) -> Path:
    """Build ``<out_dir>/<model_identifier>.fmu`` (FMI 2.0) or
    ``<model_identifier>_fmi3.fmu`` (FMI 3.0, same core) and return its path.

    Args:
        spec: the variable table and the core's file names.
        out_dir: folder of the archive (created if needed).
        werror: -Wall -Wextra warnings are errors.
        fmi_version: ``"2.0"`` or ``"3.0"``.
        core_dir: the folder holding ``spec.core_sources`` and ``spec.extra_headers``
            (default: [`sources_dir()`][auvlab.fmu.build.sources_dir], where the closed
            loop's cores are); the FMI layer always comes from ``sources_dir()``.

    Raises:
        ParameterError: a bad variable table, version, missing core file or ``$CC``.
        FMUBuildError: compiling failed.
    """
    fmi = fmi_version_info(fmi_version)
    compiler_command()  # a bad $CC is refused before any work
    texts = _source_texts(spec, fmi_version, core_dir)
    guid = model_guid(spec, texts)
    texts["model_vars.h"] = vars_header(spec, guid)
    names = sorted(texts)
    xml = model_description(spec, guid, names, fmi_version)
    if fmi.version == "3.0":
        texts["buildDescription.xml"] = build_description_fmi3(spec, names)
    plat, ext = fmi.platform()
    lib_name = f"binaries/{plat}/{spec.model_identifier}{ext}"
    with tempfile.TemporaryDirectory(prefix="auvlab-fmu-") as tmp:
        src = Path(tmp, "sources")
        src.mkdir()
        for name, text in texts.items():
            Path(src, name).write_text(text)
        lib = compile_shared([src / n for n in names], Path(tmp, lib_name), [src],
                             werror=werror, defines=SHIPPED_DEFINES)
        out = Path(out_dir) / fmu_file_name(spec, fmi_version)
        with atomic_open(out, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
            _add(zf, "modelDescription.xml", xml.encode())
            for name in sorted(texts):
                _add(zf, f"sources/{name}", texts[name].encode())
            _add(zf, lib_name, lib.read_bytes(), executable=True)
    return out


def _add(zf: zipfile.ZipFile, name: str, data: bytes, executable: bool = False) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o755 if executable else 0o644) << 16
    zf.writestr(info, data)


def rebuild_binary(unzipdir: str | Path) -> Path:
    """Rebuild the binary of an extracted FMU from its ``sources/`` with
    ``fmpy.build.build_platform_binary`` (CMake), linking libm (REBUILD_CMAKE_OPTIONS);
    returns the library. The rebuild binds the local glibc's symbol versions."""
    from fmpy import read_model_description
    from fmpy.build import build_platform_binary

    unzipdir = Path(unzipdir).resolve()
    md = read_model_description(str(unzipdir))
    ident = md.coSimulation.modelIdentifier
    plat, ext = fmi_version_info(md.fmiVersion).platform()
    lib = unzipdir / "binaries" / plat / f"{ident}{ext}"
    lib.unlink(missing_ok=True)
    build_platform_binary(str(unzipdir), cmake_options=dict(REBUILD_CMAKE_OPTIONS))
    if not lib.is_file():
        raise FMUBuildError(f"the rebuild did not produce {lib}")
    return lib
