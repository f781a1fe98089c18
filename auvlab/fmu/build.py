"""Build an FMI 2.0 co-simulation FMU from a [`ModelSpec`][auvlab.fmu.spec.ModelSpec].

Steps ([`build_fmu()`][auvlab.fmu.build.build_fmu]):

1. write ``model_vars.h`` (value-reference macros and the variable table for the C layer)
   and ``modelDescription.xml`` from the same Python table;
2. gather the C sources: the FMI adapter ``fmi2_cs.c`` (or ``fmi3_cs.c``), the
   version-neutral layer core ``fmu_core.c`` + ``fmu_core.h``, ``model_api.h`` and the model
   core, from ``fmu/`` (installed as package data, so this works from an
   installed package as well as from the repository), plus the three FMI 2.0 standard
   headers copied from the installed fmpy package (``fmpy/c-code/``) — they are not kept
   in this repository;
3. compile them with the system C compiler (``$CC`` or ``gcc``:
   ``-shared -fPIC -O2 -std=c99 -fvisibility=hidden``, linked with ``-lm``);
4. zip ``modelDescription.xml``, ``sources/`` and ``binaries/<platform>/<id>.<ext>`` into
   ``<model_identifier>.fmu``, written atomically.

The GUID is a hash of the model description and the sources, so a rebuild of the same
model gives the same GUID.
"""

from __future__ import annotations

import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from auvlab.errors import ParameterError
from auvlab.fmu.spec import UNITS, ModelSpec, Scalar, arrays, expand
from auvlab.results.io import atomic_open

FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
#: The version-neutral core shared by both layers (state machine, get/set, stepping, FMU state).
CORE_SOURCES = ("fmu_core.c", "fmu_core.h", "model_api.h")
LAYER_SOURCES = ("fmi2_cs.c",) + CORE_SOURCES
LAYER3_SOURCES = ("fmi3_cs.c",) + CORE_SOURCES
FMI_VERSIONS = ("2.0", "3.0")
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
    """The folder holding the C sources of the FMI layer and of the model cores.

    They live in the repository's top-level ``fmu/`` folder; a wheel installs them as the
    data package ``auvlab/fmu/sources`` (pyproject's package-dir mapping).
    """
    installed = Path(__file__).resolve().parent / "sources"
    if (installed / "closed_loop.c").is_file():
        return installed
    return Path(__file__).resolve().parents[2] / "fmu"


