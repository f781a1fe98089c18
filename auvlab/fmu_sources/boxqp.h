/*
 * boxqp.h -- exact solver for the small strictly convex box-constrained QP of the
 * LTV-MPC guidance (paper eq. 43):
 *
 *     minimise  U^T E U + 2 U^T F   subject to  lb <= U <= ub,
 *
 * E symmetric positive definite (n <= BOXQP_MAX_N). Primal active-set method with dense
 * Cholesky solves of the free block: it ends at the KKT point of the working set found,
 * i.e. the unique minimiser to round-off. No allocation, no globals, only libm.
 */
#ifndef AUVLAB_BOXQP_H
#define AUVLAB_BOXQP_H

#define BOXQP_MAX_N 16

enum {
    BOXQP_OK = 0,          /* solved: U is the minimiser */
    BOXQP_MAX_ITER = 1,    /* iteration limit reached; U is feasible, not optimal */
    BOXQP_NOT_PD = 2,      /* a Cholesky pivot was not positive: E is not positive definite */
    BOXQP_INFEASIBLE = 3,  /* some lb[i] > ub[i] */
    BOXQP_BAD_INPUT = 4    /* n out of range, NULL pointer or a NaN in the data */
};

/*
 * Solve the QP. E is row-major n x n (only symmetric E makes sense; the lower triangle is
 * read), F, lb, ub have n entries (bounds may be -/+INFINITY). On return U holds the
 * solution. `active` (may be NULL) gives a warm-start working set on entry (-1 = at lb,
 * +1 = at ub, 0 = free) and receives the final one. max_iter <= 0 picks 10 n + 20.
 * `iterations` (may be NULL) receives the number of active-set iterations (free-block
 * solves after the first, unconstrained one). Returns a BOXQP_* status.
 */
int boxqp_solve(int n, const double *E, const double *F, const double *lb, const double *ub,
                double *U, int *active, int max_iter, int *iterations);

/* The largest violation of the KKT conditions at U (stationarity on free variables,
 * multiplier signs on bound ones, bounds themselves), scaled by nothing. For tests. */
double boxqp_kkt_residual(int n, const double *E, const double *F, const double *lb,
                          const double *ub, const double *U);

#endif /* AUVLAB_BOXQP_H */
