/*
 * boxqp.h -- exact solver for the small strictly convex box-constrained QP of the
 * LTV-MPC guidance (paper eq. 43):
 *
 *     minimise  U^T E U + 2 U^T F   subject to  lb <= U <= ub,
 *
 * E symmetric positive definite (n <= BOXQP_MAX_N). Primal active-set method with dense
 * Cholesky solves of the free block; it ends at the KKT point, i.e. the unique minimiser
 * to round-off (Nocedal & Wright, Numerical Optimization, Alg. 16.3, specialised to
 * bounds). The Python engine solves the same QP with DAQP, a different exact method;
 * tests/test_boxqp_c.py checks both agree to round-off. No allocation, no globals, only
 * libm.
 */
#ifndef AUVLAB_BOXQP_H
#define AUVLAB_BOXQP_H

#define BOXQP_MAX_N 16

/* hidden in an FMU (only the FMI API is exported); a test library that calls the solver
 * directly defines BOXQP_PUBLIC */
#if defined(__GNUC__) && !defined(_WIN32) && !defined(__CYGWIN__) && !defined(BOXQP_PUBLIC)
#pragma GCC visibility push(hidden)
#define BOXQP_VISIBILITY_PUSHED 1
#endif

enum {
    BOXQP_OK = 0,            /* "optimal": the KKT check passed */
    BOXQP_MAX_ITER = 1,      /* iteration limit reached; U is feasible, not optimal */
    BOXQP_NOT_PD = 2,        /* a Cholesky pivot was not positive */
    BOXQP_INFEASIBLE = 3,    /* some lb[i] > ub[i] (or a NaN bound) */
    BOXQP_NON_FINITE = 4,    /* a NaN or infinity in E or F */
    BOXQP_KKT_FAILED = 5,    /* ended, but the KKT residual exceeds 100 tol */
    BOXQP_BAD_INPUT = 6      /* n out of range or a NULL pointer */
};

/*
 * Solve the QP. E is row-major n x n (symmetric; the lower triangle is used by the
 * factorisation, full rows by the gradient), F, lb, ub have n entries (bounds may be
 * -/+INFINITY; lb[i] == ub[i] fixes variable i). x0 (may be NULL) is a starting point,
 * clipped to the box; without it the start is the unconstrained minimiser clipped.
 * max_iter <= 0 picks 10 n + 20; tol <= 0 picks 1e-9 (relative multiplier tolerance).
 * On return U holds the answer (NaN for the data errors), *iterations (may be NULL) the
 * number of linear solves, *kkt (may be NULL) the scaled KKT residual. Returns BOXQP_*.
 */
int boxqp_solve(int n, const double *E, const double *F, const double *lb, const double *ub,
                const double *x0, int max_iter, double tol, double *U, int *iterations,
                double *kkt);

/* Scaled KKT residual of U (as auvlab.model.guidance.qp.kkt_residual): the largest violation of
 * the bounds (absolute) and of stationarity / multiplier signs (divided by
 * max(1, max_i sum_j |E_ij U_j| + |F_i|)); a bound counts as active within
 * 1e-12 (1 + |U_i|). */
double boxqp_kkt_residual(int n, const double *E, const double *F, const double *lb,
                          const double *ub, const double *U);

#if defined(BOXQP_VISIBILITY_PUSHED)
#pragma GCC visibility pop
#endif

#endif /* AUVLAB_BOXQP_H */