def fmi2_header_dir(headers: Sequence[str] = FMI2_HEADERS) -> Path:
    """The folder of the FMI standard headers shipped with fmpy (2.0 and 3.0)."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    missing = [h for h in headers if not (folder / h).is_file()]
    if missing:
        raise FMUBuildError(f"FMI 2.0 headers {missing} not found in {folder}")
    return folder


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


def find_compiler() -> str:
    """The C compiler to use: ``$CC`` if set, else gcc, else cc."""
    for candidate in (os.environ.get("CC"), "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return candidate
    raise FMUBuildError("no C compiler found (set CC or install gcc)")


def compile_shared(sources: Sequence[str | Path], output: str | Path,
                   include_dirs: Iterable[str | Path] = (), *, hide_symbols: bool = True,
                   werror: bool = False, defines: Iterable[str] = ()) -> Path:
    """Compile C ``sources`` into the shared library ``output`` (C99, -O2, -lm).

    ``hide_symbols`` exports only what the sources mark visible (the fmi2 functions);
    ``werror`` turns -Wall -Wextra warnings into errors. Raises FMUBuildError with the
    compiler's output on failure.
    """
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [find_compiler(), "-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off",
           "-Wall", "-Wextra"]
    if hide_symbols:
        cmd.append("-fvisibility=hidden")
    if werror:
        cmd.append("-Werror")
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{d}" for d in defines]
    cmd += [str(s) for s in sources if str(s).endswith(".c")]
    cmd += ["-o", str(output), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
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
_LOG_CATEGORIES = (
    ("logStatusError", "errors: rejected parameters, refused calls, model failures"),
    ("logStatusWarning", "warnings"),
    ("logCalls", "a trace of the fmi2 calls (debug logging)"),
)


def _fmt_start(s: Scalar) -> str:
    if s.type == "Boolean":
        return "true" if s.start else "false"
    if s.type == "Integer":
        return str(int(s.start))  # type: ignore[arg-type]
    return repr(float(s.start))  # type: ignore[arg-type]


def model_description(spec: ModelSpec, guid: str, source_files: Sequence[str]) -> str:
    """The ``modelDescription.xml`` text of ``spec`` (FMI 2.0, co-simulation)."""
    scalars = expand(spec)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": spec.model_identifier,
        "guid": guid,
        "description": spec.description,
        "author": spec.author,
        "version": spec.version,
        "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": spec.model_identifier,
        "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    })
    files = ET.SubElement(cs, "SourceFiles")
    for name in source_files:
        if name.endswith(".c"):
            ET.SubElement(files, "File", {"name": name})
    _unit_definitions(root, scalars)
    cats = ET.SubElement(root, "LogCategories")
    for name, text in _LOG_CATEGORIES:
        ET.SubElement(cats, "Category", {"name": name, "description": text})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": repr(float(spec.start_time)),
        "stopTime": repr(float(spec.stop_time)),
        "stepSize": repr(float(spec.step_size)),
    })
    mv = ET.SubElement(root, "ModelVariables")
    for s in scalars:
        attrs = {"name": s.name, "valueReference": str(s.value_reference)}
        if s.description:
            attrs["description"] = s.description
        attrs["causality"] = s.causality
        attrs["variability"] = s.variability
        if s.initial is not None and s.causality != "output":
            attrs["initial"] = s.initial
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        tattrs: dict[str, str] = {}
        if s.unit is not None:
            tattrs["unit"] = s.unit
        tattrs.update(_range_attrs(s))
        if s.start is not None:
            tattrs["start"] = _fmt_start(s)
        ET.SubElement(sv, s.type, tattrs)
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [s for s in scalars if s.causality == "output"]
    if outputs:
        out = ET.SubElement(ms, "Outputs")
        for s in outputs:
            ET.SubElement(out, "Unknown", {"index": str(s.value_reference + 1)})
    initial = [s for s in scalars if s.causality in ("output", "calculatedParameter")]
    if initial:
        ini = ET.SubElement(ms, "InitialUnknowns")
        for s in initial:
            ET.SubElement(ini, "Unknown", {"index": str(s.value_reference + 1)})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"


_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def _unit_definitions(root: ET.Element, scalars: Sequence[Scalar]) -> None:
    used_units = sorted({s.unit for s in scalars if s.unit is not None})
    if used_units:
        units = ET.SubElement(root, "UnitDefinitions")
        for name in used_units:
            unit = ET.SubElement(units, "Unit", {"name": name})
            base = {k: (repr(v) if k == "factor" else str(int(v)))
                    for k, v in UNITS[name].items()}
            ET.SubElement(unit, "BaseUnit", base)


def internal_step(spec: ModelSpec) -> float:
    """The FMU's internal step for FMI 3.0 ``fixedInternalStepSize``: the start value of
    the variable ``spec.internal_step_variable`` (closed loop: ``run.T``), else the
    default experiment's step size."""
    name = spec.internal_step_variable
    if name is not None:
        for v in spec.variables:
            if v.name == name and v.start is not None and not isinstance(v.start, tuple):
                return float(v.start)
        raise ParameterError("fmu.internal_step_variable", name, "a scalar parameter")
    return float(spec.step_size)


def model_description_fmi3(spec: ModelSpec, guid: str) -> str:
    """The ``modelDescription.xml`` text of ``spec`` for FMI 3.0 co-simulation.

    Real, Integer, Boolean become Float64, Int32, Boolean; the independent variable
    ``time`` is added with the value reference after the table's last one."""
    scalars = expand(spec)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": spec.model_identifier,
        "instantiationToken": guid,
        "description": spec.description,
        "author": spec.author,
        "version": spec.version,
        "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "structured",
    })
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": spec.model_identifier,
        "canHandleVariableCommunicationStepSize": "true",
        "fixedInternalStepSize": repr(internal_step(spec)),
        "maxOutputDerivativeOrder": "0",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false",
        "hasEventMode": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false",
    })
    _unit_definitions(root, scalars)
    cats = ET.SubElement(root, "LogCategories")
    for name, text in (_LOG_CATEGORIES[0], _LOG_CATEGORIES[2]):
        ET.SubElement(cats, "Category", {"name": name, "description": text})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": repr(float(spec.start_time)),
        "stopTime": repr(float(spec.stop_time)),
        "stepSize": repr(float(spec.step_size)),
    })
    mv = ET.SubElement(root, "ModelVariables")
    ET.SubElement(mv, "Float64", {"name": "time", "valueReference": str(len(scalars)),
                                  "description": "simulation time",
                                  "causality": "independent", "variability": "continuous",
                                  "unit": "s"} if "s" in {x.unit for x in scalars} else
                  {"name": "time", "valueReference": str(len(scalars)),
                   "description": "simulation time", "causality": "independent",
                   "variability": "continuous"})
    for s in scalars:
        attrs = {"name": s.name, "valueReference": str(s.value_reference)}
        if s.description:
            attrs["description"] = s.description
        attrs["causality"] = s.causality
        attrs["variability"] = s.variability
        if s.initial is not None and s.causality != "output":
            attrs["initial"] = s.initial
        if s.unit is not None:
            attrs["unit"] = s.unit
        attrs.update(_range_attrs(s))
        if s.start is not None:
            attrs["start"] = _fmt_start(s)
        ET.SubElement(mv, _FMI3_TYPE[s.type], attrs)
    ms = ET.SubElement(root, "ModelStructure")
    for s in scalars:
        if s.causality == "output":
            ET.SubElement(ms, "Output", {"valueReference": str(s.value_reference)})
    for s in scalars:
        if s.causality in ("output", "calculatedParameter"):
            ET.SubElement(ms, "InitialUnknown", {"valueReference": str(s.value_reference)})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"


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
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"


