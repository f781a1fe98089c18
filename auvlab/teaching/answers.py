"""Small tools for checkers: read a learner's answer without trusting it.

Each returns ``(value, None)`` when the answer is usable and ``(None, outcome)`` with a
diagnosed common mistake otherwise, so a checker reads::

    arr, bad = as_array(answer, "A", (4, 4))
    if bad:
        return bad
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from auvlab.teaching.core import Outcome, wrong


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


def call(func: Any, name: str, *args: Any, **kwargs: Any) -> tuple[Any, Outcome | None]:
    """``func(*args, **kwargs)``, with a learner's exception turned into a diagnosis."""
    if not callable(func):
        return None, wrong(f"{name} is not a function ({type(func).__name__}).",
                           "not_callable")
    try:
        return func(*args, **kwargs), None
    except Exception as exc:  # the learner's code may fail in any way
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


def _short(value: Any) -> str:
    if isinstance(value, bool | int | float | str):
        return repr(value)
    if isinstance(value, np.ndarray):
        return f"array{value.shape}"
    return type(value).__name__
