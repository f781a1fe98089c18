# %% [markdown]
# # Lesson 01 — Spline paths by hand
#
# **What you will learn**
#
# * how the paper joins waypoints with a *natural cubic spline*, one cubic per segment
#   parameterised by $\omega \in [0, 1]$ (eqs. 1–4);
# * how the knot slopes $D_k$ follow from the tridiagonal system (8), built row by row;
# * that `auvlab.planning.spline.solve_tangents` and `scipy.interpolate.CubicSpline`
#   give the same answer;
# * why a curvature-continuous path matters for an underactuated vehicle, by comparing
#   it with a path of straight lines joined by circular arcs.

# %%
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.interpolate import CubicSpline

from auvlab.planning.spline import (
    NaturalCubicSpline,
    curvature,
    sample_batch,
    solve_tangents,
    spline_coefficients,
)

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. One cubic per segment
#
# Segment $k$ of the path is, per axis (eq. 1 for $\xi$),
#
# $$\bar\xi_k(\omega) = a_k + b_k\,\omega + c_k\,\omega^2 + d_k\,\omega^3,\qquad
#   \omega\in[0,1],\ k = 0,\dots,N_s-1 .$$
#
# Matching the waypoints and the slopes $D_k = \bar\xi_k'(0)$ at both ends gives eq. (4):
#
# $$a_k = \xi_k,\quad b_k = D_k,\quad c_k = 3(\xi_{k+1}-\xi_k) - 2D_k - D_{k+1},\quad
#   d_k = -2(\xi_{k+1}-\xi_k) + D_k + D_{k+1}.$$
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
# ## 2. The tridiagonal system (8), row by row
#
# Continuity of the second derivative at the inner knots (5) gives eq. (6),
#
# $$D_{k-1} + 4D_k + D_{k+1} = 3(\xi_{k+1}-\xi_{k-1}),\qquad k = 1,\dots,N_s-1,$$
#
# and the *natural* end conditions $\bar\xi_0''(0) = \bar\xi_{N_s-1}''(1) = 0$ give (7):
# $2D_0 + D_1 = 3(\xi_1-\xi_0)$ and $D_{N_s-1} + 2D_{N_s} = 3(\xi_{N_s}-\xi_{N_s-1})$.
# Stacked, that is the matrix equation (8):

# %%
M = np.zeros((N_s + 1, N_s + 1))
rhs = np.zeros(N_s + 1)
M[0, 0], M[0, 1] = 2.0, 1.0  # first row of (7)
rhs[0] = 3.0 * (xi[1] - xi[0])
for k in range(1, N_s):  # the rows of (6)
    M[k, k - 1], M[k, k], M[k, k + 1] = 1.0, 4.0, 1.0
    rhs[k] = 3.0 * (xi[k + 1] - xi[k - 1])
M[N_s, N_s - 1], M[N_s, N_s] = 1.0, 2.0  # last row of (7)
rhs[N_s] = 3.0 * (xi[N_s] - xi[N_s - 1])
print(M)
print("rhs =", rhs)

# %%
D_by_hand = np.linalg.solve(M, rhs)
D_library = solve_tangents(waypoints)[:, 0]  # Thomas algorithm, all axes at once
print("by hand :", np.round(D_by_hand, 6))
print("library :", np.round(D_library, 6))
print("max difference:", np.max(np.abs(D_by_hand - D_library)))

# %% [markdown]
# ## 3. Compare with scipy
#
# With the knots at $t = 0, 1, \dots, N_s$ the global parameter $\sigma = k + \omega$ is
# exactly scipy's abscissa, so `CubicSpline(..., bc_type="natural")` must give the same
# curve. Its first derivative at the knots is our $D_k$.

# %%
sp = CubicSpline(np.arange(N_s + 1), waypoints, bc_type="natural")
print("scipy slopes:", np.round(sp(np.arange(N_s + 1), 1)[:, 0], 6))
path = NaturalCubicSpline(waypoints)
sigma = np.linspace(0.0, N_s, 501)
print("max |ours - scipy| on the curve:", np.max(np.abs(path.position(sigma) - sp(sigma))))

# %% [markdown]
# The coefficients (4) of every segment are in `spline_coefficients`; here those of the
# first segment, $\xi$ axis, computed from $D$ by hand:

# %%
coef = spline_coefficients(waypoints)  # (N_s, 4, 3)
a0, b0 = xi[0], D_by_hand[0]
c0 = 3 * (xi[1] - xi[0]) - 2 * D_by_hand[0] - D_by_hand[1]
d0 = -2 * (xi[1] - xi[0]) + D_by_hand[0] + D_by_hand[1]
print("by hand:", np.round([a0, b0, c0, d0], 6))
print("library:", np.round(coef[0, :, 0], 6))

# %% [markdown]
# ## 4. Curvature
#
# The curvature of a curve $p(\omega)$ is $\kappa = |p' \times p''| / |p'|^3$, whatever
# the parameter. The fitness (14) samples it every $\Delta\omega = 0.02$ and counts the
# samples above $c_{\max} = 0.1\ \mathrm{m^{-1}}$, the inverse of the 10 m minimum
# turning radius.

# %%
pos, d1, d2 = sample_batch(coef, 0.02)
kappa = curvature(d1[:, :2], d2[:, :2])
print(f"max curvature {kappa.max():.4f} 1/m  (limit 0.1 1/m) -> tightest radius "
      f"{1 / kappa.max():.1f} m")

# %% [markdown]
# ## 5. Why curvature continuity matters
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

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
ax1.plot(waypoints[:, 0], waypoints[:, 1], "ko", label="waypoints")
ax1.plot(sp_pos[:, 0], sp_pos[:, 1], label="natural cubic spline")
ax1.plot(arc_pts[:, 0], arc_pts[:, 1], "--", label="lines + 12 m arcs")
ax1.set(xlabel=r"$\xi$ (m)", ylabel=r"$\eta$ (m)", aspect="equal", title="paths")
ax1.legend()
ax2.plot(sp_s, sp_kappa, label="spline")
ax2.step(arc_s, arc_kappa, "--", where="post", label="lines + arcs")
ax2.axhline(0.1, color="r", lw=0.8, label=r"$c_{\max}$")
ax2.set(xlabel="arc length (m)", ylabel=r"curvature $\kappa$ (1/m)", title="curvature")
ax2.legend()
fig.tight_layout()
fig.savefig(OUT / "01_curvature.png", dpi=80)

# %%
jumps = np.abs(np.diff(arc_kappa))
print(f"lines + arcs: {np.sum(jumps > 1e-9)} curvature jumps of {jumps.max():.3f} 1/m")
print(f"spline: largest change between neighbouring samples "
      f"{np.max(np.abs(np.diff(sp_kappa))):.5f} 1/m")

# %% [markdown]
# ## Summary
#
# * A natural cubic spline is fixed by the knot slopes $D_k$, the solution of the
#   tridiagonal system (8); the coefficients then follow from (4).
# * Our hand-built system, the library's Thomas algorithm and scipy agree to round-off.
# * The spline passes through every waypoint with continuous curvature; a line-and-arc
#   path jumps between $0$ and $1/R$ at every junction, which an underactuated vehicle
#   cannot follow without error.
# * The planner (lesson 02) moves the inner waypoints and scores each spline with the
#   sampled length, seabed collisions and curvature violations of eq. (14).
