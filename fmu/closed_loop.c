/*
 * closed_loop.c -- the model core of the closed-loop FMU: the C mirror of
 * auvlab/model/loop.py and the modules it uses, operation for operation.
 *
 *   spline path (1)-(8)            auvlab/model/path.py
 *   REMUS 100 plant (15)-(18)      auvlab/model/vehicle.py  (coupled or nominal)
 *   waves (Airy)                   auvlab/model/waves.py     (components as parameters)
 *   Frenet errors (20), (25)       auvlab/model/frenet.py
 *   virtual target (26)-(30)       auvlab/model/virtual_target.py
 *   LTV-MPC (31)-(43)              auvlab/model/guidance/mpc.py (split in two channels, below)
 *                                  + boxqp.c (exact box QP; Python: DAQP, guidance/qp.py)
 *   LOS                            auvlab/model/guidance/los.py
 *   ADSMC (44)-(55)                auvlab/model/control/adsmc.py
 *   cascade, RK4, sample/hold      auvlab/model/loop.py
 *
 * Time base: the internal step of the FMU is the guidance period T. At t_k = k T the
 * guidance law runs on the errors at x(t_k) and its command is held over [t_k, t_k + T),
 * during which the continuous part is integrated by `substeps` classical RK4 steps; after
 * each RK4 step the actuator states are clipped and sigma is clamped at the path end.
 * The outputs at t_k are the signals of auvlab.results.trajectory.SIGNALS at (t_k, x(t_k), cmd_k).
 * The model clock starts at 0 at the FMU's start time (the Python reference starts at 0).
 *
 * Any communication step (model_advance): whole periods are model_do_step, unchanged. A
 * communication point inside period k is reached by the whole RK4 substeps of the period
 * up to it plus one partial RK4 step of the remainder, all from x(t_k) and not committed:
 * the state at the grid points stays that of model_do_step, so the samples at k T are
 * bit-identical for every communication step h. Before any point inside period k is
 * reported, the whole period is integrated once (cached) to learn whether the target
 * reaches the path end in it; if so the run ends at t_k for every h, as with h = T.
 *
 * Expressions are written in the same order as the Python source, so both compute the
 * same numbers to round-off. Where they differ in form, it is on purpose: cos/sin of the
 * path angles are the components of the unit tangent (path_point; exact in real
 * arithmetic), the sums of an irregular sea use the vectorisable exp/sin/cos of
 * array_math.h (each within an ulp) in four partial sums, and numpy or LAPACK do the
 * inverse mass matrix and the initial nearest-point search on the Python side.
 */
/* clock_gettime (qp_time): POSIX.1b, declared only when asked for under -std=c99 */
#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 199309L
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "boxqp.h"
#include "model_api.h"

/* A part FMU (model_vars.h of auvlab.fmu.parts defines MODEL_PART_PLANT or
 * MODEL_PART_CONTROLLER): the same functions, but the model API of the part
 * (closed_loop_parts.h, included at the end) instead of the closed loop's; each part
 * uses a subset of the functions below. */
#if defined(MODEL_PART_PLANT) || defined(MODEL_PART_CONTROLLER)
#define MODEL_PART 1
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#endif

#define PI 3.14159265358979323846
#define N_STATE 18
#define I_SIGMA 10
#define I_DXP 11
#define I_XTAU 12
#define I_DS 13
#define I_DR 14
#define MAX_SEG (N_path_xi - 1)
#define MAX_WAVES N_wave_components_amplitude
#define MAX_NC BOXQP_MAX_N
#define MAX_NP 200
#define MIN_FIN_SPEED 0.2
/* The physical envelope of a run (bounds, ENV_* codes and the two checks): envelope.h,
 * shared with the parts. The first failure ends the run with its code in cl->diverged. */
#include "envelope.h"
/* exp, sin and cos of arrays for the wave sum of an irregular sea (vectorisable, the
 * same bits at every optimisation level) */
#include "array_math.h"
#define WAVE_BLOCK 64

/* ---------------------------------------------------------------- data ------------- */

typedef struct {
    double X_u, X_uu, Y_v, Y_vv, Z_w, Z_ww, M_q, M_qq, N_r, N_rr;
    double surge_mass, sway_mass, heave_mass, pitch_inertia, yaw_inertia;
    double z_g_weight, M_uuds, N_uudr;
} Nominal;

typedef struct {
    double X_uu, Y_vv, Z_ww, M_qq, N_rr, Y_rr, Z_qq, M_ww, N_vv;
    double Y_uv, Y_ur, Z_uw, Z_uq, M_uw, M_uq, N_uv, N_ur;
    double Y_uudr, Z_uuds, M_uuds, N_uudr;
} Scaled;

typedef struct {
    double position[3];
    double theta_F, psi_F, dtheta_dsigma, dpsi_dsigma, speed;
    double cos_theta_F, sin_theta_F, cos_psi_F, sin_psi_F; /* of the unit tangent */
} PathPoint;  /* the loop needs no curvature (the planner's check is in Python) */

typedef struct {
    double x_e, y_e, z_e, theta_e, psi_e;
} Errors;

typedef struct {
    int Nc;
    double Mpp[MAX_NC][MAX_NC];
    double Maa[MAX_NC][MAX_NC];
    double Gp[MAX_NC], Gpa[MAX_NC], Ga[MAX_NC];
} Channel;

typedef struct {
    double theta_ed, psi_ed, k_theta, k_psi, solve_time;
    int failed, iterations;
} Command;

typedef struct {
    double actuator_rate, estimate_rate, s, V, disturbance;
} LoopOutput;

typedef struct {
    /* settings derived at initialisation */
    int n_seg;
    double coef[MAX_SEG > 0 ? MAX_SEG : 1][4][3];
    Nominal model;      /* the controllers' model (18) */
    int coupled;        /* plant: 1 coupled (Prestero), 0 nominal (18) */
    Nominal plant_nom;  /* nominal plant (scaled by hydro_scale) */
    Scaled c;           /* coupled plant: scaled coefficients */
    double inv[5][5];   /* coupled plant: inverse mass matrix */
    double fin_limit, thrust_limit;
    /* waves */
    int n_waves, deep;
    double depth, cb, sb;
    double w_aw[MAX_WAVES], w_k[MAX_WAVES], w_w[MAX_WAVES], w_phi[MAX_WAVES];
    double w_kc[MAX_WAVES], w_ks[MAX_WAVES], w_off[MAX_WAVES], w_awd[MAX_WAVES];
    /* guidance */
    int law;            /* 0 MPC, 1 LOS */
    Channel vert, lat;
    double Tu;
    double held_theta, held_psi;
    int failures;
    /* the run */
    double x[N_STATE];
    long long k;
    Command cmd;
    int done;
    int diverged;          /* ENV_* code of the envelope check that ended the run */
    double diverged_value; /* the value of that signal */
    double diverged_time;  /* and when (after an RK4 step, or a sample) */
    /* model_advance inside a period: the look-ahead of period end_k (does the target
     * reach the path end in it?) and a cursor (x after cur_j substeps of period cur_k) */
    long long end_k, cur_k;
    int end_stops, cur_j;
    double xc[N_STATE];
} CL;

#if !defined(MODEL_PART)
size_t model_state_size(void) { return sizeof(CL); }

double model_internal_step(const ModelValues *v) { return v->r[R_run_guidance_period]; }
#endif

static double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/* Python's max(a, b) / min(a, b) for floats (first argument wins ties and NaN). */
static double pymax(double a, double b) { return b > a ? b : a; }
static double pymin(double a, double b) { return b < a ? b : a; }

/* ---------------------------------------------------------------- spline ----------- */

/* Natural cubic spline coefficients, eqs. (4), (8) (spline.py solve_tangents and
 * spline_coefficients, Thomas algorithm). */
static void spline_build(CL *cl, const double *px, const double *py, const double *pz,
                         int npts)
{
    double P[N_path_xi][3];
    double rhs[N_path_xi][3], dprime[N_path_xi][3], D[N_path_xi][3];
    double diag[N_path_xi], cprime[N_path_xi];
    int n = npts - 1, i, d;
    for (i = 0; i < npts; ++i) {
        P[i][0] = px[i];
        P[i][1] = py[i];
        P[i][2] = pz[i];
    }
    for (d = 0; d < 3; ++d) {
        rhs[0][d] = 3.0 * (P[1][d] - P[0][d]);
        rhs[n][d] = 3.0 * (P[n][d] - P[n - 1][d]);
        for (i = 1; i < n; ++i) {
            rhs[i][d] = 3.0 * (P[i + 1][d] - P[i - 1][d]);
        }
    }
    for (i = 0; i <= n; ++i) {
        diag[i] = 4.0;
    }
    diag[0] = diag[n] = 2.0;
    cprime[0] = 1.0 / diag[0];
    for (d = 0; d < 3; ++d) {
        dprime[0][d] = rhs[0][d] / diag[0];
    }
    for (i = 1; i <= n; ++i) {
        double denom = diag[i] - cprime[i - 1];
        cprime[i] = 1.0 / denom;
        for (d = 0; d < 3; ++d) {
            dprime[i][d] = (rhs[i][d] - dprime[i - 1][d]) / denom;
        }
    }
    for (d = 0; d < 3; ++d) {
        D[n][d] = dprime[n][d];
    }
    for (i = n - 1; i >= 0; --i) {
        for (d = 0; d < 3; ++d) {
            D[i][d] = dprime[i][d] - cprime[i] * D[i + 1][d];
        }
    }
    for (i = 0; i < n; ++i) {
        for (d = 0; d < 3; ++d) {
            double dp = P[i + 1][d] - P[i][d];
            cl->coef[i][0][d] = P[i][d];
            cl->coef[i][1][d] = D[i][d];
            cl->coef[i][2][d] = 3.0 * dp - 2.0 * D[i][d] - D[i + 1][d];
            cl->coef[i][3][d] = -2.0 * dp + D[i][d] + D[i + 1][d];
        }
    }
    cl->n_seg = n;
}

