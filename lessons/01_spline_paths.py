# %% [markdown]
# # Lesson 01 — Spline paths by hand
#
# **What you will learn**
#
# * how the paper joins waypoints with a *natural cubic spline*, one cubic per segment
#   parameterised by $\omega \in [0, 1]$ (eqs. 1–4);
# * how the knot slopes $D_k$ follow from the tridiagonal system (8) — you build and
#   solve it yourself, and a checker compares it with an independent spline;
# * how the coefficients (4) of every segment follow from the waypoints and the slopes;
# * why a curvature-continuous path matters for an underactuated vehicle, by comparing
#   it with a path of straight lines joined by circular arcs.
#
# **Prerequisites**: none in the course (this is the first lesson). Maths: polynomials
# and their derivatives, solving a linear system with `numpy.linalg.solve`.
#
# **Estimated time**: 40 minutes (15 of them for the two exercises).

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
from scipy.interpolate import CubicSpline

from auvlab.model.path import (
    NaturalCubicSpline,
    curvature,
    sample_batch,
    spline_coefficients,
)
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()

# %% [markdown]
# ## 1. One cubic per segment
#
# Segment $k$ of the path is, per axis (eq. 1 for $\xi$),
#
# $$\bar\xi_k(\omega) = a_k + b_k\,\omega + c_k\,\omega^2 + d_k\,\omega^3,\qquad
#   \omega\in[0,1],\ k = 0,\dots,N_s-1 .$$
#
# Its four coefficients are fixed by the value and the slope $D_k = \bar\xi_k'(0)$ at
# both ends of the segment (eq. 2); the first two give $a_k = \xi_k$, $b_k = D_k$ at once,
# and the two at $\omega = 1$ are eq. (3):
#
# $$\xi_{k+1} = \xi_k + D_k + c_k + d_k,\qquad D_{k+1} = D_k + 2c_k + 3d_k .$$
#
# Solving (3) for $c_k, d_k$ gives the coefficients (4) — Exercise 2 below. First the
# slopes $D_k$ themselves.
#
# We use the six waypoints of the package's default path (5 segments, 5 m depth).

# %%
waypoints = np.array([
    [0.0, -10.0, 5.0], [15.0, -30.0, 5.0], [33.0, -43.0, 5.0],
    [55.0, -65.0, 5.0], [73.0, -87.0, 5.0], [100.0, -100.0, 5.0],
])
N_s = len(waypoints) - 1
xi = waypoints[:, 0]
print("N_s =", N_s, " xi =", xi)

# %% [markdown]
# ## 2. The tridiagonal system (8) — Exercise 1
#
# Continuity of the second derivative at the inner knots, eq. (5),
#
# $$\bar\xi_{k-1}''(1) = 2c_{k-1} + 6d_{k-1} = \bar\xi_k''(0) = 2c_k,\qquad
#   k = 1,\dots,N_s-1,$$
#
# with $c_k, d_k$ from (4) gives eq. (6),
#
# $$D_{k-1} + 4D_k + D_{k+1} = 3(\xi_{k+1}-\xi_{k-1}),\qquad k = 1,\dots,N_s-1,$$
#
# and the *natural* end conditions $\bar\xi_0''(0) = \bar\xi_{N_s-1}''(1) = 0$ give (7):
#
# $$2D_0 + D_1 = 3(\xi_1-\xi_0),\qquad D_{N_s-1} + 2D_{N_s} = 3(\xi_{N_s}-\xi_{N_s-1}).$$
#
# Stacked, that is the matrix equation (8): an $(N_s+1)\times(N_s+1)$ tridiagonal matrix
# times $[D_0,\dots,D_{N_s}]^T$.
#
# **Exercise 1.** Write `spline_tangents(xi)`: given the coordinates $\xi_0,\dots,\xi_{N_s}$
# of the waypoints along one axis (a 1-D array), build the matrix and the right-hand side
# of (8) and return the slopes $D_0,\dots,D_{N_s}$ (with numpy; the point is to build
# the system, so a spline library that solves it for you does not count). The checker
# tries waypoint sets of several sizes. `hint("spline_tangents", 2)` gives more help
# after a wrong answer.