# --------------------------------------------------------------------------------------
# the FMU
# --------------------------------------------------------------------------------------
def _source_texts(spec: ModelSpec, fmi_version: str = "2.0") -> dict[str, str]:
    """Name -> text of every source file that goes into the FMU (except model_vars.h)."""
    src = sources_dir()
    layer = LAYER_SOURCES if fmi_version == "2.0" else LAYER3_SOURCES
    names = list(layer) + list(spec.core_sources) + list(spec.extra_headers)
    texts: dict[str, str] = {}
    for name in names:
        path = src / name
        if not path.is_file():
            raise ParameterError("fmu.core_sources", name, f"a file in {src}")
        texts[name] = path.read_text()
    headers = FMI2_HEADERS if fmi_version == "2.0" else FMI3_HEADERS
    hdr = fmi2_header_dir(headers)
    for name in headers:
        texts[name] = (hdr / name).read_text()
    return texts


def model_guid(spec: ModelSpec, texts: dict[str, str]) -> str:
    """A GUID derived from the model description (without GUID) and the sources."""
    body = model_description(spec, "{}", sorted(texts)) + "".join(
        f"\n--{name}--\n{texts[name]}" for name in sorted(texts))
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "auvlab-fmu:" + body)) + "}"


def build_fmu(spec: ModelSpec, out_dir: str | Path = ".", *, werror: bool = False,
              fmi_version: str = "2.0") -> Path:
    """Build ``<out_dir>/<model_identifier>.fmu`` (FMI 2.0) or
    ``<model_identifier>_fmi3.fmu`` (FMI 3.0, same core) and return its path.

    Raises ParameterError for a bad variable table or version and FMUBuildError if
    compiling fails.
    """
    if fmi_version not in FMI_VERSIONS:
        raise ParameterError("fmi_version", fmi_version, "'2.0' or '3.0'")
    texts = _source_texts(spec, fmi_version)
    guid = model_guid(spec, texts)
    texts["model_vars.h"] = vars_header(spec, guid)
    names = sorted(texts)
    if fmi_version == "2.0":
        xml = model_description(spec, guid, names)
        plat, ext = platform_dir()
        fmu_name = f"{spec.model_identifier}.fmu"
    else:
        xml = model_description_fmi3(spec, guid)
        texts["buildDescription.xml"] = build_description_fmi3(spec, names)
        plat, ext = platform_tuple()
        fmu_name = f"{spec.model_identifier}_fmi3.fmu"
    lib_name = f"binaries/{plat}/{spec.model_identifier}{ext}"
    with tempfile.TemporaryDirectory(prefix="auvlab-fmu-") as tmp:
        src = Path(tmp, "sources")
        src.mkdir()
        for name, text in texts.items():
            Path(src, name).write_text(text)
        lib = compile_shared([src / n for n in names], Path(tmp, lib_name), [src],
                             werror=werror, defines=SHIPPED_DEFINES)
        out = Path(out_dir) / fmu_name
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
    plat, ext = platform_dir() if md.fmiVersion == "2.0" else platform_tuple()
    lib = unzipdir / "binaries" / plat / f"{ident}{ext}"
    lib.unlink(missing_ok=True)
    build_platform_binary(str(unzipdir), cmake_options=dict(REBUILD_CMAKE_OPTIONS))
    if not lib.is_file():
        raise FMUBuildError(f"the rebuild did not produce {lib}")
    return lib