static void split(const CL *cl, double sigma, int *k, double *w)
{
    int n = cl->n_seg;
    int kk = (int)floor(sigma);
    kk = kk < 0 ? 0 : (kk > n - 1 ? n - 1 : kk);
    *k = kk;
    *w = sigma - kk;
}

/* NaturalCubicSpline.point + _geometry */
static PathPoint path_point(const CL *cl, double sigma)
{
    PathPoint pp;
    double p[3], d1[3], d2[3];
    double w, w2, x1, y1, z1, x2, y2, z2, h2, h, speed, dh;
    int k, i;
    split(cl, sigma, &k, &w);
    w2 = w * w;
    for (i = 0; i < 3; ++i) {
        const double a = cl->coef[k][0][i], b = cl->coef[k][1][i];
        const double c = cl->coef[k][2][i], d = cl->coef[k][3][i];
        p[i] = a + b * w + c * w2 + d * w2 * w;
        d1[i] = b + 2.0 * c * w + 3.0 * d * w2;
        d2[i] = 2.0 * c + 6.0 * d * w;
    }
    x1 = d1[0]; y1 = d1[1]; z1 = d1[2];
    x2 = d2[0]; y2 = d2[1]; z2 = d2[2];
    h2 = x1 * x1 + y1 * y1;
    h = sqrt(h2);
    speed = sqrt(h2 + z1 * z1);
    pp.psi_F = atan2(y1, x1);
    pp.theta_F = atan2(-z1, h);
    /* cos and sin of the two angles are the components of the unit tangent: the same
     * numbers as cos(atan2(..)) to round-off, without four libm calls per derivative
     * (libm where the tangent is vertical or zero, so the degenerate cases agree too) */
    if (h > 0.0) {
        pp.cos_psi_F = x1 / h;
        pp.sin_psi_F = y1 / h;
        pp.cos_theta_F = h / speed;
        pp.sin_theta_F = -z1 / speed;
    } else {
        pp.cos_psi_F = cos(pp.psi_F);
        pp.sin_psi_F = sin(pp.psi_F);
        pp.cos_theta_F = cos(pp.theta_F);
        pp.sin_theta_F = sin(pp.theta_F);
    }
    pp.dpsi_dsigma = h2 > 0.0 ? (x1 * y2 - y1 * x2) / h2 : 0.0;
    dh = h > 0.0 ? (x1 * x2 + y1 * y2) / h : 0.0;
    pp.dtheta_dsigma = speed > 0.0 ? (h * (-z2) - (-z1) * dh) / (speed * speed) : 0.0;
    pp.speed = speed;
    pp.position[0] = p[0];
    pp.position[1] = p[1];
    pp.position[2] = p[2];
    return pp;
}

/* NaturalCubicSpline.derivative at a scalar sigma (the basis-row form of _basis). */
static void path_derivative(const CL *cl, double sigma, int order, double out[3])
{
    double B[4], w;
    int k, i;
    split(cl, sigma, &k, &w);
    if (order == 0) {
        B[0] = 1.0; B[1] = w; B[2] = w * w; B[3] = w * w * w;
    } else if (order == 1) {
        B[0] = 0.0; B[1] = 1.0; B[2] = 2.0 * w; B[3] = 3.0 * w * w;
    } else {
        B[0] = 0.0; B[1] = 0.0; B[2] = 2.0; B[3] = 6.0 * w;
    }
    for (i = 0; i < 3; ++i) {
        out[i] = B[0] * cl->coef[k][0][i] + B[1] * cl->coef[k][1][i] +
                 B[2] * cl->coef[k][2][i] + B[3] * cl->coef[k][3][i];
    }
}

/* simulation.nearest_parameter: dense search (200 samples per segment), Newton polish. */
static double nearest_parameter(const CL *cl, const double point[3])
{
    int n = cl->n_seg * 200 + 1, i, it;
    double end = (double)cl->n_seg, step = end / (double)(n - 1);
    double best = INFINITY, s = 0.0;
    for (i = 0; i < n; ++i) {
        double sig = i == n - 1 ? end : (double)i * step + 0.0;
        double p[3], dx, dy, dz, d;
        path_derivative(cl, sig, 0, p);
        dx = p[0] - point[0];
        dy = p[1] - point[1];
        dz = p[2] - point[2];
        d = sqrt(dx * dx + dy * dy + dz * dz);
        if (d < best) {
            best = d;
            s = sig;
        }
    }
    for (it = 0; it < 5; ++it) {
        double p[3], d1[3], d2[3], diff[3], g, h;
        path_derivative(cl, s, 0, p);
        path_derivative(cl, s, 1, d1);
        path_derivative(cl, s, 2, d2);
        for (i = 0; i < 3; ++i) {
            diff[i] = p[i] - point[i];
        }
        g = diff[0] * d1[0] + diff[1] * d1[1] + diff[2] * d1[2];
        h = (d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]) +
            (diff[0] * d2[0] + diff[1] * d2[1] + diff[2] * d2[2]);
        if (h <= 0) {
            break;
        }
        s = pymin(pymax(s - g / h, 0.0), end);
    }
    return s;
}

/* ---------------------------------------------------------------- frenet ----------- */

static double wrap_angle(double a)
{
    double w = fmod(a + PI, 2.0 * PI);
    if (w <= 0.0) {
        w += 2.0 * PI;
    }
    return w - PI;
}

static Errors frenet_errors(double px, double py, double pz, double theta, double psi,
                            const PathPoint *t)
{
    Errors e;
    double dx = px - t->position[0];
    double dy = py - t->position[1];
    double dz = pz - t->position[2];
    double ct = t->cos_theta_F, st = t->sin_theta_F;
    double cp = t->cos_psi_F, sp = t->sin_psi_F;
    e.x_e = cp * ct * dx + sp * ct * dy - st * dz;
    e.y_e = -sp * dx + cp * dy;
    e.z_e = cp * st * dx + sp * st * dy + ct * dz;
    e.theta_e = theta - t->theta_F;
    e.psi_e = ct * wrap_angle(psi - t->psi_F);
    return e;
}

/* ---------------------------------------------------------------- vehicle ---------- */

static void nominal_from_vehicle(Nominal *m, const ModelValues *v, double u_rd)
{
    const double *r = v->r;
    m->X_u = 0.0;
    m->X_uu = r[R_vehicle_X_uu];
    m->Y_v = r[R_vehicle_Y_uv] * u_rd;
    m->Y_vv = r[R_vehicle_Y_vv];
    m->Z_w = r[R_vehicle_Z_uw] * u_rd;
    m->Z_ww = r[R_vehicle_Z_ww];
    m->M_q = r[R_vehicle_M_uq] * u_rd;
    m->M_qq = r[R_vehicle_M_qq];
    m->N_r = r[R_vehicle_N_ur] * u_rd;
    m->N_rr = r[R_vehicle_N_rr];
    m->surge_mass = r[R_vehicle_mass] - r[R_vehicle_X_udot];
    m->sway_mass = r[R_vehicle_mass] - r[R_vehicle_Y_vdot];
    m->heave_mass = r[R_vehicle_mass] - r[R_vehicle_Z_wdot];
    m->pitch_inertia = r[R_vehicle_I_yy] - r[R_vehicle_M_qdot];
    m->yaw_inertia = r[R_vehicle_I_zz] - r[R_vehicle_N_rdot];
    m->z_g_weight = r[R_vehicle_z_g] * r[R_vehicle_weight];
    m->M_uuds = r[R_vehicle_M_uuds];
    m->N_uudr = r[R_vehicle_N_uudr];
}

static double F_X(const Nominal *m) { return 1.0 / m->surge_mass; }
static double F_M(const Nominal *m) { return 1.0 / m->pitch_inertia; }
static double F_N(const Nominal *m) { return 1.0 / m->yaw_inertia; }
static double F_u(const Nominal *m, double u) { return (m->X_u + m->X_uu * fabs(u)) / m->surge_mass; }
static double F_v(const Nominal *m, double v) { return (m->Y_v + m->Y_vv * fabs(v)) / m->sway_mass; }
static double F_w(const Nominal *m, double w) { return (m->Z_w + m->Z_ww * fabs(w)) / m->heave_mass; }
static double F_q(const Nominal *m, double q) { return (m->M_q + m->M_qq * fabs(q)) / m->pitch_inertia; }
static double F_r(const Nominal *m, double r) { return (m->N_r + m->N_rr * fabs(r)) / m->yaw_inertia; }
static double restoring_moment(const Nominal *m, double theta) { return -m->z_g_weight * sin(theta); }

static double fin_gain_pitch(const Nominal *m, double u)
{
    double s = pymax(fabs(u), MIN_FIN_SPEED);
    return m->M_uuds * s * s;
}

static double fin_gain_yaw(const Nominal *m, double u)
{
    double s = pymax(fabs(u), MIN_FIN_SPEED);
    return m->N_uudr * s * s;
}

static double fin_gain_rate_factor(double u) { return fabs(u) > MIN_FIN_SPEED ? 2.0 * u : 0.0; }

static double trim_thrust(const Nominal *m, double u) { return -(m->X_u + m->X_uu * fabs(u)) * u; }

