/*
 * oscillator.c -- a damped, driven mass-spring oscillator: the model core that proves the
 * FMI layer (used by tests/test_fmu_layer.py only).
 *
 *     m x'' + c x' + k x = F_in + F_amp sin(w t)      (F_in ignored unless use_input)
 *
 * integrated with classic RK4 over n_sub substeps of each internal step h. Outputs x, v,
 * the mechanical energy and the number of internal steps taken. Any communication step
 * (model_advance): the substeps run on the grid m h / n_sub; a communication point off
 * that grid is reached by a partial RK4 step, which is committed (the input F_in is held
 * over each communication step, so the state at that point is the one to continue from).
 */
#include <math.h>

#include "model_api.h"

typedef struct {
    double x;
    double v;
    int steps;
    long long m;          /* RK4 substeps of h / n_sub completed (grid point m dt) */
    double t;             /* model time of (x, v): m dt, or t_to after a partial step */
} OscState;

size_t model_state_size(void) { return sizeof(OscState); }

static int check_finite(void *log, const char *name, double value)
{
    if (!isfinite(value)) {
        model_log_error(log, "parameter %s = %g is not a finite number", name, value);
        return -1;
    }
    return 0;
}

static int check_positive(void *log, const char *name, double value)
{
    if (check_finite(log, name, value) != 0) {
        return -1;
    }
    if (!(value > 0.0)) {
        model_log_error(log, "parameter %s = %g must be > 0", name, value);
        return -1;
    }
    return 0;
}

static void outputs(const OscState *s, ModelValues *v)
{
    v->r[R_x] = s->x;
    v->r[R_v] = s->v;
    v->r[R_energy] = 0.5 * v->r[R_m] * s->v * s->v + 0.5 * v->r[R_k] * s->x * s->x;
    v->i[I_steps] = s->steps;
}

int model_initialize(void *state, ModelValues *v, void *log)
{
    OscState *s = (OscState *)state;
    int bad = 0;
    bad |= check_positive(log, "m", v->r[R_m]);
    bad |= check_finite(log, "c", v->r[R_c]);
    bad |= check_finite(log, "k", v->r[R_k]);
    bad |= check_finite(log, "x0", v->r[R_x0]);
    bad |= check_finite(log, "v0", v->r[R_v0]);
    bad |= check_finite(log, "F_amp", v->r[R_F_amp]);
    bad |= check_finite(log, "omega", v->r[R_omega]);
    bad |= check_positive(log, "h", v->r[R_h]);
    if (v->i[I_n_sub] < 1 || v->i[I_n_sub] > 1000) {
        model_log_error(log, "parameter n_sub = %d must be in [1, 1000]", v->i[I_n_sub]);
        bad = 1;
    }
    if (!bad && (v->r[R_c] < 0.0 || v->r[R_k] < 0.0)) {
        model_log_error(log, "parameters c = %g and k = %g must be >= 0", v->r[R_c], v->r[R_k]);
        bad = 1;
    }
    if (bad) {
        return -1;
    }
    s->x = v->r[R_x0];
    s->v = v->r[R_v0];
    s->steps = 0;
    s->m = 0;
    s->t = 0.0;
    outputs(s, v);
    return 0;
}

double model_internal_step(const ModelValues *v) { return v->r[R_h]; }

static void rhs(const ModelValues *v, double t, double x, double xd, double *dx, double *dv)
{
    double f = v->r[R_F_amp] * sin(v->r[R_omega] * t);
    if (v->b[B_use_input]) {
        f += v->r[R_F_in];
    }
    *dx = xd;
    *dv = (f - v->r[R_c] * xd - v->r[R_k] * x) / v->r[R_m];
}

int model_do_step(void *state, ModelValues *v, double t, void *log)
{
    OscState *s = (OscState *)state;
    int n = v->i[I_n_sub], j;
    double dt = v->r[R_h] / n;
    for (j = 0; j < n; ++j) {
        double tj = t + j * dt;
        double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
        rhs(v, tj, s->x, s->v, &k1x, &k1v);
        rhs(v, tj + 0.5 * dt, s->x + 0.5 * dt * k1x, s->v + 0.5 * dt * k1v, &k2x, &k2v);
        rhs(v, tj + 0.5 * dt, s->x + 0.5 * dt * k2x, s->v + 0.5 * dt * k2v, &k3x, &k3v);
        rhs(v, tj + dt, s->x + dt * k3x, s->v + dt * k3v, &k4x, &k4v);
        s->x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        s->v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    if (!isfinite(s->x) || !isfinite(s->v)) {
        model_log_error(log, "the state is no longer finite at t = %g", t + v->r[R_h]);
        return -1;
    }
    s->steps += 1;
    outputs(s, v);
    return 0;
}

static void rk4(OscState *s, const ModelValues *v, double tj, double dt)
{
    double k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
    rhs(v, tj, s->x, s->v, &k1x, &k1v);
    rhs(v, tj + 0.5 * dt, s->x + 0.5 * dt * k1x, s->v + 0.5 * dt * k1v, &k2x, &k2v);
    rhs(v, tj + 0.5 * dt, s->x + 0.5 * dt * k2x, s->v + 0.5 * dt * k2v, &k3x, &k3v);
    rhs(v, tj + dt, s->x + dt * k3x, s->v + dt * k3v, &k4x, &k4v);
    s->x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    s->v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

int model_advance(void *state, ModelValues *v, double t_to, double *t_reached, void *log)
{
    OscState *s = (OscState *)state;
    int n = v->i[I_n_sub];
    double dt = v->r[R_h] / n;
    *t_reached = s->t;
    if (!(t_to >= s->t) || !(t_to / dt < 4.0e15)) {
        model_log_error(log, "time %g is outside the model's range", t_to);
        return -1;
    }
    while (s->t < t_to) {
        /* substep j of internal step k starts at k h + j dt (as model_do_step) */
        double tj = (double)(s->m / n) * v->r[R_h] + (double)(s->m % n) * dt;
        double next = (double)((s->m + 1) / n) * v->r[R_h] + (double)((s->m + 1) % n) * dt;
        if (next <= t_to + 1e-9 * dt) {
            if (s->t == tj) {
                rk4(s, v, tj, dt);
            } else {
                rk4(s, v, s->t, next - s->t); /* the rest of a substep begun partially */
            }
            s->m += 1;
            s->t = next;
            if (s->m % n == 0) {
                s->steps += 1;
            }
            if (next >= t_to - 1e-9 * dt) {
                break;
            }
        } else {
            rk4(s, v, s->t, t_to - s->t);
            s->t = t_to;
        }
    }
    if (!isfinite(s->x) || !isfinite(s->v)) {
        model_log_error(log, "the state is no longer finite at t = %g", t_to);
        return -1;
    }
    outputs(s, v);
    *t_reached = t_to;
    return 0;
}

int model_check_state(const void *state, const ModelValues *v)
{
    const OscState *s = (const OscState *)state;
    (void)v;
    return isfinite(s->x) && isfinite(s->v) && isfinite(s->t) && s->t >= 0.0 && s->m >= 0 &&
                   s->steps >= 0
               ? 0
               : -1;
}
