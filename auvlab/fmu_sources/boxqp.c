/*
 * boxqp.c -- primal active-set solver for min U^T E U + 2 U^T F, lb <= U <= ub.
 *
 * Optimality (KKT) with g = E U + F (half the gradient): for each i either
 *   lb_i < U_i < ub_i and g_i = 0, or U_i = lb_i and g_i >= 0, or U_i = ub_i and g_i <= 0.
 *
 * Method: start at the unconstrained minimiser clipped into the box (variables clipped
 * form the working set W). Each iteration minimises over the free variables with W held
 * at their bounds (Cholesky of E_FF). If that point is feasible, move there and test the
 * multipliers of W: stop if none is negative, else free the most negative one. If it is
 * not feasible, move along the segment to the first bound hit and add it to W. With E
 * positive definite the cost strictly decreases along productive steps, so the method
 * terminates at the unique minimiser in finitely many iterations.
 */
#include "boxqp.h"

#include <math.h>
#include <stddef.h>

/* Cholesky factorisation in place of the m x m row-major matrix A (lower triangle);
 * returns 0 or -1 if a pivot is not positive. */
static int cholesky(int m, double *A)
{
    int i, j, k;
    for (j = 0; j < m; ++j) {
        double d = A[j * m + j];
        for (k = 0; k < j; ++k) {
            d -= A[j * m + k] * A[j * m + k];
        }
        if (!(d > 0.0) || !isfinite(d)) {
            return -1;
        }
        d = sqrt(d);
        A[j * m + j] = d;
        for (i = j + 1; i < m; ++i) {
            double s = A[i * m + j];
            for (k = 0; k < j; ++k) {
                s -= A[i * m + k] * A[j * m + k];
            }
            A[i * m + j] = s / d;
        }
    }
    return 0;
}

/* Solve L L^T x = b in place (b becomes x). */
static void chol_solve(int m, const double *L, double *b)
{
    int i, k;
    for (i = 0; i < m; ++i) {
        double s = b[i];
        for (k = 0; k < i; ++k) {
            s -= L[i * m + k] * b[k];
        }
        b[i] = s / L[i * m + i];
    }
    for (i = m - 1; i >= 0; --i) {
        double s = b[i];
        for (k = i + 1; k < m; ++k) {
            s -= L[k * m + i] * b[k];
        }
        b[i] = s / L[i * m + i];
    }
}

/* Minimise over the free variables (active[i] == 0) with the others held: x receives the
 * free values in order of index. Returns 0, or -1 if E_FF is not positive definite. */