static void nominal_accelerations(const Nominal *m, double u, double v, double w, double q,
                                  double r, double theta, double X_tau, double delta_s,
                                  double delta_r, double out[5])
{
    double FM = F_M(m), FN = F_N(m);
    out[0] = F_u(m, u) * u + F_X(m) * X_tau;
    out[1] = F_v(m, v) * v;
    out[2] = F_w(m, w) * w;
    out[3] = F_q(m, q) * q + FM * restoring_moment(m, theta) + FM * fin_gain_pitch(m, u) * delta_s;
    out[4] = F_r(m, r) * r + FN * fin_gain_yaw(m, u) * delta_r;
}

static void coupled_accelerations(const CL *cl, const ModelValues *vals, double u, double v,
                                  double w, double q, double r, double theta, double X_tau,
                                  double delta_s, double delta_r, double out[5])
{
    const Scaled *c = &cl->c;
    const double *p = vals->r;
    double m = p[R_vehicle_mass], zg = p[R_vehicle_z_g];
    double W = p[R_vehicle_weight], B = p[R_vehicle_buoyancy];
    double st = sin(theta), ct = cos(theta);
    double uu = u * u;
    double f[5];
    int i;
    f[0] = (c->X_uu * u * fabs(u) + p[R_vehicle_X_wq] * w * q + p[R_vehicle_X_qq] * q * q
            + p[R_vehicle_X_vr] * v * r + p[R_vehicle_X_rr] * r * r - (W - B) * st + X_tau
            + m * (v * r - w * q));
    f[1] = (c->Y_vv * v * fabs(v) + c->Y_rr * r * fabs(r) + c->Y_uv * u * v + c->Y_ur * u * r
            + c->Y_uudr * uu * delta_r - m * (u * r + zg * q * r));
    f[2] = (c->Z_ww * w * fabs(w) + c->Z_qq * q * fabs(q) + c->Z_uw * u * w + c->Z_uq * u * q
            + c->Z_uuds * uu * delta_s + (W - B) * ct + m * (u * q + zg * q * q));
    f[3] = (c->M_ww * w * fabs(w) + c->M_qq * q * fabs(q) + c->M_uw * u * w + c->M_uq * u * q
            + c->M_uuds * uu * delta_s - zg * W * st + m * zg * (v * r - w * q));
    f[4] = (c->N_vv * v * fabs(v) + c->N_rr * r * fabs(r) + c->N_uv * u * v + c->N_ur * u * r
            + c->N_uudr * uu * delta_r);
    for (i = 0; i < 5; ++i) {
        const double *iv = cl->inv[i];
        out[i] = iv[0] * f[0] + iv[1] * f[1] + iv[2] * f[2] + iv[3] * f[3] + iv[4] * f[4];
    }
}

/* Inverse of the 5 x 5 mass matrix by Gauss-Jordan elimination with partial pivoting;
 * returns -1 if singular. */
static int invert5(double a[5][5], double inv[5][5])
{
    int i, j, k;
    for (i = 0; i < 5; ++i) {
        for (j = 0; j < 5; ++j) {
            inv[i][j] = i == j ? 1.0 : 0.0;
        }
    }
    for (k = 0; k < 5; ++k) {
        int piv = k;
        double best = fabs(a[k][k]), d;
        for (i = k + 1; i < 5; ++i) {
            if (fabs(a[i][k]) > best) {
                best = fabs(a[i][k]);
                piv = i;
            }
        }
        if (!(best > 0.0)) {
            return -1;
        }
        if (piv != k) {
            for (j = 0; j < 5; ++j) {
                double t = a[k][j]; a[k][j] = a[piv][j]; a[piv][j] = t;
                t = inv[k][j]; inv[k][j] = inv[piv][j]; inv[piv][j] = t;
            }
        }
        d = a[k][k];
        for (j = 0; j < 5; ++j) {
            a[k][j] /= d;
            inv[k][j] /= d;
        }
        for (i = 0; i < 5; ++i) {
            double f;
            if (i == k) {
                continue;
            }
            f = a[i][k];
            for (j = 0; j < 5; ++j) {
                a[i][j] -= f * a[k][j];
                inv[i][j] -= f * inv[k][j];
            }
        }
    }
    return 0;
}

static void kinematics(double theta, double psi, double u, double v, double w, double q,
                       double r, const double wave[3], double out[5])
{
    double ct = cos(theta), st = sin(theta);
    double cp = cos(psi), sp = sin(psi);
    out[0] = cp * ct * u - sp * v + cp * st * w + wave[0];
    out[1] = sp * ct * u + cp * v + sp * st * w + wave[1];
    out[2] = -st * u + ct * w + wave[2];
    out[3] = q;
    out[4] = r / ct;
}

static double propeller_speed(const ModelValues *v, double X_tau)
{
    const double *p = v->r;
    double denom;
    if (X_tau <= 0.0) {
        return 0.0;
    }
    denom = p[R_vehicle_thrust_coefficient] * p[R_vehicle_water_density]
            * pow(p[R_vehicle_prop_diameter], 4.0);
    return 60.0 * sqrt(X_tau / denom);
}

/* ---------------------------------------------------------------- waves ------------ */

static void wave_velocity(const CL *cl, double t, double xi, double eta, double zeta,
                          double out[3])
{
    int n = cl->n_waves, i;
    double z;
    if (n == 0) {
        out[0] = out[1] = out[2] = 0.0;
        return;
    }
    z = zeta < 0.0 ? 0.0 : (zeta > cl->depth ? cl->depth : zeta);
    if (n == 1) {
        double aw = cl->w_aw[0], k = cl->w_k[0], kc = cl->w_kc[0], ks = cl->w_ks[0];
        double w = cl->w_w[0], phi = cl->w_phi[0];
        double chi = kc * xi + ks * eta - w * t + phi;
        double e1 = exp(-k * z), ah, av, uh;
        if (cl->deep) {
            ah = av = aw * e1;
        } else {
            double h = cl->depth;
            double e2 = exp(-k * (2.0 * h - z));
            double den = 1.0 - exp(-2.0 * k * h);
            ah = aw * (e1 + e2) / den;
            av = aw * (e1 - e2) / den;
        }
        uh = ah * cos(chi);
        out[0] = uh * cl->cb;
        out[1] = uh * cl->sb;
        out[2] = -av * sin(chi);
        return;
    }
    {
        /* Several components: the phases and exponents of a block of components first,
         * then their exp, sin and cos in one vectorisable pass each (array_math.h), then
         * the sums, in four interleaved partial sums added in a fixed order (the Python
         * reference sums by a BLAS dot product; the two agree to round-off). */
        double uh[4] = {0.0, 0.0, 0.0, 0.0}, ww[4] = {0.0, 0.0, 0.0, 0.0};
        double chi[WAVE_BLOCK], e1[WAVE_BLOCK], e2[WAVE_BLOCK], sn[WAVE_BLOCK], cs[WAVE_BLOCK];
        int start, m;
        for (start = 0; start < n; start += WAVE_BLOCK) {
            const double *kc = cl->w_kc + start, *ks = cl->w_ks + start;
            const double *om = cl->w_w + start, *phi = cl->w_phi + start;
            const double *k = cl->w_k + start;
            m = n - start < WAVE_BLOCK ? n - start : WAVE_BLOCK;
            for (i = 0; i < m; ++i) {
                chi[i] = kc[i] * xi + ks[i] * eta + (-om[i]) * t + phi[i];
                e1[i] = -k[i] * z;
            }
            array_exp(m, e1, e1);
            array_sincos(m, chi, sn, cs);
            if (cl->deep) {
                const double *aw = cl->w_aw + start;
                for (i = 0; i < m; ++i) {
                    double b = aw[i] * e1[i];
                    uh[i & 3] += b * cs[i];
                    ww[i & 3] += b * sn[i];
                }
            } else {
                const double *awd = cl->w_awd + start, *off = cl->w_off + start;
                for (i = 0; i < m; ++i) {
                    e2[i] = k[i] * z + off[i];
                }
                array_exp(m, e2, e2);
                for (i = 0; i < m; ++i) {
                    uh[i & 3] += (awd[i] * (e1[i] + e2[i])) * cs[i];
                    ww[i & 3] += (awd[i] * (e1[i] - e2[i])) * sn[i];
                }
            }
        }
        {
            double u_h = (uh[0] + uh[1]) + (uh[2] + uh[3]);
            out[0] = u_h * cl->cb;
            out[1] = u_h * cl->sb;
            out[2] = -((ww[0] + ww[1]) + (ww[2] + ww[3]));
        }
    }
}

/* ---------------------------------------------------------------- ADSMC ------------ */

static double switching_gain(double s, double k2, double k3) { return k2 * (1.0 - exp(-k3 * fabs(s))); }

#define G(name) (v->r[R_gains_##name])

static LoopOutput surge_law(const ModelValues *v, const Nominal *model, double u_r,
                            double u_dot, double X_tau, double d_hat_u, double u_rd)
{
    LoopOutput o;
    double c1 = G(c1), k4 = G(k4), k5 = G(k5);
    double FX = F_X(model);
    double ut = u_r - u_rd;
    double s1 = c1 * ut + u_dot;
    double Fu_u = F_u(model, u_r) * u_r;
    double dFu_u = (model->X_u + 2.0 * model->X_uu * fabs(u_r)) * FX * u_dot;
    double eps2 = switching_gain(s1, G(k2), G(k3));
    double rate = (-c1 * (Fu_u + FX * X_tau + d_hat_u) - dFu_u - ut - k5 * s1 - eps2 * sgn(s1)) / FX;
    double d_u = u_dot - Fu_u - FX * X_tau;
    double dd = d_u - d_hat_u;
    o.V = 0.5 * ut * ut + dd * dd / (2.0 * k4) + 0.5 * s1 * s1;
    o.actuator_rate = rate;
    o.estimate_rate = k4 * c1 * s1;
    o.s = s1;
    o.disturbance = d_u;
    return o;
}

