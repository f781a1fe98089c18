"""Small tools for checkers: read a learner's answer without trusting it.

Each returns ``(value, None)`` when the answer is usable and ``(None, outcome)`` with a
diagnosed common mistake otherwise, so a checker reads::

    arr, bad = as_array(answer, "A", (4, 4))
    if bad:
        return bad
"""

from __future__ import annotations

import dis
import functools
import types
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from auvlab.teaching.core import NOT_WRITTEN, Outcome, wrong


def as_array(value: Any, name: str, shape: tuple[int, ...] | None = None,
             complex_ok: bool = False) -> tuple[NDArray[Any] | None, Outcome | None]:
    """The answer as a finite float (or complex) array of the given shape."""
    if value is None:
        return None, wrong(f"{name} is None.", "none")
    try:
        arr = np.asarray(value, dtype=complex if complex_ok else float)
    except (TypeError, ValueError):
        try:
            np.asarray(value, dtype=complex)
            return None, wrong(f"{name} is complex where a real array is expected.",
                               "not_numeric")
        except (TypeError, ValueError):
            return None, wrong(f"{name} is not numeric ({type(value).__name__}).",
                               "not_numeric")
    if shape is not None and arr.shape != shape:
        return None, wrong(f"{name}: shape {arr.shape}, expected {shape}.", "shape")
    if not np.all(np.isfinite(arr)):
        return None, wrong(f"{name} contains NaN or inf.", "nan")
    return arr, None


def as_float(value: Any, name: str) -> tuple[float | None, Outcome | None]:
    """The answer as one finite real number."""
    arr, bad = as_array(value, name)
    if bad:
        return None, bad
    assert arr is not None
    if arr.size != 1:
        return None, wrong(f"{name} has {arr.size} values, one number is expected.", "shape")
    return float(arr.reshape(())), None


#: Packages whose NotImplementedError is a real error of an attempt, not a skeleton.
_LIBRARIES = ("auvlab", "control", "cvxpy", "fmpy", "numpy", "scipy")


def _is_skeleton(exc: BaseException) -> bool:
    """The lesson's skeleton: a plain NotImplementedError raised in the learner's own code
    (not a library's subclass such as python-control's ControlMIMONotImplemented, nor a
    NotImplementedError from inside a library, which are real errors of an attempt)."""
    if type(exc) is not NotImplementedError:
        return False
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    if tb is None:
        return False
    module = str(tb.tb_frame.f_globals.get("__name__", ""))
    return module.split(".")[0] not in _LIBRARIES


def call(func: Any, name: str, *args: Any, **kwargs: Any) -> tuple[Any, Outcome | None]:
    """``func(*args, **kwargs)``, with a learner's exception turned into a diagnosis."""
    if not callable(func):
        return None, wrong(f"{name} is not a function ({type(func).__name__}).",
                           "not_callable")
    try:
        return func(*args, **kwargs), None
    except Exception as exc:  # the learner's code may fail in any way
        if _is_skeleton(exc):  # not yet written: no attempt
            return None, wrong(f"{name} is still the lesson's skeleton (it raises "
                               "NotImplementedError): write it, then run this cell again.",
                               NOT_WRITTEN)
        shown = ", ".join(_short(a) for a in args)
        return None, wrong(f"{name}({shown}) raised {type(exc).__name__}: {exc}", "raised")


def as_pair(value: Any, what: str, n: int = 2) -> tuple[tuple[Any, ...] | None,
                                                        Outcome | None]:
    """The answer as a tuple of exactly ``n`` items (e.g. ``(A, B)``)."""
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        value = list(value)  # a numpy vector of n numbers is n items too
    if not isinstance(value, tuple | list) or len(value) != n:
        got = f"{len(value)} items" if isinstance(value, tuple | list) else type(value).__name__
        return None, wrong(f"expected {what} ({n} items), got {got}.", "pair")
    return tuple(value), None


def as_floats(value: Any, names: tuple[str, ...]) -> tuple[tuple[float, ...] | None,
                                                           Outcome | None]:
    """The answer as ``len(names)`` finite real numbers, e.g. ``(omega_n, zeta)``; each
    item is read by [`as_float()`][auvlab.teaching.answers.as_float] under its name."""
    items, bad = as_pair(value, "(" + ", ".join(names) + ")", len(names))
    if bad:
        return None, bad
    assert items is not None
    out: list[float] = []
    for item, name in zip(items, names, strict=True):
        number, bad = as_float(item, name)
        if bad:
            return None, bad
        assert number is not None
        out.append(number)
    return tuple(out), None


