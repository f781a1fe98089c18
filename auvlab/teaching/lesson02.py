"""Lesson 02 exercises: the fitness (14) and the roulette probability (10).

* ``path_fitness(points, seabed_depth, kappa, c_max)`` -- F = L (1 + N1 + N2) of eq. (14)
  from sampled points, the water depth under each sample and the sampled curvature;
  checked against a direct computation (written here, not the library's
  ``score_samples``) on splines through random waypoints over the paper's seabed (58):
  feasible ones, ones that cross the hills and ones that break the curvature limit.
* ``roulette_probabilities(fitness)`` -- the pair (P, c): P_i of eq. (10) and its constant
  c, checked against the closed form that the two requirements of (10) give (P_i
  proportional to 1 - f_i / S, the P_i summing to 1) and the property that the
  probabilities sum to 1 and favour lower (better) fitness.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auvlab.model.path import NaturalCubicSpline
from auvlab.planning import fitness as _lib_fitness
from auvlab.planning import pso as _lib_pso
from auvlab.settings.seabed import Seabed
from auvlab.teaching.answers import as_array, as_float, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

FloatArray = NDArray[np.float64]
FitnessParts = tuple[FloatArray, FloatArray, FloatArray, float]


def fitness_cases(seed: int = 7) -> list[tuple[str, FitnessParts]]:
    """Sampled test paths for eq. (14): (label, (points, seabed depth, curvature, c_max)).

    Splines through waypoints over the paper's seabed (58), sampled at d_omega = 0.02 with
    [`NaturalCubicSpline.sample`][auvlab.model.path.NaturalCubicSpline.sample]: a
    feasible detour, the straight line through the hills, a zig-zag that breaks the
    curvature limit, and random 3-D paths whose depth varies.
    """
    rng = np.random.default_rng(seed)
    seabed = Seabed()
    start, end = np.array([0.0, -10.0, 5.0]), np.array([100.0, -100.0, 5.0])
    sets = {
        "a detour around the hills": np.array([start, [15, -30, 5], [33, -43, 5],
                                               [55, -65, 5], [73, -87, 5], end]),
        "the straight line": np.linspace(start, end, 6),
        "a zig-zag": np.array([start, [20, -20, 5], [25, -45, 5], [50, -40, 5],
                               [55, -70, 5], [80, -75, 5], end]),
    }
    for i in range(3):
        inner = np.linspace(start, end, 6)[1:-1] + rng.normal(0.0, [8.0, 8.0, 2.0], (4, 3))
        inner[:, 2] = np.clip(inner[:, 2], 1.0, 9.0)
        sets[f"random 3-D path {i + 1}"] = np.vstack([start, inner, end])
    cases = []
    for label, wp in sets.items():
        _, pos, kappa = NaturalCubicSpline(wp).sample(0.02)
        depth = seabed.depth(pos[:, 0], pos[:, 1])
        cases.append((label, (pos, np.asarray(depth, dtype=float), kappa, 0.1)))
    cases.extend(_edge_cases())
    return cases


def _edge_cases() -> list[tuple[str, FitnessParts]]:
    """Short hand-made sample sets where the end samples and the ties matter.

    A descent whose *first and last* samples are inside the seabed and over-curved (the
    sums of (14) run over i = 0 .. N_s / d_omega, end points included), and a level run
    with one sample exactly at the water depth and one exactly at c_max (n_i = 1 only for
    a strict >).
    """
    n = 11
    s = np.linspace(0.0, 10.0, n)
    descent = np.column_stack([s, -s, np.linspace(6.0, 8.0, n)])
    depth = np.full(n, 9.0)
    depth[0], depth[-1] = 5.5, 7.0  # only the two end samples are deeper than the water
    kappa = np.full(n, 0.05)
    kappa[0], kappa[-1] = 0.2, 0.3  # only the end samples are over-curved
    level = np.column_stack([s, 0.5 * s, np.full(n, 5.0)])
    depth2 = np.full(n, 8.0)
    depth2[4] = 5.0  # exactly at the seabed: not inside
    depth2[7] = 4.0  # inside
    kappa2 = np.full(n, 0.02)
    kappa2[3] = 0.1  # exactly at the limit: not counted
    kappa2[8] = 0.15  # counted
    return [("a descent colliding and over-curved at its two end samples",
             (descent, depth, kappa, 0.1)),
            ("a level path with a sample exactly at the seabed and one exactly at c_max",
             (level, depth2, kappa2, 0.1))]


def _fitness(pos: FloatArray, depth: FloatArray, kappa: FloatArray, c_max: float, *,
             length: str = "polyline", inside: str = "deeper", count: str = "count",
             one: bool = True, ends: bool = True, strict: bool = True,
             form: str = "product") -> float:
    """Eq. (14) computed directly, with switches that reproduce common mistakes."""
    if not ends:  # the counts N1, N2 over the inner samples only
        inner = slice(1, -1)
        step = np.diff(pos, axis=0)
        L = float(np.sum(np.sqrt(np.sum(step**2, axis=1))))
        n1 = float(np.count_nonzero(pos[inner, 2] > depth[inner]))
        n2 = float(np.count_nonzero(kappa[inner] > c_max))
        return L * (1.0 + n1 + n2)
    if not strict:
        step = np.diff(pos, axis=0)
        L = float(np.sum(np.sqrt(np.sum(step**2, axis=1))))
        n1 = float(np.count_nonzero(pos[:, 2] >= depth))
        n2 = float(np.count_nonzero(kappa >= c_max))
        return L * (1.0 + n1 + n2)
    step = np.diff(pos, axis=0)
    if length == "polyline":
        L = float(np.sum(np.sqrt(np.sum(step**2, axis=1))))
    elif length == "horizontal":  # xi, eta only: the map view of the path
        L = float(np.sum(np.sqrt(np.sum(step[:, :2] ** 2, axis=1))))
    elif length == "squared":
        L = float(np.sum(step**2))
    else:  # chord
        L = float(np.linalg.norm(pos[-1] - pos[0]))
    zeta = pos[:, 2]
    n1 = float(np.count_nonzero(zeta > depth if inside == "deeper" else zeta < depth))
    if count == "count":
        n2 = float(np.count_nonzero(kappa > c_max))
    elif count == "none":  # the curvature left out
        n2 = 0.0
    else:  # summed curvature of the violating samples
        n2 = float(np.sum(kappa[kappa > c_max]))
    if form == "sum":  # the penalties added to the length
        return L + n1 + n2
    return L * ((1.0 if one else 0.0) + n1 + n2)


_FITNESS_VARIANTS: dict[str, Callable[..., float]] = {
    "inside_inequality": lambda *a: _fitness(*a, inside="shallower"),
    "missing_one": lambda *a: _fitness(*a, one=False),
    "curvature_summed": lambda *a: _fitness(*a, count="sum"),
    "length_chord": lambda *a: _fitness(*a, length="chord"),
    "length_squared": lambda *a: _fitness(*a, length="squared"),
    "ends_excluded": lambda *a: _fitness(*a, ends=False),
    "not_strict": lambda *a: _fitness(*a, strict=False),
    "penalty_added": lambda *a: _fitness(*a, form="sum"),
    "curvature_missing": lambda *a: _fitness(*a, count="none"),
    "length_horizontal": lambda *a: _fitness(*a, length="horizontal"),
}


@exercise(
    "path_fitness", lesson=2,
    title="The fitness (14), F = L (1 + N1 + N2), from sampled points",
    library=lambda: (_lib_fitness.score_samples, _lib_fitness.evaluate_paths,
                     _lib_fitness.swarm_fitness, _fitness),
    writes="the fitness (14)",
    hints=(
        "Three ingredients: the length L of the polyline through the samples, the number "
        "N1 of samples inside the seabed, the number N2 of samples curved more than c_max.",
        "np.diff(points, axis=0) gives the steps between samples; np.count_nonzero counts "
        "the samples where a condition holds.",
        "Depth is positive down: a sample is inside the seabed when it is deeper than the "
        "water there. The factor multiplying L is 1 + N1 + N2.",
    ),
    mistakes={
        "inside_inequality": (
            "You counted the samples that are in open water as collisions. In this paper "
            "depth zeta is positive *down*, so 'inside the seabed' means deeper than the "
            "water depth zeta^e under the point.",
            "n_i^o = 1 when zeta_i^s > zeta_i^e: compare the sample's depth with the water "
            "depth, in that direction.",
        ),
        "missing_one": (
            "A feasible path (N1 = N2 = 0) gets fitness 0 from your formula -- every "
            "feasible path would tie, whatever its length. The penalty *multiplies* the "
            "length, it does not replace it.",
            "F = L x (1 + N1 + N2): for a feasible path F is simply its length.",
        ),
        "curvature_summed": (
            "N2 is a *count* of samples whose curvature exceeds c_max, not a sum of "
            "curvatures: (14) counts violations, like N1 counts collisions.",
            "Each sample contributes n_i^c = 0 or 1: count where kappa > c_max.",
        ),
        "length_chord": (
            "L is the length of the path, not the straight-line distance from its start to "
            "its end: a detour must cost more than the straight line.",
            "Sum the lengths of the steps between consecutive samples.",
        ),
        "length_squared": (
            "Your L adds squared step lengths: each step contributes its Euclidean length "
            "sqrt(dxi^2 + deta^2 + dzeta^2).",
            "Take the square root per step, then sum over the steps.",
        ),
        "ends_excluded": (
            "Your counts leave out the first and the last sample. The sums of N1 and N2 in "
            "(14) run over i = 0 .. N_s / d_omega: a path that starts or ends inside a hill "
            "collides there too.",
            "L has one term fewer than there are samples (it sums steps); N1 and N2 sum over "
            "every sample, the two end points included.",
        ),
        "not_strict": (
            "Your counts include the ties: a sample exactly at the water depth, or exactly "
            "at the curvature limit, is counted. (14) counts only strict violations.",
            "n_i^o = 1 only when zeta_i^s is strictly greater than zeta_i^e (a sample on the "
            "seabed is not inside it); n_i^c likewise with c_max.",
        ),
        "penalty_added": (
            "Your penalties are added to the length, F = L + N1 + N2. N1 and N2 are counts, "
            "L is in metres: added, every sample inside a hill costs just 1 m, and a path "
            "that cuts through a hill for a few samples beats a detour a few metres longer. "
            "(14) makes every violation cost as much as the whole path.",
            "In (14) the bracket (1 + N1 + N2) multiplies L: a feasible path scores its "
            "length, and each violating sample adds one more path length.",
        ),
        "curvature_missing": (
            "Your F ignores the curvature: a path over the curvature limit scores as if the "
            "vehicle could fly it. (14) penalises the samples with c_i^s > c_max exactly as "
            "it penalises the samples inside the seabed.",
            "Count N2 over the samples (kappa > c_max, strictly) and put it into the bracket "
            "next to N1.",
        ),
        "length_horizontal": (
            "Your L is the length of the map view of the path (xi and eta only). The path "
            "also changes depth, and (14) measures it in 3-D: a path that climbs and dives "
            "is longer than its shadow on the chart.",
            "Each step's length is sqrt(dxi^2 + deta^2 + dzeta^2): use all three columns of "
            "points.",
        ),
        "other": (
            "The fitness does not match eq. (14). Compute L, N1 and N2 separately for one "
            "path and print them.",
            "L uses all three coordinates; N1 and N2 are counts over all N_s / d_omega + 1 "
            "samples, end points included, of strict violations (> not >=).",
        ),
    },
)
def _check_fitness(answer: Any) -> Outcome:
    cases = fitness_cases()
    suspects = set(_FITNESS_VARIANTS)
    first_bad: str | None = None
    for label, (pos, depth, kappa, c_max) in cases:
        out, bad = call(answer, "path_fitness", pos.copy(), depth.copy(), kappa.copy(), c_max)
        if bad:
            return bad
        F, bad = as_float(out, "F")
        if bad:
            return bad
        assert F is not None
        want = _fitness(pos, depth, kappa, c_max)
        if not np.isclose(F, want, rtol=1e-9, atol=1e-9) and first_bad is None:
            first_bad = f"for {label} your F = {F:.6g} does not match eq. (14)."
        suspects &= {k for k, f in _FITNESS_VARIANTS.items()
                     if np.isclose(F, f(pos, depth, kappa, c_max), rtol=1e-9, atol=1e-9)}
    if first_bad is None:
        return right(f"F = L (1 + N1 + N2) right on {len(cases)} paths: feasible ones, ones "
                     f"through the seabed, ones over the curvature limit, one colliding at "
                     f"its end samples and one with samples exactly on both limits.")
    return wrong(first_bad, sorted(suspects)[0] if suspects else "other")


_ROULETTE_CASES: tuple[FloatArray, ...] = (
    np.array([151.2, 141.4]),
    np.array([120.0, 480.0, 150.0, 3000.0]),
    np.array([141.4, 150.3, 142.0, 160.8, 1200.5, 141.9, 155.0, 170.2, 800.0, 146.6]),
    np.array([10.0, 10.0, 10.0]),
)


@exercise(
    "roulette_probabilities", lesson=2,
    title="The IPSO selection probability (10) of every global particle, and its constant c",
    library=lambda: (_lib_pso.roulette_probabilities, _lib_pso.roulette_pick),
    writes="the selection probabilities (10)",
    hints=(
        "Two requirements fix (10): P_i is proportional to 1 - f_i / S (S the total "
        "fitness of the n particles), and the n probabilities add up to 1.",
        "Write P_i = c (1 - f_i / S) and sum over i: the shares f_i / S add up to 1, so "
        "the sum of the brackets is a whole number that depends only on n. Solve for c.",
        "Build P from (10) with the c you found and return both. Check that P sums to "
        "1 and that the lowest fitness gets the largest probability.",
    ),
    mistakes={
        "rewards_worse": (
            "Your probabilities grow with the fitness, but the fitness (14) is minimised: a "
            "*lower* value is better and must be picked more often.",
            "The selection weight in (10) is 1 minus the particle's share of the total, so "
            "it falls as the share grows.",
        ),
        "not_normalised": (
            "Your probabilities do not sum to 1: the numbers 1 - f_i / S still need a "
            "normalising constant.",
            "Add up 1 - f_i / S over all n particles by hand, using that the shares f_i / S "
            "add up to 1: the total is the constant to divide by.",
        ),
        "divide_by_n": (
            "Close, but your probabilities add up to less than 1, short by the same factor "
            "for every particle: dividing by the number of particles is not the right "
            "normaliser here.",
            "Sum the brackets 1 - f_i / S over i: n ones minus the sum of the shares. "
            "Divide by that total instead of n.",
        ),
        "wrong_constant": (
            "Your P is proportional to 1 - f_i / S, as (10) says, but with a constant c "
            "that does not make the probabilities add up to 1.",
            "Sum P_i = c (1 - f_i / S) over the n particles: the left-hand side is 1, and on "
            "the right the shares f_i / S add up to 1. Solve that for c.",
        ),
        "c_not_found": (
            "Your P is right, but the c you return is not the constant in it: the exercise "
            "asks you to work c out, as a formula in the number of particles n.",
            "c is the one number with P_i = c (1 - f_i / S) for every particle. Sum that "
            "over i (the P_i add up to 1, so do the shares f_i / S) and solve for c; then "
            "build P from that c.",
        ),
        "inverse_fitness": (
            "Yours is a valid roulette (proportional to 1/f), but not the paper's rule: "
            "(10) is linear in each particle's share of the total fitness, and so only "
            "mildly selective.",
            "Start from the share f_i / S of particle i and follow (10) literally.",
        ),
        "other": (
            "The probabilities do not follow (10). Check its two requirements one at a "
            "time: is every P_i the same multiple of 1 - f_i / S, and do the n "
            "probabilities add up to 1? The message says which one fails.",
            "Work two particles by hand, with fitness values of your choice: their shares "
            "of the total, the brackets 1 - share, and the one constant that makes the two "
            "probabilities add up to 1. Then call your function on the same two values and "
            "compare, step by step.",
        ),
    },
)
def _check_roulette(answer: Any) -> Outcome:
    variants: dict[str, Callable[[FloatArray], FloatArray]] = {
        "rewards_worse": lambda f: f / f.sum(),
        "not_normalised": lambda f: 1.0 - f / f.sum(),
        "divide_by_n": lambda f: (1.0 - f / f.sum()) / f.size,
        "inverse_fitness": lambda f: (1.0 / f) / np.sum(1.0 / f),
    }
    for f in _ROULETTE_CASES:
        out, bad = call(answer, "roulette_probabilities", f.copy())
        if bad:
            return bad
        if not isinstance(out, tuple | list) or len(out) != 2 or np.ndim(out[1]) != 0:
            return wrong(f"for {f.size} particles your function returned "
                         f"{type(out).__name__} {np.shape(out)}: return the pair (P, c), "
                         "P the n probabilities and c the constant of (10).", "pair")
        P, bad = as_array(out[0], "P", f.shape)
        if bad:
            return bad
        c, bad = as_float(out[1], "c")
        if bad:
            return bad
        assert P is not None and c is not None
        brackets = 1.0 - f / f.sum()
        want_c = 1.0 / (f.size - 1)
        P_right = np.allclose(P, want_c * brackets, rtol=1e-10, atol=1e-12)
        if P_right and math.isclose(c, want_c, rel_tol=1e-10):
            continue
        shown = f"for fitness {f.tolist()} your P = {np.round(P, 4).tolist()}"
        if P_right:
            return wrong(f"for {f.size} particles your P is right, but your c = {c:.4g} is "
                         "not the constant that multiplies 1 - f_i / S in it.", "c_not_found")
        for key, g in variants.items():
            if np.allclose(P, g(f), rtol=1e-10, atol=1e-12):
                return wrong(shown + ".", key)
        return wrong(shown + _roulette_fault(f, P), _roulette_key(f, P))
    return right("P_i and c of (10) right for swarms of 2 to 10 particles; the P_i sum to 1 "
                 "and the lowest fitness gets the largest probability.")


def _proportional(f: FloatArray, P: FloatArray) -> bool:
    """P is a positive multiple of the brackets 1 - f_i / S of (10)."""
    brackets = 1.0 - f / f.sum()
    k = float(P @ brackets / (brackets @ brackets))
    return k > 0.0 and bool(np.allclose(P, k * brackets, rtol=1e-10, atol=1e-12))


def _roulette_key(f: FloatArray, P: FloatArray) -> str:
    return "wrong_constant" if _proportional(f, P) else "other"


def _roulette_fault(f: FloatArray, P: FloatArray) -> str:
    """What is off in P, said without the right probabilities."""
    if _proportional(f, P):
        return f": proportional to 1 - f_i / S, but they add up to {P.sum():.4g}, not 1."
    if not math.isclose(float(P.sum()), 1.0, rel_tol=1e-9):
        return (f": they add up to {P.sum():.4g}, not 1, and they are not proportional to "
                "1 - f_i / S.")
    return ": they add up to 1, but they are not proportional to 1 - f_i / S."