static LoopOutput pitch_law(const ModelValues *v, const Nominal *model, double theta,
                            double theta_e, double theta_ed, double q, double q_dot,
                            double q_F, double delta_s, double d_hat_q, double u_r,
                            double u_dot)
{
    LoopOutput o;
    double c2 = G(c2), k6 = G(k6), k7 = G(k7), k8 = G(k8);
    double FM = F_M(model);
    double tt = theta_e - theta_ed;
    double tt_dot = q - q_F;
    double q_d_dot = -k6 * tt_dot;
    double q_d_ddot = -k6 * q_dot;
    double qt = q - (q_F - k6 * tt);
    double qt_dot = q_dot - q_d_dot;
    double s2 = c2 * qt + qt_dot + tt;
    double M_HS = restoring_moment(model, theta);
    double M_HS_dot = -model->z_g_weight * cos(theta) * q;
    double kd = fin_gain_pitch(model, u_r);
    double kd_dot = model->M_uuds * fin_gain_rate_factor(u_r) * u_dot;
    double Fq_q = F_q(model, q) * q;
    double dFq_q = (model->M_q + 2.0 * model->M_qq * fabs(q)) * FM * q_dot;
    double eps3 = switching_gain(s2, G(k2), G(k3));
    double model_acc = Fq_q + FM * M_HS + FM * kd * delta_s;
    double rate = (-c2 * (model_acc + d_hat_q - q_d_dot) - dFq_q - FM * M_HS_dot
                   - FM * kd_dot * delta_s + q_d_ddot - tt_dot - qt - k8 * s2
                   - eps3 * sgn(s2)) / (FM * kd);
    double d_q = q_dot - model_acc;
    double dd = d_q - d_hat_q;
    o.V = 0.5 * tt * tt + 0.5 * qt * qt + dd * dd / (2.0 * k7) + 0.5 * s2 * s2;
    o.actuator_rate = rate;
    o.estimate_rate = k7 * c2 * s2;
    o.s = s2;
    o.disturbance = d_q;
    return o;
}

static LoopOutput yaw_law(const ModelValues *v, const Nominal *model, double theta, double q,
                          double psi_e, double psi_ed, double r, double r_dot, double q_dot,
                          const PathPoint *target, double q_F, double r_F, double delta_r,
                          double d_hat_r, double u_r, double u_dot)
{
    LoopOutput o;
    double c3 = G(c3), k9 = G(k9), k10 = G(k10), k11 = G(k11);
    double FN = F_N(model);
    double a = q_F * (target->sin_theta_F / target->cos_theta_F); /* q_F tan theta_F */
    double b = target->cos_theta_F;
    double ct = cos(theta), st = sin(theta);
    double pt = psi_e - psi_ed;
    double psi_e_dot = -a * psi_e + b * r / ct - r_F;
    double psi_e_ddot = -a * psi_e_dot + b * (r_dot * ct + r * st * q) / (ct * ct);
    double g = a * psi_e + r_F - k9 * pt;
    double g_dot = (a - k9) * psi_e_dot;
    double g_ddot = (a - k9) * psi_e_ddot;
    double r_d = g * ct / b;
    double r_d_dot = (g_dot * ct - g * st * q) / b;
    double r_d_ddot = (g_ddot * ct - 2.0 * g_dot * st * q - g * ct * q * q - g * st * q_dot) / b;
    double k_r = pt * b / ct;
    double k_r_dot = b * (psi_e_dot * ct + pt * st * q) / (ct * ct);
    double rt = r - r_d;
    double rt_dot = r_dot - r_d_dot;
    double s3 = c3 * rt + rt_dot + k_r;
    double kd = fin_gain_yaw(model, u_r);
    double kd_dot = model->N_uudr * fin_gain_rate_factor(u_r) * u_dot;
    double Fr_r = F_r(model, r) * r;
    double dFr_r = (model->N_r + 2.0 * model->N_rr * fabs(r)) * FN * r_dot;
    double eps4 = switching_gain(s3, G(k2), G(k3));
    double model_acc = Fr_r + FN * kd * delta_r;
    double rate = (-c3 * (model_acc + d_hat_r - r_d_dot) - dFr_r - FN * kd_dot * delta_r
                   + r_d_ddot - k_r_dot - rt - k11 * s3 - eps4 * sgn(s3)) / (FN * kd);
    double d_r = r_dot - model_acc;
    double dd = d_r - d_hat_r;
    o.V = 0.5 * pt * pt + 0.5 * rt * rt + dd * dd / (2.0 * k10) + 0.5 * s3 * s3;
    o.actuator_rate = rate;
    o.estimate_rate = k10 * c3 * s3;
    o.s = s3;
    o.disturbance = d_r;
    return o;
}

static double saturated_rate(double value, double rate, double low, double high)
{
    if ((value >= high && rate > 0.0) || (value <= low && rate < 0.0)) {
        return 0.0;
    }
    return rate;
}

/* ---------------------------------------------------------------- derivative ------- */

/* The plant half of the derivative: the REMUS 100 kinematics and accelerations (15)-(18)
 * (coupled or nominal) in the waves, for the pose and velocities x[0..9] and the
 * actuator states X_tau, delta_s, delta_r in x[12..14]. */
static void plant_rates(const CL *cl, const ModelValues *v, double t, const double *x,
                        double wave[3], double eta_dot[5], double acc[5])
{
    double xi = x[0], eta = x[1], zeta = x[2], theta = x[3], psi = x[4];
    double u = x[5], vv = x[6], w = x[7], q = x[8], r = x[9];
    double X_tau = x[12], delta_s = x[13], delta_r = x[14];
    wave_velocity(cl, t, xi, eta, zeta, wave);
    kinematics(theta, psi, u, vv, w, q, r, wave, eta_dot);
    if (cl->coupled) {
        coupled_accelerations(cl, v, u, vv, w, q, r, theta, X_tau, delta_s, delta_r, acc);
    } else {
        nominal_accelerations(&cl->plant_nom, u, vv, w, q, r, theta, X_tau, delta_s, delta_r,
                              acc);
    }
}

/* What the controller half computes besides its rates (the recorded signals). */
typedef struct {
    PathPoint target;
    Errors e;
    double u_F, d_hat_x;
    LoopOutput surge, pitch, yaw;
} ControlSignals;

/* The controller half of the derivative: virtual target (26)-(30) and the ADSMC laws
 * (44)-(55) on the measured pose and velocities x[0..9] and the measured accelerations
 * acc[0] = u_dot, acc[3] = q_dot, acc[4] = r_dot (acc[1], acc[2] are not used), for the
 * controller's states x[10..17] (sigma, d_xp, X_tau, delta_s, delta_r, d_hat_u, d_hat_q,
 * d_hat_r). Writes their 8 rates to dc (if not NULL) and the signals to sg. */
static void control_rates(const CL *cl, const ModelValues *v, const double *x,
                          const double acc[5], double theta_ed, double psi_ed, double *dc,
                          ControlSignals *sg)
{
    const Nominal *model = &cl->model;
    double u_rd = v->r[R_run_u_rd], k_xp = G(k_xp);
    double xi = x[0], eta = x[1], zeta = x[2], theta = x[3], psi = x[4];
    double u = x[5], q = x[8], r = x[9];
    double sigma = x[10], d_xp = x[11], X_tau = x[12], delta_s = x[13], delta_r = x[14];
    double d_hat_u = x[15], d_hat_q = x[16], d_hat_r = x[17];
    PathPoint target = path_point(cl, sigma);
    Errors e = frenet_errors(xi, eta, zeta, theta, psi, &target);
    double along = u * cos(e.psi_e) * cos(e.theta_e);
    double d_hat_x = d_xp + k_xp * e.x_e;
    double eps1 = switching_gain(e.x_e, G(k2), G(k3));
    double u_F = along + G(k1) * e.x_e + d_hat_x + eps1 * sgn(e.x_e);
    int at_end = sigma >= cl->n_seg;
    double sigma_dot, d_xp_dot, q_F, r_F;
    double lim, xlim, X_rate, ds_rate, dr_rate;
    LoopOutput surge, pitch, yaw;
    u_F = pymax(u_F, 0.0);
    if (at_end) {
        u_F = 0.0;
    }
    sigma_dot = u_F / target.speed;
    d_xp_dot = -k_xp * d_xp - k_xp * (along - u_F + k_xp * e.x_e);
    q_F = target.dtheta_dsigma * sigma_dot;
    r_F = target.cos_theta_F * target.dpsi_dsigma * sigma_dot;

    surge = surge_law(v, model, u, acc[0], X_tau, d_hat_u, u_rd);
    pitch = pitch_law(v, model, theta, e.theta_e, theta_ed, q, acc[3], q_F, delta_s, d_hat_q,
                      u, acc[0]);
    yaw = yaw_law(v, model, theta, q, e.psi_e, psi_ed, r, acc[4], acc[3], &target, q_F,
                  r_F, delta_r, d_hat_r, u, acc[0]);
    lim = cl->fin_limit;
    xlim = cl->thrust_limit;
    X_rate = saturated_rate(X_tau, surge.actuator_rate, 0.0, xlim);
    ds_rate = saturated_rate(delta_s, pitch.actuator_rate, -lim, lim);
    dr_rate = saturated_rate(delta_r, yaw.actuator_rate, -lim, lim);
    sg->target = target;
    sg->e = e;
    sg->u_F = u_F;
    sg->d_hat_x = d_hat_x;
    sg->surge = surge;
    sg->pitch = pitch;
    sg->yaw = yaw;
    if (dc != NULL) {
        dc[0] = at_end ? 0.0 : sigma_dot;
        dc[1] = d_xp_dot;
        dc[2] = X_rate;
        dc[3] = ds_rate;
        dc[4] = dr_rate;
        dc[5] = X_rate == surge.actuator_rate ? surge.estimate_rate : 0.0;
        dc[6] = ds_rate == pitch.actuator_rate ? pitch.estimate_rate : 0.0;
        dc[7] = dr_rate == yaw.actuator_rate ? yaw.estimate_rate : 0.0;
    }
}

