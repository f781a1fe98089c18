/*
 * boxqp.c -- primal active-set solver for min U^T E U + 2 U^T F, lb <= U <= ub.
 *
 * Optimality (KKT) with g = E U + F (half the gradient): for each i either
 *   lb_i < U_i < ub_i and g_i = 0, or U_i = lb_i and g_i >= 0, or U_i = ub_i and g_i <= 0.
 *
 * Method (Nocedal & Wright, Alg. 16.3, specialised to bounds):
 * 1. start at x0 clipped, or at the unconstrained minimiser -E^-1 F clipped (one linear
 *    solve; if nothing is clipped that is the answer); clipped variables form the working
 *    set W;
 * 2. minimise over the free variables with W held at its bounds (Cholesky of E_FF);
 * 3. if that point leaves the box, step to the first bound met, add it to W, go to 2;
 * 4. otherwise move there; the multipliers of W are g_i (at lb) and -g_i (at ub): if none
 *    is below -tol * scale stop, else free the most negative one and go to 2.
 * With E positive definite the cost strictly decreases between working sets, so the
 * method terminates at the unique minimiser. One iteration = one linear solve.
 */
#include "boxqp.h"

#include <math.h>
#include <stddef.h>

/* Solve E[idx, idx] z = rhs (Cholesky, row by row as the Python reference); returns 0
 * or -1 if a pivot is not positive. rhs is overwritten by z. */
static int chol_solve_sub(int n, const double *E, const int *idx, int m, double *rhs)
{
    double L[BOXQP_MAX_N * BOXQP_MAX_N];
    double w[BOXQP_MAX_N];
    int r, c, k;
    for (r = 0; r < m; ++r) {
        const double *Er = E + (size_t)idx[r] * (size_t)n;
        for (c = 0; c <= r; ++c) {
            double s = Er[idx[c]];
            for (k = 0; k < c; ++k) {
                s -= L[r * BOXQP_MAX_N + k] * L[c * BOXQP_MAX_N + k];
            }
            if (r == c) {
                if (!(s > 0.0)) {
                    return -1;
                }
                L[r * BOXQP_MAX_N + r] = sqrt(s);
            } else {
                L[r * BOXQP_MAX_N + c] = s / L[c * BOXQP_MAX_N + c];
            }
        }
    }
    for (r = 0; r < m; ++r) {
        double s = rhs[r];
        for (k = 0; k < r; ++k) {
            s -= L[r * BOXQP_MAX_N + k] * w[k];
        }
        w[r] = s / L[r * BOXQP_MAX_N + r];
    }
    for (r = m - 1; r >= 0; --r) {
        double s = w[r];
        for (k = r + 1; k < m; ++k) {
            s -= L[k * BOXQP_MAX_N + r] * rhs[k];
        }
        rhs[r] = s / L[r * BOXQP_MAX_N + r];
    }
    return 0;
}

/* g = E x + F and scale = max(1, max_i sum_j |E_ij x_j| + |F_i|). */
static double gradient(int n, const double *E, const double *F, const double *x, double *g)
{
    double scale = 1.0;
    int i, j;
    for (i = 0; i < n; ++i) {
        double s = F[i], t = fabs(F[i]);
        for (j = 0; j < n; ++j) {
            double v = E[i * n + j] * x[j];
            s += v;
            t += fabs(v);
        }
        g[i] = s;
        if (t > scale) {
            scale = t;
        }
    }
    return scale;
}

static double kkt_from_gradient(int n, const double *g, double scale, const double *lb,
                                const double *ub, const double *x)
{
    double worst = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        double xi = x[i];
        double band = 1e-12 * (1.0 + fabs(xi));
        double a = lb[i] - xi, b = xi - ub[i];
        double v = a > b ? a : b;
        int at_lo, at_hi;
        if (v > worst) {
            worst = v;
        }
        at_lo = xi - lb[i] <= band;
        at_hi = ub[i] - xi <= band;
        if (at_lo && at_hi) {
            v = 0.0;
        } else if (at_lo) {
            v = -g[i];
        } else if (at_hi) {
            v = g[i];
        } else {
            v = fabs(g[i]);
        }
        v /= scale;
        if (v > worst) {
            worst = v;
        }
    }
    if (!isfinite(worst)) {
        return INFINITY;
    }
    return worst;
}

double boxqp_kkt_residual(int n, const double *E, const double *F, const double *lb,
                          const double *ub, const double *U)
{
    double g[BOXQP_MAX_N];
    double scale;
    if (n < 1 || n > BOXQP_MAX_N) {
        return INFINITY;
    }
    scale = gradient(n, E, F, U, g);
    return kkt_from_gradient(n, g, scale, lb, ub, U);
}

