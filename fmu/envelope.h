/*
 * envelope.h -- the physical envelope of a run, shared by the closed loop
 * (closed_loop.c) and its plant and controller parts (closed_loop_parts.h). The bounds
 * and codes are those of auvlab/model/envelope.py (tests/test_divergence.py checks they
 * agree): after every RK4 step the state is checked (non-finite, speeds, rates, pitch),
 * at the samples the Frenet position errors (20); the first check that fails is the one
 * reported. Included by closed_loop.c after <math.h> and its PI; never compiled alone.
 */
#ifndef AUVLAB_ENVELOPE_H
#define AUVLAB_ENVELOPE_H

#define SPEED_LIMIT 10.0
#define RATE_LIMIT 10.0
#define PITCH_LIMIT (PI / 2)
#define DIVERGENCE_LIMIT 1000.0 /* PATH_DISTANCE_LIMIT, m */
enum {
    ENV_INSIDE = 0, ENV_NON_FINITE = 1, ENV_U = 2, ENV_V = 3, ENV_W = 4, ENV_Q = 5, ENV_R = 6,
    ENV_THETA = 7, ENV_X_E = 8, ENV_Y_E = 9, ENV_Z_E = 10
};

/* envelope.state_violation: ENV_INSIDE, or the code of the first check the state
 * x[0..n-1] fails (pose x[0..4] = xi, eta, zeta, theta, psi; body velocities
 * x[5..9] = u_r, v_r, w_r, q, r), the failing value in *value. */
static inline int envelope_state(const double *x, int n, double *value)
{
    static const int index[6] = {5, 6, 7, 8, 9, 3};
    static const int code[6] = {ENV_U, ENV_V, ENV_W, ENV_Q, ENV_R, ENV_THETA};
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(x[i])) {
            *value = x[i];
            return ENV_NON_FINITE;
        }
    }
    for (i = 0; i < 6; ++i) {
        double a = fabs(x[index[i]]);
        int out = code[i] == ENV_THETA ? a >= PITCH_LIMIT
                  : a > (code[i] <= ENV_W ? SPEED_LIMIT : RATE_LIMIT);
        if (out) {
            *value = x[index[i]];
            return code[i];
        }
    }
    return ENV_INSIDE;
}

/* envelope.error_violation: ENV_INSIDE, or the code of the first position error beyond
 * DIVERGENCE_LIMIT (a NaN is beyond it), its value in *value. */
static inline int envelope_errors(double x_e, double y_e, double z_e, double *value)
{
    static const int code[3] = {ENV_X_E, ENV_Y_E, ENV_Z_E};
    double e[3];
    int i;
    e[0] = x_e;
    e[1] = y_e;
    e[2] = z_e;
    for (i = 0; i < 3; ++i) {
        if (!(fabs(e[i]) <= DIVERGENCE_LIMIT)) {
            *value = e[i];
            return code[i];
        }
    }
    return ENV_INSIDE;
}

#endif /* AUVLAB_ENVELOPE_H */