#if !defined(MODEL_PART)
/* ClosedLoop.derivative = the plant half then the controller half on the plant's own
 * accelerations (the monolithic loop: the laws see the accelerations of the current
 * RK4 stage); with `rec` non-NULL the signals are written to the outputs. */
static void derivative(const CL *cl, ModelValues *v, double t, const double *x,
                       double theta_ed, double psi_ed, double *dx, int rec)
{
    double wave[3], eta_dot[5], acc[5];
    ControlSignals sg;
    plant_rates(cl, v, t, x, wave, eta_dot, acc);
    control_rates(cl, v, x, acc, theta_ed, psi_ed, dx != NULL ? dx + 10 : NULL, &sg);
    if (rec) {
        double *o = v->r;
        o[R_xi] = x[0]; o[R_eta] = x[1]; o[R_zeta] = x[2]; o[R_theta] = x[3]; o[R_psi] = x[4];
        o[R_u_r] = x[5]; o[R_v_r] = x[6]; o[R_w_r] = x[7]; o[R_q] = x[8]; o[R_r] = x[9];
        o[R_x_e] = sg.e.x_e; o[R_y_e] = sg.e.y_e; o[R_z_e] = sg.e.z_e;
        o[R_theta_e] = sg.e.theta_e; o[R_psi_e] = sg.e.psi_e;
        o[R_theta_ed] = theta_ed; o[R_psi_ed] = psi_ed;
        o[R_u_F] = sg.u_F; o[R_sigma] = x[10];
        o[R_xi_P] = sg.target.position[0]; o[R_eta_P] = sg.target.position[1];
        o[R_zeta_P] = sg.target.position[2];
        o[R_theta_F] = sg.target.theta_F; o[R_psi_F] = sg.target.psi_F;
        o[R_X_tau] = x[12]; o[R_n_p] = propeller_speed(v, x[12]);
        o[R_delta_s] = x[13]; o[R_delta_r] = x[14];
        o[R_d_hat_x] = sg.d_hat_x; o[R_d_hat_u] = x[15]; o[R_d_hat_q] = x[16];
        o[R_d_hat_r] = x[17];
        o[R_s1] = sg.surge.s; o[R_s2] = sg.pitch.s; o[R_s3] = sg.yaw.s;
        o[R_V_surge] = sg.surge.V; o[R_V_pitch] = sg.pitch.V; o[R_V_yaw] = sg.yaw.V;
        o[R_u_w] = wave[0]; o[R_v_w] = wave[1]; o[R_w_w] = wave[2];
    }
    if (dx != NULL) {
        int i;
        for (i = 0; i < 5; ++i) {
            dx[i] = eta_dot[i];
            dx[5 + i] = acc[i];
        }
    }
}