def match_sets(got: NDArray[Any], want: NDArray[Any]) -> float:
    """Largest relative distance after the best one-to-one pairing of two sets of numbers
    (poles in any order)."""
    got = np.asarray(got).ravel()
    want = np.asarray(want).ravel()
    if got.size != want.size:
        return float("inf")
    if got.size == 0:
        return 0.0
    cost = np.abs(got[:, None] - want[None, :]) / (1.0 + np.abs(want[None, :]))
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def _unwrap(func: Any) -> Any:
    """The function behind partials, bound methods and ``functools.wraps`` wrappers."""
    seen: set[int] = set()
    while id(func) not in seen:
        seen.add(id(func))
        if isinstance(func, functools.partial):
            func = func.func
        elif isinstance(func, types.MethodType):
            func = func.__func__
        elif getattr(func, "__wrapped__", None) is not None:
            func = func.__wrapped__
        else:
            break
    return func


def _label(obj: Any) -> str:
    """The qualified name of a library object (``auvlab.model.path.solve_tangents``;
    scipy's by its public subpackage, ``scipy.interpolate.CubicSpline``), so that a
    learner's function of the same name is not mistaken for it in the message."""
    name = getattr(obj, "__qualname__", None) or getattr(obj, "__name__", None)
    if name is None:
        return repr(obj)
    module = str(getattr(obj, "__module__", "") or "")
    if module.startswith("scipy."):
        return f"scipy.{module.split('.')[1]}.{name}"
    return f"{module}.{name}" if module.startswith("auvlab.") else name


def uses_library(answer: Any, *library: Any, depth: int = 3) -> str | None:
    """The name of the library object ``answer`` is, or calls, if it is one of ``library``.

    An exercise asks the learner to *write* a step the package already implements; this
    recognises an answer that hands the work back to the package: the library function
    itself (also behind ``functools.partial``, a bound method or ``__wrapped__``), a
    function with the same ``__code__``, or a function (or lambda, or helper it calls, up
    to ``depth`` levels) whose code loads one of ``library`` as a global, a closure
    variable or an attribute of that name (``spline.solve_tangents``). Returns None for an
    answer written by hand.
    """
    targets = [_unwrap(obj) for obj in library]
    by_name = {getattr(t, "__name__", None): t for t in targets}
    by_name.pop(None, None)

    def hit(value: Any) -> str | None:
        value = _unwrap(value)
        for t in targets:
            if value is t:
                return _label(t)
            code = getattr(t, "__code__", None)
            if code is not None and getattr(value, "__code__", None) is code:
                return _label(t)
        return None

    first = hit(answer)
    if first:
        return first
    seen: set[int] = set()

    def scan(func: Any, level: int) -> str | None:
        func = _unwrap(func)
        code = getattr(func, "__code__", None)
        if code is None or id(func) in seen or level > depth:
            return None
        seen.add(id(func))
        glob = getattr(func, "__globals__", {}) or {}
        for cell in getattr(func, "__closure__", None) or ():
            try:
                content = cell.cell_contents
            except ValueError:
                continue
            found = hit(content) or (scan(content, level + 1)
                                     if isinstance(content, types.FunctionType) else None)
            if found:
                return found
        stack = [code]
        while stack:
            c = stack.pop()
            for ins in dis.get_instructions(c):
                if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
                    value = glob.get(ins.argval)
                    found = hit(value)
                    if found:
                        return found
                    if isinstance(value, types.FunctionType) and value is not func:
                        found = scan(value, level + 1)
                        if found:
                            return found
                elif ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and ins.argval in by_name:
                    return _label(by_name[ins.argval])
            stack.extend(k for k in c.co_consts if isinstance(k, types.CodeType))
        return None

    return scan(answer, 0)


def library_mistake(answer: Any, exercise_name: str, *library: Any) -> Outcome | None:
    """``wrong(..., "library")`` when ``answer`` is, or calls, one of ``library``."""
    used = uses_library(answer, *library)
    if used is None:
        return None
    return wrong(f"your {exercise_name} uses {used}, an implementation that already "
                 "computes this step: it would pass without you writing it.", "library")


def library_hints(what: str) -> tuple[str, ...]:
    """Tiered hints for the ``library`` mistake of an exercise that asks for ``what``."""
    return (
        "That is the library's implementation (or a call to it) -- the exercise is to "
        f"write {what} yourself, from the equations of the lesson.",
        "Start again from the skeleton; numpy (and python-control or cvxpy where the "
        "exercise names them) are fine, the package function that already computes the "
        "answer is not. hint(name, 1) after your next attempt guides you from there.",
    )


def _short(value: Any) -> str:
    if isinstance(value, bool | int | float | str):
        return repr(value)
    if isinstance(value, np.ndarray):
        return f"array{value.shape}"
    return type(value).__name__