# %%
def spline_tangents(xi):
    xi = np.asarray(xi, dtype=float)
    raise NotImplementedError("build the matrix and right-hand side of (8), then solve")


print(check("spline_tangents", spline_tangents))

# %% [markdown]
# ## 3. The coefficients (4) — Exercise 2
#
# Once the slopes are known, each segment's cubic is fixed by its value and slope at both
# ends, eq. (2):
#
# $$\bar\xi_k(0) = \xi_k,\quad \bar\xi_k(1) = \xi_{k+1},\quad \bar\xi_k'(0) = D_k,\quad
#   \bar\xi_k'(1) = D_{k+1}.$$
#
# **Exercise 2.** Write `segment_coefficients(xi, D)` returning an array of shape
# $(N_s, 4)$ whose row $k$ is $(a_k, b_k, c_k, d_k)$ of eq. (4) (constant coefficient
# first). The checker verifies the four conditions above on every segment of several
# splines.

# %%
def segment_coefficients(xi, D):
    xi, D = np.asarray(xi, dtype=float), np.asarray(D, dtype=float)
    raise NotImplementedError("one row (a_k, b_k, c_k, d_k) per segment")


print(check("segment_coefficients", segment_coefficients))

# %% [markdown]
# ## 4. From here on: the library, checked against scipy
#
# The rest of the lesson uses the package (`auvlab.model.path`), so it runs whatever
# your answers. The library solves system (8) with the Thomas algorithm (forward sweep,
# back substitution: $O(N_s)$ operations instead of the $O(N_s^3)$ of a dense solve), for
# all three axes and a whole swarm of waypoint sets at once, and keeps the coefficients
# of all axes in one array of shape $(N_s, 4, 3)$.
#
# With the knots at $t = 0, 1, \dots, N_s$ the global parameter $\sigma = k + \omega$ is
# exactly scipy's abscissa, so `CubicSpline(..., bc_type="natural")` must give the same
# curve. The library's curve against scipy's, for all three axes:

# %%
path = NaturalCubicSpline(waypoints)
coef = spline_coefficients(waypoints)  # (N_s, 4, 3)
sp = CubicSpline(np.arange(N_s + 1), waypoints, bc_type="natural")
sigma = np.linspace(0.0, N_s, 501)
print("max |curve - scipy curve| (m):", np.max(np.abs(path.position(sigma) - sp(sigma))))
print("coefficient array:", coef.shape, "| path length", round(path.length(), 2), "m")

# %% [markdown]
# ## 5. Curvature
#
# The curvature of a curve $p(\omega)$ is, whatever the parameter,
#
# $$\kappa = \frac{|p' \times p''|}{|p'|^3}\qquad(\mathrm{m^{-1}}).$$
#
# The fitness (14) samples it every $\Delta\omega = 0.02$ and counts the
# samples above $c_{\max} = 0.1\ \mathrm{m^{-1}}$, the inverse of the 10 m minimum
# turning radius.

# %%
pos, d1, d2 = sample_batch(coef, 0.02)
kappa = curvature(d1[:, :2], d2[:, :2])
print(f"max curvature {kappa.max():.4f} 1/m  (limit 0.1 1/m) -> tightest radius "
      f"{1 / kappa.max():.1f} m")

# %% [markdown]
# ## 6. Why curvature continuity matters
#
# The classic alternative joins the waypoints by straight lines and rounds each corner
# with a circular arc. Its curvature is 0 on the lines and $1/R$ on the arcs: it *jumps*
# at every junction. A vehicle whose yaw rate is $r = u\,\kappa$ would need an
# instantaneous change of $r$ there, i.e. an infinite yaw acceleration — impossible for
# fins that only produce a moment. The spline's curvature is continuous (its second
# derivative is), so the required yaw rate changes smoothly.