static void rk4_step(const CL *cl, ModelValues *v, double t, double *x, double dt,
                     double theta_ed, double psi_ed)
{
    double k1[N_STATE], k2[N_STATE], k3[N_STATE], k4[N_STATE], y[N_STATE];
    double lim = cl->fin_limit;
    int i;
    derivative(cl, v, t, x, theta_ed, psi_ed, k1, 0);
    for (i = 0; i < N_STATE; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
    derivative(cl, v, t + 0.5 * dt, y, theta_ed, psi_ed, k2, 0);
    for (i = 0; i < N_STATE; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
    derivative(cl, v, t + 0.5 * dt, y, theta_ed, psi_ed, k3, 0);
    for (i = 0; i < N_STATE; ++i) y[i] = x[i] + dt * k3[i];
    derivative(cl, v, t + dt, y, theta_ed, psi_ed, k4, 0);
    for (i = 0; i < N_STATE; ++i) {
        x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    x[I_XTAU] = pymin(pymax(x[I_XTAU], 0.0), cl->thrust_limit);
    x[I_DS] = pymin(pymax(x[I_DS], -lim), lim);
    x[I_DR] = pymin(pymax(x[I_DR], -lim), lim);
    x[I_SIGMA] = pymin(x[I_SIGMA], (double)cl->n_seg);
}

#endif /* !MODEL_PART */

/* ---------------------------------------------------------------- guidance --------- */

/*
 * The MPC (43) in two channels. A_k couples z_e only to theta_e and y_e only to psi_e, and
 * Q, R are diagonal, so E of (43) has no theta/psi cross terms and the QP splits exactly
 * into two Nc-variable box QPs (the Python guidance solves the whole QP; the minimiser
 * is the same). A channel is the 2-state system read off (34)
 *
 *     s_{k+1} = [[1, g], [0, c]] s_k + [0, d]^T u_k,   s = [position error, angle error],
 *
 * with c = 1 - T/T_i, d = T/T_i constant and g = -T u_rd k_z (vertical) or T u_rd k_y
 * (lateral) the only entry that changes with the state. Powers of A give
 *
 *     A^m B   = [g sigma_m, c^m d],        sigma_m = d (1 + c + ... + c^{m-1}),
 *     A^i s_0 = [pos + g C_i ang, c^i ang], C_i     = 1 + c + ... + c^{i-1},
 *
 * so every Theta entry of (35) is g times a constant (position row) or a constant (angle
 * row). With S_ij, A_ij those constants (S_ij = sigma_{i-1-j}, A_ij = c^{i-1-j} d for
 * j < min(i, Nc), zero otherwise; with hold_last_move the last column holds the running
 * sums over m = 0..i-Nc), the channel's E and F are
 *
 *     E = q_pos g^2 Mpp + q_ang Maa + r I,          Mpp = S^T S,  Maa = A^T A,
 *     F = q_pos g (pos Gp + g ang Gpa) + q_ang ang Ga,
 *                      Gp = S^T 1,  Gpa = S^T C,  Ga = A^T [c^i]_i,
 *
 * O(Nc^2) per step once channel_init has stored the constants.
 */
static void channel_init(Channel *ch, double c, double d, int Np, int Nc, int hold)
{
    double sigma[MAX_NP], alpha[MAX_NP], sum_s[MAX_NP], sum_a[MAX_NP];
    double Sij[MAX_NC], Aij[MAX_NC];
    double s_m = 0.0, a_m = d, acc_s = 0.0, acc_a = 0.0, C_i = 0.0, c_i = 1.0;
    int m, i, j, k;
    memset(ch, 0, sizeof *ch);
    ch->Nc = Nc;
    for (m = 0; m < Np; ++m) {
        sigma[m] = s_m;
        alpha[m] = a_m;
        s_m += a_m;
        a_m *= c;
    }
    for (m = 0; m < Np; ++m) {
        acc_s += sigma[m];
        acc_a += alpha[m];
        sum_s[m] = acc_s;
        sum_a[m] = acc_a;
    }
    for (i = 1; i <= Np; ++i) {
        C_i += c_i;
        c_i *= c;
        for (j = 0; j < Nc; ++j) {
            if (j < i) {
                Sij[j] = sigma[i - 1 - j];
                Aij[j] = alpha[i - 1 - j];
            } else {
                Sij[j] = Aij[j] = 0.0;
            }
        }
        if (hold && i > Nc) {
            Sij[Nc - 1] = sum_s[i - Nc];
            Aij[Nc - 1] = sum_a[i - Nc];
        }
        for (j = 0; j < Nc; ++j) {
            ch->Gp[j] += Sij[j];
            ch->Gpa[j] += Sij[j] * C_i;
            ch->Ga[j] += Aij[j] * c_i;
            for (k = 0; k < Nc; ++k) {
                ch->Mpp[j][k] += Sij[j] * Sij[k];
                ch->Maa[j][k] += Aij[j] * Aij[k];
            }
        }
    }
}

/* The channel's E, F and bounds at this step (|u| <= limit on every move, the first
 * also within [first_lo, first_hi]: the stability condition (40)), solved by boxqp_solve;
 * returns the BOXQP status. */
static int channel_solve(const Channel *ch, double pos, double ang, double g, double q_pos,
                         double q_ang, double r, double limit, double first_lo,
                         double first_hi, double *u, int *iterations)
{
    double E[MAX_NC * MAX_NC], F[MAX_NC], lo[MAX_NC], hi[MAX_NC];
    int Nc = ch->Nc, j, k;
    double wpp = q_pos * g * g;
    double fp = q_pos * g * pos;
    double fpa = wpp * ang;
    double fa = q_ang * ang;
    for (j = 0; j < Nc; ++j) {
        for (k = 0; k < Nc; ++k) {
            E[j * Nc + k] = wpp * ch->Mpp[j][k] + q_ang * ch->Maa[j][k];
        }
        E[j * Nc + j] += r;
        F[j] = fp * ch->Gp[j] + fpa * ch->Gpa[j] + fa * ch->Ga[j];
        lo[j] = -limit;
        hi[j] = limit;
    }
    if (first_lo > lo[0]) {
        lo[0] = first_lo;
    }
    if (first_hi < hi[0]) {
        hi[0] = first_hi;
    }
    return boxqp_solve(Nc, E, F, lo, hi, NULL, 0, 1e-9, u, iterations, NULL);
}

static double coupling_ky(double theta_e, double psi_e)
{
    double k_y = cos(theta_e);
    if (fabs(psi_e) > PI / 12) {
        k_y *= sin(psi_e) / psi_e;
    }
    return k_y;
}

static double coupling_kz(double theta_e)
{
    return fabs(theta_e) <= PI / 12 ? 1.0 : sin(theta_e) / theta_e;
}

/* Seconds on a monotonic wall clock, for the time of one guidance step (qp_time), as
 * the Python reference measures it (time.perf_counter). CLOCK_MONOTONIC is read without
 * a system call on Linux (the vDSO) and to the nanosecond; a thread's CPU clock is a
 * system call, which cost 5 % of a whole run. clock() where POSIX clocks are missing. */
static double step_clock(void)
{
#if defined(CLOCK_MONOTONIC)
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) == 0) {
        return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
    }
#endif
    return (double)clock() / (double)CLOCKS_PER_SEC;
}

/* MPCGuidance.command / LOSGuidance.command on the errors at x. */
static Command guidance_step(CL *cl, const ModelValues *v, void *log)
{
    Command cmd;
    const double *p = v->r;
    PathPoint target = path_point(cl, cl->x[I_SIGMA]);
    Errors e = frenet_errors(cl->x[0], cl->x[1], cl->x[2], cl->x[3], cl->x[4], &target);
    double y_e = e.y_e, z_e = e.z_e, theta_e = e.theta_e, psi_e = e.psi_e;
    double c0 = step_clock();
    memset(&cmd, 0, sizeof cmd);
    if (cl->law == 1) {
        double L = p[R_guidance_los_lookahead];
        double psi_ed = -atan(y_e / L);
        double theta_ed = atan(z_e / L);
        double psi_max = p[R_guidance_los_psi_ed_max];
        double theta_max = p[R_guidance_los_theta_ed_max];
        psi_ed = pymin(pymax(psi_ed, -psi_max), psi_max);
        theta_ed = pymin(pymax(theta_ed, -theta_max), theta_max);
        cmd.theta_ed = theta_ed;
        cmd.psi_ed = psi_ed;
    } else {
        int ok = 0, iv = 0, il = 0;
        double xv[MAX_NC], xl[MAX_NC];
        if (isfinite(y_e) && isfinite(z_e) && isfinite(theta_e) && isfinite(psi_e)) {
            double k_y = coupling_ky(theta_e, psi_e), k_z = coupling_kz(theta_e);
            double DL = p[R_guidance_mpc_Delta_L];
            double q11 = fabs(y_e) >= DL ? p[R_guidance_mpc_Q_max] : p[R_guidance_mpc_Q_min];
            double q22 = fabs(z_e) >= DL ? p[R_guidance_mpc_Q_max] : p[R_guidance_mpc_Q_min];
            double t_lo = -INFINITY, t_hi = INFINITY, p_lo = -INFINITY, p_hi = INFINITY;
            int sv, sl, j;
            if (v->b[B_guidance_mpc_stability_constraints]) {
                if (z_e > 0.0) {
                    t_lo = 0.0;
                } else if (z_e < 0.0) {
                    t_hi = 0.0;
                }
                if (y_e > 0.0) {
                    p_hi = 0.0;
                } else if (y_e < 0.0) {
                    p_lo = 0.0;
                }
            }
            sv = channel_solve(&cl->vert, z_e, theta_e, -cl->Tu * k_z, q22,
                               p[R_guidance_mpc_Q33], p[R_guidance_mpc_R11],
                               p[R_guidance_mpc_theta_ed_max], t_lo, t_hi, xv, &iv);
            sl = channel_solve(&cl->lat, y_e, psi_e, cl->Tu * k_y, q11,
                               p[R_guidance_mpc_Q44], p[R_guidance_mpc_R22],
                               p[R_guidance_mpc_psi_ed_max], p_lo, p_hi, xl, &il);
            cmd.iterations = iv + il;
            ok = sv == BOXQP_OK && sl == BOXQP_OK;
            for (j = 0; ok && j < cl->vert.Nc; ++j) {
                ok = isfinite(xv[j]) && isfinite(xl[j]);
            }
            if (!ok) {
                model_log_debug(log, "MPC step failed (QP status %d/%d); holding the previous "
                                "command", sv, sl);
            }
        }
        if (ok) {
            cmd.theta_ed = xv[0];
            cmd.psi_ed = xl[0];
            cl->held_theta = cmd.theta_ed;
            cl->held_psi = cmd.psi_ed;
        } else {
            cl->failures += 1;
            cmd.failed = 1;
            cmd.theta_ed = cl->held_theta;
            cmd.psi_ed = cl->held_psi;
        }
    }
    cmd.k_theta = -sgn(z_e) * cmd.theta_ed;
    cmd.k_psi = sgn(y_e) * cmd.psi_ed;
    cmd.solve_time = step_clock() - c0;
    return cmd;
}

/* ---------------------------------------------------------------- record ----------- */

#if !defined(MODEL_PART)
/* The envelope check of the whole state vector. */
static int state_violation(const double *x, double *value)
{
    return envelope_state(x, N_STATE, value);
}

/* The row of the trajectory at t = k T; returns 1 if the run ends here (divergence: a
 * position error beyond DIVERGENCE_LIMIT, code in cl->diverged). */
static int record_row(CL *cl, ModelValues *v)
{
    double t = (double)cl->k * v->r[R_run_guidance_period];
    double *o = v->r;
    derivative(cl, v, t, cl->x, cl->cmd.theta_ed, cl->cmd.psi_ed, NULL, 1);
    o[R_k_theta] = cl->cmd.k_theta;
    o[R_k_psi] = cl->cmd.k_psi;
    o[R_qp_time] = cl->cmd.solve_time;
    o[R_qp_status] = cl->cmd.failed ? 1.0 : 0.0;
    o[R_qp_iterations] = (double)cl->cmd.iterations;
    v->i[I_qp_failures] = cl->failures;
    {
        double value = 0.0;
        int env = envelope_errors(o[R_x_e], o[R_y_e], o[R_z_e], &value);
        if (env != ENV_INSIDE) {
            cl->diverged = env;
            cl->diverged_value = value;
            cl->diverged_time = t;
            return 1;
        }
    }
    return 0;
}

#endif /* !MODEL_PART */

/* ---------------------------------------------------------------- validation ------- */

typedef struct {
    void *log;
    int bad;
} Check;

/* The shortest of %.15g, %.16g, %.17g that reads back as the same double. */
static void format_number(char *buf, size_t size, double value)
{
    int digits;
    for (digits = 15; digits <= 17; ++digits) {
        snprintf(buf, size, "%.*g", digits, value);
        if (!isfinite(value) || strtod(buf, NULL) == value) {
            return;
        }
    }
}

static void need(Check *c, int ok, const char *name, double value, const char *allowed)
{
    if (!ok) {
        char num[40];
        format_number(num, sizeof num, value);
        model_log_error(c->log, "parameter %s = %s is not allowed; expected %s", name, num,
                        allowed);
        c->bad = 1;
    }
}

#define P(nm) (v->r[R_##nm])

#ifndef MODEL_MIN_FIN_MOMENT
#error "model_vars.h must define the closed loop's relation constants (auvlab.fmu.closed_loop)"
#endif

static int validate(const ModelValues *v, void *log)
{
    Check c;
    int i, k, n;
    c.log = log;
    c.bad = 0;
    /* every parameter against its declared range: auvlab.settings.limits.fmu_ranges(),
     * from the settings schema, which also gives the min/max of modelDescription.xml */
    for (k = 0; k < MODEL_N_VARS; ++k) {
        const ModelVarInfo *vi = &MODEL_VARS[k];
        double x;
        if (!vi->has_range || vi->causality != MC_PARAMETER) {
            continue;
        }
        x = vi->type == MV_REAL ? v->r[vi->index] : (double)v->i[vi->index];
        if (!(x >= vi->min && x <= vi->max)) {
            char lo[40], hi[40], text[120];
            format_number(lo, sizeof lo, vi->min);
            format_number(hi, sizeof hi, vi->max);
            snprintf(text, sizeof text, "%s in [%s, %s]",
                     vi->type == MV_REAL ? "a number" : "an integer", lo, hi);
            need(&c, 0, vi->name, x, text);
        }
    }
    if (c.bad) {
        return -1;
    }
    /* relations between parameters */
    need(&c, P(vehicle_mass) - P(vehicle_X_udot) > 0 && P(vehicle_I_yy) - P(vehicle_M_qdot) > 0
         && P(vehicle_I_zz) - P(vehicle_N_rdot) > 0, "vehicle.X_udot", P(vehicle_X_udot),
         "added mass that keeps vehicle.mass - vehicle.X_udot, vehicle.I_yy - "
         "vehicle.M_qdot and vehicle.I_zz - vehicle.N_rdot positive");
    need(&c, fabs(P(vehicle_M_uuds)) >= MODEL_MIN_FIN_MOMENT, "vehicle.M_uuds",
         P(vehicle_M_uuds), "non-zero (|M_uuds| >= " MODEL_MIN_FIN_MOMENT_TEXT ")");
    need(&c, fabs(P(vehicle_N_uudr)) >= MODEL_MIN_FIN_MOMENT, "vehicle.N_uudr",
         P(vehicle_N_uudr), "non-zero (|N_uudr| >= " MODEL_MIN_FIN_MOMENT_TEXT ")");
    need(&c, v->i[I_guidance_mpc_Np] >= v->i[I_guidance_mpc_Nc], "guidance.mpc.Np",
         v->i[I_guidance_mpc_Np], "an integer in [guidance.mpc.Nc, 200]");
    need(&c, P(guidance_mpc_T1) > P(run_guidance_period), "guidance.mpc.T1",
         P(guidance_mpc_T1), "a time constant > run.guidance_period");
    need(&c, P(guidance_mpc_T2) > P(run_guidance_period), "guidance.mpc.T2",
         P(guidance_mpc_T2), "a time constant > run.guidance_period");
    need(&c, P(guidance_mpc_Q_min) <= P(guidance_mpc_Q_max), "guidance.mpc.Q_min",
         P(guidance_mpc_Q_min), "a number <= guidance.mpc.Q_max");
    need(&c, P(waves_water_depth) == 0.0 || P(waves_water_depth) >= MODEL_MIN_WATER_DEPTH,
         "waves.water_depth", P(waves_water_depth),
         "0 (deep water) or a depth >= " MODEL_MIN_WATER_DEPTH_TEXT " m");
    /* waypoints in use: each distinct from the one before */
    n = v->i[I_path_n];
    for (i = 1; !c.bad && i < n; ++i) {
        double px = v->r[R_path_xi + i], py = v->r[R_path_eta + i], pz = v->r[R_path_zeta + i];
        double dx = px - v->r[R_path_xi + i - 1], dy = py - v->r[R_path_eta + i - 1];
        double dz = pz - v->r[R_path_zeta + i - 1];
        need(&c, sqrt(dx * dx + dy * dy + dz * dz) >= MODEL_MIN_WAYPOINT_GAP,
             MODEL_VARS[VR_path_xi + i].name, px, "a waypoint distinct from the previous one");
    }
    return c.bad ? -1 : 0;
}

/* ---------------------------------------------------------------- API -------------- */

/* Everything ClosedLoop.__init__ and ClosedLoop.initial_state derive from the
 * parameters (shared by the closed loop and both parts): validation, spline, models,
 * inverse mass matrix, limits, waves, MPC factors and the initial state x(0) in cl->x.
 * Returns 0, or -1 (logged) if the parameters are refused. */
static int cl_setup(CL *cl, ModelValues *v, void *log)
{
    const double *p = v->r;
    double u_rd, s, mass[5][5], n_rev, pose[3];
    PathPoint target;
    Errors err;
    int i;
    memset(cl, 0, sizeof *cl);
    if (validate(v, log) != 0) {
        return -1;
    }
    u_rd = p[R_run_u_rd];
    spline_build(cl, &p[R_path_xi], &p[R_path_eta], &p[R_path_zeta], v->i[I_path_n]);
    nominal_from_vehicle(&cl->model, v, u_rd);
    cl->coupled = v->i[I_plant_model] == 0;
    s = p[R_plant_hydro_scale];
    cl->plant_nom = cl->model;
    if (s != 1.0) {
        Nominal *m = &cl->plant_nom;
        m->X_u *= s; m->X_uu *= s; m->Y_v *= s; m->Y_vv *= s; m->Z_w *= s; m->Z_ww *= s;
        m->M_q *= s; m->M_qq *= s; m->N_r *= s; m->N_rr *= s; m->M_uuds *= s; m->N_uudr *= s;
    }
    {
        Scaled *c = &cl->c;
        c->X_uu = p[R_vehicle_X_uu] * s; c->Y_vv = p[R_vehicle_Y_vv] * s;
        c->Z_ww = p[R_vehicle_Z_ww] * s; c->M_qq = p[R_vehicle_M_qq] * s;
        c->N_rr = p[R_vehicle_N_rr] * s; c->Y_rr = p[R_vehicle_Y_rr] * s;
        c->Z_qq = p[R_vehicle_Z_qq] * s; c->M_ww = p[R_vehicle_M_ww] * s;
        c->N_vv = p[R_vehicle_N_vv] * s; c->Y_uv = p[R_vehicle_Y_uv] * s;
        c->Y_ur = p[R_vehicle_Y_ur] * s; c->Z_uw = p[R_vehicle_Z_uw] * s;
        c->Z_uq = p[R_vehicle_Z_uq] * s; c->M_uw = p[R_vehicle_M_uw] * s;
        c->M_uq = p[R_vehicle_M_uq] * s; c->N_uv = p[R_vehicle_N_uv] * s;
        c->N_ur = p[R_vehicle_N_ur] * s; c->Y_uudr = p[R_vehicle_Y_uudr] * s;
        c->Z_uuds = p[R_vehicle_Z_uuds] * s; c->M_uuds = p[R_vehicle_M_uuds] * s;
        c->N_uudr = p[R_vehicle_N_uudr] * s;
    }
    {
        double m = p[R_vehicle_mass], zg = p[R_vehicle_z_g];
        memset(mass, 0, sizeof mass);
        mass[0][0] = m - p[R_vehicle_X_udot]; mass[0][3] = m * zg;
        mass[1][1] = m - p[R_vehicle_Y_vdot]; mass[1][4] = -p[R_vehicle_Y_rdot];
        mass[2][2] = m - p[R_vehicle_Z_wdot]; mass[2][3] = -p[R_vehicle_Z_qdot];
        mass[3][0] = m * zg; mass[3][2] = -p[R_vehicle_M_wdot];
        mass[3][3] = p[R_vehicle_I_yy] - p[R_vehicle_M_qdot];
        mass[4][1] = -p[R_vehicle_N_vdot]; mass[4][4] = p[R_vehicle_I_zz] - p[R_vehicle_N_rdot];
        if (cl->coupled && invert5(mass, cl->inv) != 0) {
            model_log_error(log, "the plant's mass matrix is singular");
            return -1;
        }
    }
    cl->fin_limit = p[R_vehicle_fin_limit];
    n_rev = p[R_vehicle_max_rpm] / 60.0;
    cl->thrust_limit = p[R_vehicle_thrust_coefficient] * p[R_vehicle_water_density]
                       * pow(p[R_vehicle_prop_diameter], 4.0) * n_rev * n_rev;
    /* waves (WaveField.__init__) */
    cl->n_waves = v->i[I_wave_components_n];
    cl->deep = p[R_waves_water_depth] == 0.0;
    cl->depth = cl->deep ? INFINITY : p[R_waves_water_depth];
    cl->cb = cos(p[R_waves_direction]);
    cl->sb = sin(p[R_waves_direction]);
    for (i = 0; i < cl->n_waves; ++i) {
        double a = p[R_wave_components_amplitude + i], w = p[R_wave_components_omega + i];
        double k = p[R_wave_components_wavenumber + i];
        cl->w_aw[i] = a * w;
        cl->w_k[i] = k;
        cl->w_w[i] = w;
        cl->w_phi[i] = p[R_wave_components_phase + i];
        cl->w_kc[i] = k * cl->cb;
        cl->w_ks[i] = k * cl->sb;
        if (!cl->deep) {
            cl->w_off[i] = -2.0 * k * cl->depth;
            cl->w_awd[i] = cl->w_aw[i] / (1.0 - exp(cl->w_off[i]));
        }
    }
    /* guidance */
    cl->law = v->i[I_guidance_law];
    {
        double T = p[R_run_guidance_period];
        int Np = v->i[I_guidance_mpc_Np], Nc = v->i[I_guidance_mpc_Nc];
        int hold = v->b[B_guidance_mpc_hold_last_move];
        double T1 = p[R_guidance_mpc_T1], T2 = p[R_guidance_mpc_T2];
        cl->Tu = T * u_rd;
        channel_init(&cl->vert, 1.0 - T / T1, T / T1, Np, Nc, hold);
        channel_init(&cl->lat, 1.0 - T / T2, T / T2, Np, Nc, hold);
    }
    /* initial state (ClosedLoop.initial_state) */
    pose[0] = p[R_initial_xi];
    pose[1] = p[R_initial_eta];
    pose[2] = p[R_initial_zeta];
    s = nearest_parameter(cl, pose);
    target = path_point(cl, s);
    err = frenet_errors(pose[0], pose[1], pose[2], p[R_initial_theta], p[R_initial_psi], &target);
    {
        double u0 = v->b[B_initial_surge_given] ? p[R_initial_surge] : u_rd;
        double X0 = pymin(pymax(trim_thrust(&cl->model, u0), 0.0), cl->thrust_limit);
        double x0[N_STATE] = {0};
        x0[0] = pose[0]; x0[1] = pose[1]; x0[2] = pose[2];
        x0[3] = p[R_initial_theta]; x0[4] = p[R_initial_psi];
        x0[5] = u0; x0[6] = p[R_initial_sway]; x0[7] = p[R_initial_heave];
        x0[8] = p[R_initial_pitch_rate]; x0[9] = p[R_initial_yaw_rate];
        x0[10] = s; x0[11] = -G(k_xp) * err.x_e; x0[12] = X0;
        memcpy(cl->x, x0, sizeof x0);
    }
    return 0;
}

#if !defined(MODEL_PART)
int model_initialize(void *state, ModelValues *v, void *log)
{
    CL *cl = (CL *)state;
    if (cl_setup(cl, v, log) != 0) {
        return -1;
    }
    int env;
    double value = 0.0;
    cl->k = 0;
    cl->end_k = cl->cur_k = -1; /* no look-ahead, no cursor yet */
    cl->diverged = ENV_INSIDE;
    cl->diverged_value = cl->diverged_time = 0.0;
    v->b[B_path_end] = 0;
    env = state_violation(cl->x, &value);
    if (env == ENV_NON_FINITE) {
        model_log_error(log, "the initial state is not finite");
        return -1;
    }
    if (env == ENV_INSIDE && v->b[B_run_stop_at_path_end] && cl->x[I_SIGMA] >= cl->n_seg) {
        cl->done = 1; /* nothing to follow: the target starts at the path end */
        v->b[B_path_end] = 1;
    }
    cl->cmd = guidance_step(cl, v, log);
    cl->done = record_row(cl, v) || cl->done;
    if (env != ENV_INSIDE) { /* outside the envelope at the start: the row is kept */
        cl->diverged = env;
        cl->diverged_value = value;
        cl->done = 1;
    }
    return 0;
}

int model_do_step(void *state, ModelValues *v, double t, void *log)
{
    CL *cl = (CL *)state;
    double T = v->r[R_run_guidance_period];
    int n_sub = v->i[I_run_substeps], j, env;
    double dt = T / n_sub, tk = (double)cl->k * T, value = 0.0;
    double saved[N_STATE];
    (void)t; /* the model clock is k T, as in the Python reference */
    if (cl->done) {
        return MODEL_STOPPED;
    }
    memcpy(saved, cl->x, sizeof saved);
    env = ENV_INSIDE;
    for (j = 0; j < n_sub && env == ENV_INSIDE; ++j) {
        rk4_step(cl, v, tk + j * dt, cl->x, dt, cl->cmd.theta_ed, cl->cmd.psi_ed);
        env = state_violation(cl->x, &value);
    }
    if (env != ENV_INSIDE) {
        /* the state left the envelope after RK4 step j: the run ends with the sample at
         * t_k (the state is restored, no row for the exit), as simulate() */
        memcpy(cl->x, saved, sizeof saved);
        cl->done = 1;
        cl->diverged = env;
        cl->diverged_value = value;
        cl->diverged_time = tk + j * dt; /* j was incremented past the step */
        if (env == ENV_NON_FINITE) {
            model_log_error(log, "the state is no longer finite at t = %.17g (diverged)",
                            cl->diverged_time);
            return -1;
        }
        return MODEL_STOPPED;
    }
    if (v->b[B_run_stop_at_path_end] && cl->x[I_SIGMA] >= cl->n_seg) {
        /* simulate(): the target reached the path end during this period; the run ends
         * with the previous sample (the step is not taken) */
        memcpy(cl->x, saved, sizeof saved);
        cl->done = 1;
        v->b[B_path_end] = 1;
        return MODEL_STOPPED;
    }
    cl->k += 1;
    cl->cmd = guidance_step(cl, v, log);
    cl->done = record_row(cl, v);
    return cl->done ? MODEL_FINISHED : 0;
}

/* The outputs at model time t for the state x inside period k (record_row without the
 * divergence test: that is made at the samples k T only). */
static void outputs_at(CL *cl, ModelValues *v, double t, const double *x)
{
    double *o = v->r;
    derivative(cl, v, t, x, cl->cmd.theta_ed, cl->cmd.psi_ed, NULL, 1);
    o[R_k_theta] = cl->cmd.k_theta;
    o[R_k_psi] = cl->cmd.k_psi;
    o[R_qp_time] = cl->cmd.solve_time;
    o[R_qp_status] = cl->cmd.failed ? 1.0 : 0.0;
    o[R_qp_iterations] = (double)cl->cmd.iterations;
    v->i[I_qp_failures] = cl->failures;
}

int model_advance(void *state, ModelValues *v, double t_to, double *t_reached, void *log)
{
    CL *cl = (CL *)state;
    double T = v->r[R_run_guidance_period];
    int n_sub = v->i[I_run_substeps], j;
    double dt = T / n_sub, pos = t_to / dt, frac = 0.0, tk;
    long long m, K;
    *t_reached = (double)cl->k * T;
    if (!(pos >= 0.0) || !(pos < 4.0e15)) {
        model_log_error(log, "time %.17g is outside the model's range", t_to);
        return -1;
    }
    /* the substep grid point at or before t_to (t_to on the grid to a relative 1e-9) */
    m = (long long)floor(pos + 0.5);
    if (fabs(pos - (double)m) > 1e-9 * (pos > 1.0 ? pos : 1.0)) {
        m = (long long)floor(pos);
    } else {
        pos = (double)m;
    }
    K = m / n_sub;
    j = (int)(m % n_sub);
    if (cl->done) {
        return MODEL_STOPPED;
    }
    /* whole periods, exactly as model_do_step (the samples at k T) */
    while (cl->k < K) {
        int rc = model_do_step(cl, v, (double)cl->k * T, log);
        *t_reached = (double)cl->k * T;
        if (rc != 0) {
            return rc;
        }
    }
    if (cl->k > K) {
        model_log_error(log, "time %.17g is before the model's time %.17g", t_to,
                        (double)cl->k * T);
        return -1;
    }
    tk = (double)cl->k * T;
    if (j == 0 && pos == (double)m) {
        outputs_at(cl, v, tk, cl->x); /* the sample at k T */
        *t_reached = t_to;
        return 0;
    }
    /* a point inside period k: first learn whether the period ends the run */
    if (v->b[B_run_stop_at_path_end] && cl->end_k != cl->k) {
        double y[N_STATE];
        int i;
        memcpy(y, cl->x, sizeof y);
        for (i = 0; i < n_sub; ++i) {
            rk4_step(cl, v, tk + i * dt, y, dt, cl->cmd.theta_ed, cl->cmd.psi_ed);
        }
        cl->end_k = cl->k;
        cl->end_stops = y[I_SIGMA] >= cl->n_seg;
    }
    if (v->b[B_run_stop_at_path_end] && cl->end_stops) {
        /* as model_do_step: the run ends with the sample at t_k */
        cl->done = 1;
        v->b[B_path_end] = 1;
        outputs_at(cl, v, tk, cl->x);
        *t_reached = tk;
        return MODEL_STOPPED;
    }
    if (cl->cur_k != cl->k || cl->cur_j > j) {
        memcpy(cl->xc, cl->x, sizeof cl->xc);
        cl->cur_k = cl->k;
        cl->cur_j = 0;
    }
    while (cl->cur_j < j) {
        rk4_step(cl, v, tk + cl->cur_j * dt, cl->xc, dt, cl->cmd.theta_ed, cl->cmd.psi_ed);
        cl->cur_j += 1;
    }
    {
        double y[N_STATE], t_j = tk + j * dt;
        memcpy(y, cl->xc, sizeof y);
        if (pos != (double)m) {
            frac = t_to - t_j;
            if (frac > 0.0) {
                rk4_step(cl, v, t_j, y, frac, cl->cmd.theta_ed, cl->cmd.psi_ed);
            }
        }
        outputs_at(cl, v, t_j + frac, y);
    }
    *t_reached = t_to;
    return 0;
}

static int finite_array(const double *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

int model_check_state(const void *state, const ModelValues *v)
{
    const CL *cl = (const CL *)state;
    int n_sub = v->i[I_run_substeps];
    if (validate(v, NULL) != 0) {
        return -1; /* the parameters themselves (silently: no log handle) */
    }
    if (cl->n_seg < 1 || cl->n_seg > MAX_SEG || cl->n_seg != v->i[I_path_n] - 1 ||
        cl->n_waves < 0 || cl->n_waves > MAX_WAVES || cl->n_waves != v->i[I_wave_components_n] ||
        (cl->law != 0 && cl->law != 1) || (cl->coupled != 0 && cl->coupled != 1) ||
        (cl->deep != 0 && cl->deep != 1) || (cl->done != 0 && cl->done != 1) ||
        (cl->end_stops != 0 && cl->end_stops != 1) ||
        cl->diverged < ENV_INSIDE || cl->diverged > ENV_Z_E ||
        cl->vert.Nc != v->i[I_guidance_mpc_Nc] || cl->lat.Nc != v->i[I_guidance_mpc_Nc] ||
        cl->k < 0 || cl->k > (long long)4e15 / n_sub ||
        cl->end_k < -1 || cl->end_k > cl->k || cl->cur_k < -1 || cl->cur_k > cl->k ||
        cl->cur_j < 0 || cl->cur_j > n_sub || cl->failures < 0 || cl->failures > cl->k + 1 ||
        cl->cmd.iterations < 0 || (cl->cmd.failed != 0 && cl->cmd.failed != 1)) {
        return -1;
    }
    if (!finite_array(cl->x, N_STATE) || !finite_array(cl->xc, N_STATE) ||
        !finite_array(&cl->coef[0][0][0], cl->n_seg * 12) ||
        !isfinite(cl->cmd.theta_ed) || !isfinite(cl->cmd.psi_ed) ||
        !isfinite(cl->cmd.k_theta) || !isfinite(cl->cmd.k_psi) ||
        !isfinite(cl->cmd.solve_time) || !isfinite(cl->held_theta) ||
        !isfinite(cl->held_psi) || !(cl->fin_limit > 0.0) || !(cl->thrust_limit >= 0.0) ||
        !isfinite(cl->thrust_limit)) {
        return -1;
    }
    return 0;
}
#endif /* !MODEL_PART */

#if defined(MODEL_PART)
#include "closed_loop_parts.h"
#endif