int boxqp_solve(int n, const double *E, const double *F, const double *lb, const double *ub,
                const double *x0, int max_iter, double tol, double *U, int *iterations,
                double *kkt)
{
    int state[BOXQP_MAX_N]; /* -1 at lb, +1 at ub, 0 free */
    int free_idx[BOXQP_MAX_N];
    double z[BOXQP_MAX_N];
    double g[BOXQP_MAX_N];
    double total = 0.0, res = INFINITY, scale;
    int i, j, k, nf, iter = 0, clipped = 0, status = BOXQP_MAX_ITER;

    if (iterations != NULL) {
        *iterations = 0;
    }
    if (kkt != NULL) {
        *kkt = INFINITY;
    }
    if (n < 1 || n > BOXQP_MAX_N || E == NULL || F == NULL || lb == NULL || ub == NULL ||
        U == NULL) {
        return BOXQP_BAD_INPUT;
    }
    for (i = 0; i < n; ++i) {
        U[i] = NAN;
    }
    for (i = 0; i < n; ++i) {
        total += F[i];
        for (j = 0; j < n; ++j) {
            total += E[i * n + j];
        }
    }
    if (!isfinite(total)) {
        return BOXQP_NON_FINITE;
    }
    for (i = 0; i < n; ++i) {
        if (!(lb[i] <= ub[i])) {
            return BOXQP_INFEASIBLE;
        }
    }
    if (max_iter <= 0) {
        max_iter = 10 * n + 20;
    }
    if (!(tol > 0.0)) {
        tol = 1e-9;
    }

    /* 1. starting point and working set */
    if (x0 != NULL) {
        for (i = 0; i < n; ++i) {
            z[i] = x0[i];
        }
    } else {
        for (i = 0; i < n; ++i) {
            free_idx[i] = i;
            z[i] = -F[i];
        }
        iter = 1;
        if (chol_solve_sub(n, E, free_idx, n, z) != 0) {
            if (iterations != NULL) {
                *iterations = iter;
            }
            return BOXQP_NOT_PD;
        }
    }
    for (i = 0; i < n; ++i) {
        double v = z[i];
        state[i] = 0;
        if (v <= lb[i]) {
            U[i] = lb[i];
            state[i] = -1;
            clipped = 1;
        } else if (v >= ub[i]) {
            U[i] = ub[i];
            state[i] = 1;
            clipped = 1;
        } else {
            U[i] = v;
        }
    }
    if (iter == 1 && !clipped) {
        res = boxqp_kkt_residual(n, E, F, lb, ub, U);
        if (iterations != NULL) {
            *iterations = iter;
        }
        if (kkt != NULL) {
            *kkt = res;
        }
        return res <= 100.0 * tol ? BOXQP_OK : BOXQP_KKT_FAILED;
    }

    while (iter < max_iter) {
        double worst;
        int release = -1;
        ++iter;
        /* 2. minimiser on the working set */
        nf = 0;
        for (i = 0; i < n; ++i) {
            if (state[i] == 0) {
                free_idx[nf++] = i;
            }
        }
        if (nf > 0) {
            double alpha = 1.0;
            int block = -1, side = 0;
            for (k = 0; k < nf; ++k) {
                double s = -F[free_idx[k]];
                const double *Ei = E + (size_t)free_idx[k] * (size_t)n;
                for (j = 0; j < n; ++j) {
                    if (state[j] != 0) {
                        s -= Ei[j] * U[j];
                    }
                }
                z[k] = s;
            }
            if (chol_solve_sub(n, E, free_idx, nf, z) != 0) {
                for (i = 0; i < n; ++i) {
                    U[i] = NAN;
                }
                if (iterations != NULL) {
                    *iterations = iter;
                }
                return BOXQP_NOT_PD;
            }
            /* 3. step towards z, stopping at the first bound met */
            for (k = 0; k < nf; ++k) {
                double p;
                i = free_idx[k];
                p = z[k] - U[i];
                if (p < 0.0 && lb[i] - U[i] > alpha * p) {
                    alpha = (lb[i] - U[i]) / p;
                    block = i;
                    side = -1;
                } else if (p > 0.0 && ub[i] - U[i] < alpha * p) {
                    alpha = (ub[i] - U[i]) / p;
                    block = i;
                    side = 1;
                }
            }
            if (block >= 0) {
                for (k = 0; k < nf; ++k) {
                    i = free_idx[k];
                    U[i] += alpha * (z[k] - U[i]);
                }
                U[block] = side < 0 ? lb[block] : ub[block];
                state[block] = side;
                continue;
            }
            for (k = 0; k < nf; ++k) {
                U[free_idx[k]] = z[k];
            }
        }
        /* 4. multipliers of the working set */
        scale = gradient(n, E, F, U, g);
        worst = -tol * scale;
        for (i = 0; i < n; ++i) {
            double lam;
            if (state[i] == 0 || lb[i] == ub[i]) {
                continue;
            }
            lam = state[i] < 0 ? g[i] : -g[i];
            if (lam < worst) {
                worst = lam;
                release = i;
            }
        }
        if (release < 0) {
            res = kkt_from_gradient(n, g, scale, lb, ub, U);
            status = res <= 100.0 * tol ? BOXQP_OK : BOXQP_KKT_FAILED;
            break;
        }
        state[release] = 0;
    }
    if (status == BOXQP_MAX_ITER) {
        res = boxqp_kkt_residual(n, E, F, lb, ub, U);
    }
    if (iterations != NULL) {
        *iterations = iter;
    }
    if (kkt != NULL) {
        *kkt = res;
    }
    return status;
}
