"""Lesson 11 exercise: one Gauss-Seidel master step.

``gauss_seidel_step(plant, controller, t, H, y)`` -- advance a plant with direct
feedthrough and a controller without it from t to t + H by the Gauss-Seidel scheme of
[`auvlab.fmu.master`][auvlab.fmu.master]: the controller first, on the plant's outputs
``y`` at t, giving u(t + H); then the plant over [t, t + H] with u(t + H) held; return
``(y(t + H), u(t + H))``.

The checker drives the learner's step on a small coupled system of its own (a scalar
plant x' = -a x + b u + sin t with the feedthrough output x', a PI-like controller with a
time-dependent reference), several steps in a row, and compares with its own
Gauss-Seidel step; wrong results are matched against the typical mistakes (the Jacobi
order, the plant first, the time of the wrong end of the step, the plant's inputs never
set, outputs read before the plant's step).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auvlab.teaching.answers import call
from auvlab.teaching.core import Outcome, exercise, right, wrong


class ToyPlant:
    """x' = -a x + b u + sin(t), outputs x and x' (x' depends directly on u: feedthrough),
    integrated by RK4 over each step with u held. Methods as the lesson's plant adapter:
    ``set_inputs(u)``, ``do_step(t, h)``, ``outputs()``."""

    def __init__(self, a: float = 1.3, b: float = 0.8, x0: float = 0.4) -> None:
        self.a, self.b, self.x, self.u = a, b, x0, 0.0
        self.t = 0.0

    def _f(self, t: float, x: float) -> float:
        return -self.a * x + self.b * self.u + math.sin(t)

    def set_inputs(self, u: float) -> None:
        self.u = float(u)

    def do_step(self, t: float, h: float) -> None:
        f, x = self._f, self.x
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        self.x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.t = t + h

    def outputs(self) -> dict[str, float]:
        return {"x": self.x, "x_dot": self._f(self.t, self.x)}


class ToyController:
    """z' = r(t) - x - 0.3 x' with r(t) = cos(0.7 t), output u = 2 z (a state: no
    feedthrough). ``step(t, h, measured)`` holds ``measured`` over [t, t + h] (RK4) and
    returns u(t + h)."""

    def __init__(self, z0: float = 0.1) -> None:
        self.z = z0

    def step(self, t: float, h: float, measured: dict[str, float]) -> float:
        x, xd = measured["x"], measured["x_dot"]

        def f(s: float) -> float:
            return math.cos(0.7 * s) - x - 0.3 * xd

        self.z = self.z + h / 6 * (f(t) + 4 * f(t + h / 2) + f(t + h))
        return 2.0 * self.z

    def output(self) -> float:
        return 2.0 * self.z


def _start() -> tuple[ToyPlant, ToyController, dict[str, float]]:
    p, c = ToyPlant(), ToyController()
    p.set_inputs(c.output())
    return p, c, p.outputs()


def _reference(p: ToyPlant, c: ToyController, t: float, H: float,
               y: dict[str, float]) -> tuple[dict[str, float], float]:
    u = c.step(t, H, y)
    p.set_inputs(u)
    p.do_step(t, H)
    return p.outputs(), u


def _jacobi(p: ToyPlant, c: ToyController, t: float, H: float,
            y: dict[str, float]) -> tuple[dict[str, float], float]:
    u = c.step(t, H, y)
    p.do_step(t, H)
    p.set_inputs(u)
    return p.outputs(), u


def _plant_first(p: ToyPlant, c: ToyController, t: float, H: float,
                 y: dict[str, float]) -> tuple[dict[str, float], float]:
    p.do_step(t, H)
    u = c.step(t, H, p.outputs())
    p.set_inputs(u)
    return p.outputs(), u


def _late_time(p: ToyPlant, c: ToyController, t: float, H: float,
               y: dict[str, float]) -> tuple[dict[str, float], float]:
    u = c.step(t + H, H, y)
    p.set_inputs(u)
    p.do_step(t + H, H)
    return p.outputs(), u


def _stale(p: ToyPlant, c: ToyController, t: float, H: float,
           y: dict[str, float]) -> tuple[dict[str, float], float]:
    u = c.step(t, H, y)
    p.set_inputs(u)
    before = p.outputs()
    p.do_step(t, H)
    return before, u


def _inputs_never_set(p: ToyPlant, c: ToyController, t: float, H: float,
                      y: dict[str, float]) -> tuple[dict[str, float], float]:
    u = c.step(t, H, y)
    p.do_step(t, H)
    return p.outputs(), u


def _trace(step: Any, H: float, n: int) -> tuple[np.ndarray | None, Outcome | None]:
    """Rows (x, x_dot, u) after each of n steps of ``step``; or a diagnosis."""
    p, c, y = _start()
    rows = []
    t = 0.0
    for _ in range(n):
        out, bad = call(step, "gauss_seidel_step", p, c, t, H, dict(y))
        if bad:
            return None, bad
        if out is None:
            return None, wrong("gauss_seidel_step returned None.", "none")
        if not isinstance(out, tuple | list) or len(out) != 2 or not isinstance(out[0], dict):
            return None, wrong("return a pair (outputs, u): the plant's outputs as the dict "
                               "plant.outputs() gives, and the controller's u.", "pair")
        y_new, u = out
        try:
            row = [float(y_new["x"]), float(y_new["x_dot"]), float(u)]
        except (KeyError, TypeError, ValueError):
            return None, wrong("the outputs must be the dict of plant.outputs() and u a "
                               "number.", "not_numeric")
        if not all(math.isfinite(v) for v in row):
            return None, wrong("your step produced NaN or inf.", "nan")
        rows.append(row)
        y = y_new
        t += H
    return np.asarray(rows), None


@exercise(
    "gauss_seidel_step", lesson=11,
    title="One Gauss-Seidel step of the co-simulation master",
    hints=(
        "Gauss-Seidel: the subsystem without direct feedthrough (the controller) steps "
        "first, on the plant's outputs at t; the plant then steps with the controller's "
        "newest output.",
        "Four calls in this order: controller.step(...), plant.set_inputs(...), "
        "plant.do_step(...), and plant.outputs() for the return.",
        "Both steps start at the same communication point t and have the length H.",
    ),
    mistakes={
        "jacobi": (
            "Your plant stepped with the old actuator value u(t): that is the Jacobi "
            "scheme, where both parts use the values of t.",
            "In Gauss-Seidel the plant uses what the controller has just computed: set the "
            "plant's inputs before its step, not after.",
        ),
        "plant_first": (
            "Your plant stepped first and the controller then saw the plant's outputs at "
            "t + H: a Gauss-Seidel order, but the other one.",
            "The controller has no direct feedthrough and the plant has: step the "
            "controller first, on y(t), so that the plant's outputs at t + H are computed "
            "with the input they are read with.",
        ),
        "wrong_time": (
            "Your steps start at t + H: a step's first argument is the communication "
            "point it starts from.",
            "The time-dependent parts (the sea, the guidance instants k T) are evaluated "
            "from that time; both calls take t.",
        ),
        "inputs_never_set": (
            "Your plant never received the controller's output: it ran every step with the "
            "actuator value it started with, as if the fins were stuck. Stepping the "
            "controller computes u; only the master can hand it to the plant.",
            "The plant's inputs are the master's to set, once per step: which of the "
            "plant's methods takes u, and must it come before or after its step for u to be "
            "held over [t, t + H]?",
        ),
        "stale_outputs": (
            "The outputs you returned are those of t, read before the plant's step: the "
            "next step would then be fed old measurements (an off-by-one step).",
            "Read plant.outputs() after plant.do_step(...).",
        ),
        "other": (
            "The step differs from the Gauss-Seidel step in a way the checker does not "
            "recognise; compare your four calls with the scheme in the lesson's maths "
            "cell.",
        ),
    },
)
def _check_gauss_seidel(answer: Any) -> Outcome:
    H, n = 0.4, 6
    got, bad = _trace(answer, H, n)
    if bad:
        return bad
    assert got is not None
    want, _ = _trace(_reference, H, n)
    assert want is not None
    if np.allclose(got, want, rtol=1e-12, atol=1e-12):
        return right(f"{n} Gauss-Seidel steps of H = {H} s agree with the checker's to 1e-12.")
    for key, variant in (("jacobi", _jacobi), ("plant_first", _plant_first),
                         ("wrong_time", _late_time), ("inputs_never_set", _inputs_never_set),
                         ("stale_outputs", _stale)):
        other, _ = _trace(variant, H, n)
        if other is not None and np.allclose(got, other, rtol=1e-12, atol=1e-12):
            return wrong(f"after {n} steps of H = {H} s your u is {got[-1, 2]:.6f}; "
                         "the Gauss-Seidel value differs.", key)
    return wrong(f"after {n} steps of H = {H} s your u is {got[-1, 2]:.6f}, which matches "
                 "neither Gauss-Seidel nor a known mistake.", "other")
