"""fmu/array_math.h: the vectorisable exp, sin and cos of the wave sum.

Independent answers: mpmath at 120 bits (the exact values, rounded once to compare in
units in the last place), and the split constants of ln 2 and pi/2 against their
decimal expansions. The kernels are compiled twice, as the FMU compiles them (-O2) and
as the engine does (-O3 -march=native, vectorised), and both builds must give the same
bits: that is what keeps the FMU and the engine identical.
"""

from __future__ import annotations

import ctypes
import math
import re
import subprocess
from pathlib import Path

import mpmath
import numpy as np
import pytest

from auvlab.engine.build import FLAGS, NATIVE_FLAGS
from auvlab.fmu.build import FMUBuildError, compile_shared, compiler_command, sources_dir

DBL = ctypes.POINTER(ctypes.c_double)
FIXTURES = Path(__file__).parent / "fixtures"
HEADER = Path(sources_dir()) / "array_math.h"
mpmath.mp.prec = 120


def _engine_like(out: Path) -> Path:
    flags = [f for f in FLAGS if f not in ("-fvisibility=hidden",)]
    cmd = [*compiler_command(), *flags, *NATIVE_FLAGS, "-Werror", f"-I{sources_dir()}",
           str(FIXTURES / "array_math_shim.c"), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        if "-march=native" in proc.stderr:
            pytest.skip("this compiler has no -march=native")
        raise FMUBuildError(proc.stderr)
    return out


@pytest.fixture(scope="module")
def builds(tmp_path_factory: pytest.TempPathFactory) -> tuple[ctypes.CDLL, ctypes.CDLL]:
    folder = tmp_path_factory.mktemp("array_math")
    try:
        compiler_command()
    except FMUBuildError as exc:
        pytest.skip(f"no C compiler: {exc}")
    # a compile error of the header fails the tests (FMUBuildError), it is not a skip
    fmu_like = compile_shared([FIXTURES / "array_math_shim.c"], folder / "o2.so",
                              [sources_dir()], hide_symbols=False, werror=True)
    engine_like = _engine_like(folder / "o3.so")
    return ctypes.CDLL(str(fmu_like)), ctypes.CDLL(str(engine_like))


def kernels(lib: ctypes.CDLL, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.ascontiguousarray(x, dtype=float)
    e, s, c = np.empty_like(x), np.empty_like(x), np.empty_like(x)
    lib.shim_exp(len(x), x.ctypes.data_as(DBL), e.ctypes.data_as(DBL))
    lib.shim_sincos(len(x), x.ctypes.data_as(DBL), s.ctypes.data_as(DBL),
                    c.ctypes.data_as(DBL))
    return e, s, c


def ulp_error(got: float, exact: mpmath.mpf) -> float:
    """|got - exact| in units in the last place of the exact value rounded to a double."""
    ref = float(exact)
    unit = math.ulp(ref) if ref != 0.0 else 5e-324
    return float(abs(mpmath.mpf(got) - exact) / unit)


def arguments(rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {
        "exp": np.concatenate([rng.uniform(-1.0, 1.0, 1500), rng.uniform(-60.0, 0.0, 1500),
                               rng.uniform(-745.0, 709.0, 1500),
                               -rng.uniform(0.0, 40.0, 500) * rng.uniform(0.0, 1.0, 500)]),
        "trig": np.concatenate([rng.uniform(-math.pi / 4, math.pi / 4, 1500),
                                rng.uniform(-10.0, 10.0, 1500),
                                rng.uniform(-3000.0, 3000.0, 1500),
                                rng.uniform(-5e5, 5e5, 500),
                                # next to multiples of pi/2, where the reduction cancels
                                np.arange(1, 400) * (math.pi / 2)]),
    }


def test_the_split_constants_are_ln2_and_half_pi() -> None:
    """Head + tail equal ln 2 and pi/2 to far below a double's precision, and the heads
    have few enough bits that k * head is exact for every k the kernels use."""
    text = HEADER.read_text()

    def const(name: str) -> float:
        return float(re.search(rf"#define {name} (\S+)", text).group(1))  # type: ignore[union-attr]

    ln2, half_pi = mpmath.log(2), mpmath.pi / 2
    # the tails are doubles, so each sum is exact to half an ulp of its tail
    lo = const("AM_LN2_LO")
    assert abs(mpmath.mpf(const("AM_LN2_HI")) + lo - ln2) <= math.ulp(lo) / 2
    parts = const("AM_PIO2_1"), const("AM_PIO2_2"), const("AM_PIO2_3"), const("AM_PIO2_3T")
    assert abs(sum(mpmath.mpf(p) for p in parts) - half_pi) <= math.ulp(parts[3]) / 2
    assert const("AM_LOG2E") == float(1 / ln2)
    assert const("AM_TWO_OVER_PI") == float(2 / mpmath.pi)

    def significant_bits(v: float) -> int:
        mantissa = int.from_bytes(np.float64(v).tobytes(), "little") & ((1 << 52) - 1)
        return 53 - ((mantissa & -mantissa).bit_length() - 1 if mantissa else 52)

    assert significant_bits(const("AM_LN2_HI")) <= 32  # k <= 1077: k * head exact
    assert significant_bits(const("AM_PIO2_1")) <= 33  # j < 2^20: j * head exact
    assert significant_bits(const("AM_PIO2_2")) <= 33
    assert significant_bits(const("AM_PIO2_3")) <= 33


def closest_to_multiples_of_half_pi(count: int, j_max: int = 318309) -> np.ndarray:
    """The ``count`` doubles in (0, j_max pi/2] nearest (relatively) to a multiple of
    pi/2: where the reduction cancels most, so r is tiny and its relative error shows.
    Exact residuals with integers: pi/2 to 240 bits, each candidate as m / 2^e."""
    bits = 240
    with mpmath.workprec(300):
        half_pi = int(mpmath.floor(mpmath.pi / 2 * 2**bits))
    near = float(mpmath.pi / 2)
    scored = []
    for j in range(1, j_max + 1):
        x = j * near
        for cand in (math.nextafter(x, 0.0), x, math.nextafter(x, math.inf)):
            m, e = cand.as_integer_ratio()
            scored.append((abs(m * (1 << bits) - j * half_pi * e) / (e << bits) / cand, cand))
    scored.sort()
    return np.array([c for _, c in scored[:count]])


def test_exp_within_one_ulp(builds: tuple[ctypes.CDLL, ctypes.CDLL]) -> None:
    x = np.concatenate([arguments(np.random.default_rng(11))["exp"],
                        np.random.default_rng(14).uniform(-700.0, 700.0, 20000)])
    e, _, _ = kernels(builds[1], x)
    worst = max(ulp_error(g, mpmath.exp(mpmath.mpf(v))) for g, v in zip(e, x, strict=True))
    assert worst < 1.0, worst


def test_sin_and_cos_within_one_ulp(builds: tuple[ctypes.CDLL, ctypes.CDLL]) -> None:
    x = np.concatenate([arguments(np.random.default_rng(12))["trig"],
                        closest_to_multiples_of_half_pi(200)])
    _, s, c = kernels(builds[1], x)
    worst_s = max(ulp_error(g, mpmath.sin(mpmath.mpf(v))) for g, v in zip(s, x, strict=True))
    worst_c = max(ulp_error(g, mpmath.cos(mpmath.mpf(v))) for g, v in zip(c, x, strict=True))
    assert worst_s < 1.0 and worst_c < 1.0, (worst_s, worst_c)


def test_special_values(builds: tuple[ctypes.CDLL, ctypes.CDLL]) -> None:
    """exp: 1 at 0, the smallest subnormal and 0 at the bottom, inf at the top, NaN;
    sin/cos: signed zero, the libm fallback beyond the reduction's range, inf, NaN."""
    lib = builds[1]
    e, _, _ = kernels(lib, np.array([0.0, -0.0, -745.1, -746.0, -1e308, -np.inf,
                                     709.7, 710.0, np.inf, np.nan]))
    assert e[0] == e[1] == 1.0
    assert e[2] == 5e-324  # exp(-745.1) = 5.3e-324 rounds to the smallest subnormal
    assert np.all(e[3:6] == 0.0)
    assert e[6] == pytest.approx(math.exp(709.7), rel=1e-15) and np.isinf(e[7:9]).all()
    assert np.isnan(e[9])
    big = [6e5, -1e7, 1e300]
    _, s, c = kernels(lib, np.array([-0.0, *big, np.inf, -np.inf, np.nan]))
    assert s[0] == 0.0 and math.copysign(1.0, s[0]) < 0.0 and c[0] == 1.0
    assert list(s[1:4]) == [math.sin(v) for v in big]
    assert list(c[1:4]) == [math.cos(v) for v in big]
    assert np.isnan(s[4:]).all() and np.isnan(c[4:]).all()


def test_vectorised_and_scalar_builds_give_the_same_bits(
        builds: tuple[ctypes.CDLL, ctypes.CDLL]) -> None:
    """The FMU's -O2 build and the engine's -O3 -march=native build (which gcc
    vectorises 4 or 8 wide) compute every element identically; lengths that are not a
    multiple of the vector width exercise the remainder loops too."""
    args = arguments(np.random.default_rng(13))
    for n in (1, 3, 7, 8, 9, 63, 64, 65, len(args["trig"])):
        for x in (args["exp"][:n], args["trig"][:n]):
            a, b = kernels(builds[0], x), kernels(builds[1], x)
            for u, v in zip(a, b, strict=True):
                assert np.array_equal(u.view(np.int64), v.view(np.int64))