static int solve_free(int n, const double *E, const double *F, const double *U,
                      const int *active, double *x, int *idx, int *nf_out)
{
    double A[BOXQP_MAX_N * BOXQP_MAX_N];
    int nf = 0, a, b, j;
    for (j = 0; j < n; ++j) {
        if (active[j] == 0) {
            idx[nf++] = j;
        }
    }
    *nf_out = nf;
    if (nf == 0) {
        return 0;
    }
    for (a = 0; a < nf; ++a) {
        int i = idx[a];
        double r = -F[i];
        for (j = 0; j < n; ++j) {
            if (active[j] != 0) {
                r -= E[i * n + j] * U[j];
            }
        }
        x[a] = r;
        for (b = 0; b <= a; ++b) {
            A[a * nf + b] = E[i * n + idx[b]];
        }
    }
    if (cholesky(nf, A) != 0) {
        return -1;
    }
    chol_solve(nf, A, x);
    return 0;
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

int boxqp_solve(int n, const double *E, const double *F, const double *lb, const double *ub,
                double *U, int *active, int max_iter, int *iterations)
{
    int W[BOXQP_MAX_N];
    int idx[BOXQP_MAX_N];
    double x[BOXQP_MAX_N];
    double scale = 0.0, tol;
    int i, j, nf, iter = 0, status = BOXQP_MAX_ITER;

    if (iterations != NULL) {
        *iterations = 0;
    }
    if (n < 1 || n > BOXQP_MAX_N || E == NULL || F == NULL || lb == NULL || ub == NULL ||
        U == NULL) {
        return BOXQP_BAD_INPUT;
    }
    for (i = 0; i < n; ++i) {
        if (isnan(lb[i]) || isnan(ub[i]) || !isfinite(F[i])) {
            return BOXQP_BAD_INPUT;
        }
        if (lb[i] > ub[i]) {
            return BOXQP_INFEASIBLE;
        }
        for (j = 0; j < n; ++j) {
            if (!isfinite(E[i * n + j])) {
                return BOXQP_BAD_INPUT;
            }
            if (fabs(E[i * n + j]) > scale) {
                scale = fabs(E[i * n + j]);
            }
        }
    }
    if (max_iter <= 0) {
        max_iter = 10 * n + 20;
    }

    /* starting working set: the warm start if given, else none */
    for (i = 0; i < n; ++i) {
        W[i] = 0;
        if (active != NULL) {
            if (active[i] < 0 && isfinite(lb[i])) {
                W[i] = -1;
            } else if (active[i] > 0 && isfinite(ub[i])) {
                W[i] = 1;
            }
        }
        if (lb[i] == ub[i]) {
            W[i] = -1; /* a fixed variable never leaves the working set */
        }
        U[i] = W[i] < 0 ? lb[i] : (W[i] > 0 ? ub[i] : 0.0);
    }
    /* first solve: the minimiser with W held, clipped into the box; clipped variables
     * join W. This makes the starting point feasible. */
    if (solve_free(n, E, F, U, W, x, idx, &nf) != 0) {
        return BOXQP_NOT_PD;
    }
    for (j = 0; j < nf; ++j) {
        i = idx[j];
        if (x[j] <= lb[i]) {
            U[i] = lb[i];
            W[i] = -1;
        } else if (x[j] >= ub[i]) {
            U[i] = ub[i];
            W[i] = 1;
        } else {
            U[i] = x[j];
        }
    }
    while (iter < max_iter) {
        double alpha = 1.0;
        int block = -1, block_side = 0;
        ++iter;
        if (solve_free(n, E, F, U, W, x, idx, &nf) != 0) {
            status = BOXQP_NOT_PD;
            break;
        }
        /* longest feasible step towards the free minimiser */
        for (j = 0; j < nf; ++j) {
            double d;
            i = idx[j];
            d = x[j] - U[i];
            if (d < 0.0 && x[j] < lb[i]) {
                double a = (lb[i] - U[i]) / d;
                if (a < alpha) {
                    alpha = a;
                    block = i;
                    block_side = -1;
                }
            } else if (d > 0.0 && x[j] > ub[i]) {
                double a = (ub[i] - U[i]) / d;
                if (a < alpha) {
                    alpha = a;
                    block = i;
                    block_side = 1;
                }
            }
        }
        if (block >= 0) {
            if (alpha < 0.0) {
                alpha = 0.0;
            }
            for (j = 0; j < nf; ++j) {
                i = idx[j];
                U[i] = clampd(U[i] + alpha * (x[j] - U[i]), lb[i], ub[i]);
            }
            U[block] = block_side < 0 ? lb[block] : ub[block];
            W[block] = block_side;
            continue;
        }
        for (j = 0; j < nf; ++j) {
            U[idx[j]] = x[j];
        }
        /* multipliers of the working set: mu_i = g_i at lb, -g_i at ub (must be >= 0) */
        {
            double worst = 0.0, gmax = 0.0, umax = 1.0;
            int release = -1;
            for (i = 0; i < n; ++i) {
                if (fabs(U[i]) > umax) {
                    umax = fabs(U[i]);
                }
                if (fabs(F[i]) > gmax) {
                    gmax = fabs(F[i]);
                }
            }
            tol = 1e-13 * (scale * umax + gmax);
            for (i = 0; i < n; ++i) {
                double g, mu;
                if (W[i] == 0 || lb[i] == ub[i]) {
                    continue;
                }
                g = F[i];
                for (j = 0; j < n; ++j) {
                    g += E[i * n + j] * U[j];
                }
                mu = W[i] < 0 ? g : -g;
                if (mu < -tol && mu < worst) {
                    worst = mu;
                    release = i;
                }
            }
            if (release < 0) {
                status = BOXQP_OK;
                break;
            }
            W[release] = 0;
        }
    }
    if (active != NULL) {
        for (i = 0; i < n; ++i) {
            active[i] = W[i];
        }
    }
    if (iterations != NULL) {
        *iterations = iter;
    }
    return status;
}

double boxqp_kkt_residual(int n, const double *E, const double *F, const double *lb,
                          const double *ub, const double *U)
{
    double worst = 0.0;
    int i, j;
    for (i = 0; i < n; ++i) {
        double g = F[i], r;
        for (j = 0; j < n; ++j) {
            g += E[i * n + j] * U[j];
        }
        if (U[i] < lb[i]) {
            r = lb[i] - U[i];
        } else if (U[i] > ub[i]) {
            r = U[i] - ub[i];
        } else if (U[i] == lb[i] && U[i] == ub[i]) {
            r = 0.0;
        } else if (U[i] == lb[i]) {
            r = g < 0.0 ? -g : 0.0;
        } else if (U[i] == ub[i]) {
            r = g > 0.0 ? g : 0.0;
        } else {
            r = fabs(g);
        }
        if (r > worst) {
            worst = r;
        }
    }
    return worst;
}