# %%
def polyline_with_arcs(points, radius, n_arc=60, n_line=60):
    """Points and exact curvature of a 2-D polyline whose corners are rounded by arcs."""
    pts = np.asarray(points, dtype=float)
    out, kap = [pts[0]], [0.0]
    for i in range(1, len(pts) - 1):
        a, b, c = pts[i - 1], pts[i], pts[i + 1]
        u1 = (b - a) / np.linalg.norm(b - a)
        u2 = (c - b) / np.linalg.norm(c - b)
        turn = np.arctan2(u1[0] * u2[1] - u1[1] * u2[0], u1 @ u2)
        cut = radius * np.tan(abs(turn) / 2)  # distance from corner to tangent points
        p_in = b - cut * u1  # the arc starts here and ends at b + cut * u2
        line = np.linspace(out[-1], p_in, n_line)[1:]
        out.extend(line)
        kap.extend([0.0] * len(line))
        normal = np.sign(turn) * np.array([-u1[1], u1[0]])
        centre = p_in + radius * normal
        start = np.arctan2(*(p_in - centre)[::-1])
        for s in np.linspace(0.0, turn, n_arc)[1:]:
            out.append(centre + radius * np.array([np.cos(start + s), np.sin(start + s)]))
            kap.append(1.0 / radius)
    line = np.linspace(out[-1], pts[-1], n_line)[1:]
    out.extend(line)
    kap.extend([0.0] * len(line))
    out = np.array(out)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(out, axis=0), axis=1))])
    return out, s, np.array(kap)


arc_pts, arc_s, arc_kappa = polyline_with_arcs(waypoints[:, :2], radius=12.0)
fine = np.linspace(0.0, N_s, 2001)
sp_pos = path.position(fine)
sp_s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(sp_pos, axis=0), axis=1))])
sp_kappa = path.curvature(fine)

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 8), height_ratios=(1.3, 1))
ax1.plot(sp_pos[:, 0], sp_pos[:, 1], color="C0", label="natural cubic spline (1)-(8)")
ax1.plot(arc_pts[:, 0], arc_pts[:, 1], "--", color="C1", label="straight lines + 12 m arcs")
ax1.plot(waypoints[:, 0], waypoints[:, 1], "ko", label="waypoints")
ax1.set(xlabel=r"$\xi$ (m)", ylabel=r"$\eta$ (m)", aspect="equal",
        title="Two paths through the same waypoints (depth 5 m)")
ax1.legend(loc="upper right")
ax2.plot(sp_s, sp_kappa, color="C0", label="natural cubic spline: continuous")
ax2.step(arc_s, arc_kappa, "--", color="C1", where="post",
         label=r"lines + arcs: jumps between 0 and $1/R$")
ax2.axhline(0.1, color="r", lw=1.0, label=r"limit $c_{\max} = 0.1\ \mathrm{m^{-1}}$")
ax2.set(xlabel="arc length along the path (m)", ylabel=r"curvature $\kappa$ (1/m)",
        title="Curvature along the path", ylim=(0.0, 0.175))
ax2.legend(loc="upper center", ncol=1)
fig.tight_layout()
save(fig, "01_curvature")

# %%
jumps = np.abs(np.diff(arc_kappa))
print(f"lines + arcs: {np.sum(jumps > 1e-9)} curvature jumps of {jumps.max():.3f} 1/m")
print(f"spline: largest change between neighbouring samples "
      f"{np.max(np.abs(np.diff(sp_kappa))):.5f} 1/m")

# %% [markdown]
# ## Summary
#
# * A natural cubic spline is fixed by the knot slopes $D_k$, the solution of the
#   tridiagonal system (8), $D_{k-1} + 4D_k + D_{k+1} = 3(\xi_{k+1}-\xi_{k-1})$ inside and
#   the natural rows $2, 1$ and $1, 2$ at the ends.
# * Your hand-built system (Exercise 1), the library's Thomas algorithm and scipy's
#   natural spline give the same curve; the coefficients (4) (Exercise 2) follow from
#   the end conditions (2)-(3) of each segment.
# * The spline passes through every waypoint with continuous curvature; a line-and-arc
#   path jumps between $0$ and $1/R$ at every junction, which an underactuated vehicle
#   cannot follow without error.
# * The planner (lesson 02) moves the inner waypoints and scores each spline with the
#   sampled length, seabed collisions and curvature violations of eq. (14).
