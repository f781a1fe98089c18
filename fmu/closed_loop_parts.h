/*
 * closed_loop_parts.h -- the model API of the two part FMUs, plant and controller,
 * on the functions of closed_loop.c (included once, at its end, when model_vars.h
 * defines MODEL_PART_PLANT or MODEL_PART_CONTROLLER; never compiled on its own).
 *
 * The closed loop's derivative is the plant half then the controller half
 * (closed_loop.c: plant_rates, control_rates); each part integrates its own half:
 *
 *   plant       x[0..9] = pose (xi, eta, zeta, theta, psi) and relative velocities
 *               (u_r, v_r, w_r, q, r); kinematics + REMUS 100 dynamics (15)-(18) in the
 *               waves. Inputs X_tau, delta_s, delta_r, held over a communication step.
 *               Outputs the state and its accelerations u_dot .. r_dot, which depend
 *               directly on the inputs (direct feedthrough: model_refresh_outputs
 *               recomputes them when the master sets an input).
 *   controller  x[10..17] = sigma, d_xp (virtual target (26)-(30)), X_tau, delta_s,
 *               delta_r (actuators) and d_hat_u, d_hat_q, d_hat_r (ADSMC (44)-(55)).
 *               Inputs: the measured pose, velocities and u_dot, q_dot, r_dot, held over
 *               a communication step. The guidance law (MPC (31)-(43) or LOS) fires at
 *               the instants k T on the measured state: at the start of the step that
 *               begins at k T (with the inputs the master has just set), or at k T
 *               inside a longer step (with the held inputs). Outputs: the actuator
 *               states (no direct feedthrough) and diagnostic signals.
 *
 * Both keep the closed loop's envelope (envelope.h, the same bounds and codes): the
 * plant checks its state after every RK4 step; a non-finite state is an error, a state
 * outside the bounds ends the run at that step (MODEL_FINISHED, t_reached = the time of
 * the step, the outputs show the state that left, code in cl.diverged). The controller
 * checks the position errors at every communication point and ends the run there
 * (MODEL_FINISHED, path_end false) when one is beyond DIVERGENCE_LIMIT.
 *
 * Both integrate with classical RK4 on the grid m dt, dt = run.guidance_period /
 * run.substeps, with a partial step to a communication point off the grid; the state is
 * committed at every communication point (the inputs may change there). With a communication step H = dt
 * the coupled parts are the closed loop with the laws' accelerations sampled once per
 * RK4 step instead of at every stage: a different discretisation (docs/fmu.md).
 */

typedef struct {
    CL cl;             /* the closed loop's setup; cl.x is the closed loop's 18-vector */
    double t;          /* model time since the start (s) */
    long long m;       /* whole substeps completed: t = m dt if on_grid, else inside */
    int on_grid;
    double acc[5];     /* controller: the held measured accelerations (0: u, 3: q, 4: r) */
    long long fired;   /* controller: last guidance period whose law fired (-1: none) */
    int done;          /* the run ended (path end or divergence) */
} Part;

typedef void (*PartRates)(Part *pt, ModelValues *v, double t, const double *x, double *dx);

size_t model_state_size(void) { return sizeof(Part); }

static int all_finite(const double *x)
{
    int i;
    for (i = 0; i < N_STATE; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

double model_internal_step(const ModelValues *v)
{
    return v->r[R_run_guidance_period] / (double)v->i[I_run_substeps];
}

/* Classical RK4 over [t, t + h] for the components lo..hi-1 of pt->cl.x (the others
 * are held: the part's inputs). */
static void part_rk4(Part *pt, ModelValues *v, double t, double h, int lo, int hi,
                     PartRates f)
{
    double k1[N_STATE], k2[N_STATE], k3[N_STATE], k4[N_STATE], y[N_STATE];
    double *x = pt->cl.x;
    int i;
    memcpy(y, x, sizeof y);
    f(pt, v, t, x, k1);
    for (i = lo; i < hi; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    f(pt, v, t + 0.5 * h, y, k2);
    for (i = lo; i < hi; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    f(pt, v, t + 0.5 * h, y, k3);
    for (i = lo; i < hi; ++i) y[i] = x[i] + h * k3[i];
    f(pt, v, t + h, y, k4);
    for (i = lo; i < hi; ++i) {
        x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

static double part_tolerance(double t) { return 1e-9 * (fabs(t) > 1.0 ? fabs(t) : 1.0); }

static int part_check_common(const Part *pt, const ModelValues *v)
{
    const CL *cl = &pt->cl;
    int n_sub = v->i[I_run_substeps];
    double dt = v->r[R_run_guidance_period] / (double)n_sub;
    if (validate(v, NULL) != 0) {
        return -1;
    }
    if (cl->n_seg < 1 || cl->n_seg > MAX_SEG || cl->n_seg != v->i[I_path_n] - 1 ||
        cl->n_waves < 0 || cl->n_waves > MAX_WAVES || cl->n_waves != v->i[I_wave_components_n] ||
        (cl->law != 0 && cl->law != 1) || (cl->coupled != 0 && cl->coupled != 1) ||
        (cl->deep != 0 && cl->deep != 1) || (pt->on_grid != 0 && pt->on_grid != 1) ||
        (pt->done != 0 && pt->done != 1) || pt->m < 0 || pt->m > (long long)4e15 ||
        cl->diverged < ENV_INSIDE || cl->diverged > ENV_Z_E ||
        pt->fired < -1 || pt->fired > pt->m / n_sub || cl->failures < 0 ||
        cl->failures > pt->fired + 1 || cl->vert.Nc != v->i[I_guidance_mpc_Nc] ||
        cl->lat.Nc != v->i[I_guidance_mpc_Nc] || cl->cmd.iterations < 0 ||
        (cl->cmd.failed != 0 && cl->cmd.failed != 1)) {
        return -1;
    }
    if (!all_finite(cl->x) || !isfinite(pt->t) || !isfinite(pt->acc[0]) ||
        !isfinite(pt->acc[3]) || !isfinite(pt->acc[4]) || !isfinite(cl->cmd.theta_ed) ||
        !isfinite(cl->cmd.psi_ed) || !isfinite(cl->held_theta) || !isfinite(cl->held_psi) ||
        !(cl->fin_limit > 0.0) || !(cl->thrust_limit >= 0.0) || !isfinite(cl->thrust_limit)) {
        return -1;
    }
    /* the time and the grid counter agree */
    if (pt->t < (double)pt->m * dt - part_tolerance(pt->t) ||
        pt->t > (double)(pt->m + 1) * dt + part_tolerance(pt->t) ||
        (pt->on_grid && fabs(pt->t - (double)pt->m * dt) > part_tolerance(pt->t))) {
        return -1;
    }
    return 0;
}

/* ================================================================ plant ============ */
#if defined(MODEL_PART_PLANT)

static void plant_f(Part *pt, ModelValues *v, double t, const double *x, double *dx)
{
    double wave[3], eta_dot[5], acc[5];
    int i;
    plant_rates(&pt->cl, v, t, x, wave, eta_dot, acc);
    for (i = 0; i < 5; ++i) {
        dx[i] = eta_dot[i];
        dx[5 + i] = acc[i];
    }
}

/* The outputs at the current time: the state, its accelerations for the inputs now in
 * v (direct feedthrough), the wave velocity and the propeller speed. */
static void plant_outputs(Part *pt, ModelValues *v)
{
    double *o = v->r, *x = pt->cl.x;
    double wave[3], eta_dot[5], acc[5];
    x[I_XTAU] = o[R_X_tau];
    x[I_DS] = o[R_delta_s];
    x[I_DR] = o[R_delta_r];
    plant_rates(&pt->cl, v, pt->t, x, wave, eta_dot, acc);
    o[R_xi] = x[0]; o[R_eta] = x[1]; o[R_zeta] = x[2]; o[R_theta] = x[3]; o[R_psi] = x[4];
    o[R_u_r] = x[5]; o[R_v_r] = x[6]; o[R_w_r] = x[7]; o[R_q] = x[8]; o[R_r] = x[9];
    o[R_u_dot] = acc[0]; o[R_v_dot] = acc[1]; o[R_w_dot] = acc[2];
    o[R_q_dot] = acc[3]; o[R_r_dot] = acc[4];
    o[R_u_w] = wave[0]; o[R_v_w] = wave[1]; o[R_w_w] = wave[2];
    o[R_n_p] = propeller_speed(v, x[I_XTAU]);
}

int model_initialize(void *state, ModelValues *v, void *log)
{
    Part *pt = (Part *)state;
    memset(pt, 0, sizeof *pt);
    if (cl_setup(&pt->cl, v, log) != 0) {
        return -1;
    }
    pt->t = 0.0;
    pt->m = 0;
    pt->on_grid = 1;
    pt->fired = -1;
    plant_outputs(pt, v);
    {
        double value = 0.0;
        int env = envelope_state(pt->cl.x, N_STATE, &value);
        if (env == ENV_NON_FINITE) {
            model_log_error(log, "the initial state is not finite");
            return -1;
        }
        if (env != ENV_INSIDE) { /* outside at the start: no step is taken */
            pt->done = 1;
            pt->cl.diverged = env;
            pt->cl.diverged_value = value;
        }
    }
    return 0;
}

void model_refresh_outputs(void *state, ModelValues *v)
{
    plant_outputs((Part *)state, v);
}

static int part_advance(Part *pt, ModelValues *v, double t_to, double *t_reached, void *log)
{
    int n_sub = v->i[I_run_substeps];
    double dt = v->r[R_run_guidance_period] / (double)n_sub, tol = part_tolerance(t_to);
    *t_reached = pt->t;
    if (!(t_to >= pt->t - tol) || !(t_to / dt < 4.0e15)) {
        model_log_error(log, "time %.17g is outside the model's range", t_to);
        return -1;
    }
    if (pt->done) {
        return MODEL_STOPPED;
    }
    plant_outputs(pt, v); /* the inputs held over this step */
    while (pt->t < t_to - tol) {
        double next = (double)(pt->m + 1) * dt, value = 0.0;
        int whole = next <= t_to + tol, env;
        double t_end = whole ? next : t_to;
        part_rk4(pt, v, pt->t, t_end - pt->t, 0, 10, plant_f);
        if (whole) {
            pt->m += 1;
            pt->on_grid = 1;
        } else {
            pt->on_grid = 0;
        }
        pt->t = t_end;
        env = envelope_state(pt->cl.x, N_STATE, &value);
        if (env == ENV_NON_FINITE) {
            model_log_error(log, "the plant's state is no longer finite at t = %.17g "
                            "(diverged)", pt->t);
            return -1;
        }
        if (env != ENV_INSIDE) { /* the run ends here; the outputs show the state */
            pt->done = 1;
            pt->cl.diverged = env;
            pt->cl.diverged_value = value;
            pt->cl.diverged_time = pt->t;
            plant_outputs(pt, v);
            *t_reached = pt->t;
            return MODEL_FINISHED;
        }
    }
    plant_outputs(pt, v);
    *t_reached = t_to;
    return 0;
}

#endif /* MODEL_PART_PLANT */

/* ================================================================ controller ======= */
#if defined(MODEL_PART_CONTROLLER)

static void controller_f(Part *pt, ModelValues *v, double t, const double *x, double *dx)
{
    ControlSignals sg;
    (void)t;
    control_rates(&pt->cl, v, x, pt->acc, pt->cl.cmd.theta_ed, pt->cl.cmd.psi_ed, dx + 10,
                  &sg);
}

/* Take the measured state from the inputs (held until the next call). */
static void controller_inputs(Part *pt, const ModelValues *v)
{
    const double *o = v->r;
    double *x = pt->cl.x;
    x[0] = o[R_xi]; x[1] = o[R_eta]; x[2] = o[R_zeta]; x[3] = o[R_theta]; x[4] = o[R_psi];
    x[5] = o[R_u_r]; x[6] = o[R_v_r]; x[7] = o[R_w_r]; x[8] = o[R_q]; x[9] = o[R_r];
    pt->acc[0] = o[R_u_dot];
    pt->acc[1] = pt->acc[2] = 0.0;
    pt->acc[3] = o[R_q_dot];
    pt->acc[4] = o[R_r_dot];
}

/* The outputs: the actuator states, and the signals on the held measured state.
 * Returns the envelope code of the position errors (ENV_INSIDE, or the run ends). */
static int controller_outputs(Part *pt, ModelValues *v)
{
    double *o = v->r, *x = pt->cl.x;
    ControlSignals sg;
    const Command *c = &pt->cl.cmd;
    control_rates(&pt->cl, v, x, pt->acc, c->theta_ed, c->psi_ed, NULL, &sg);
    o[R_X_tau] = x[I_XTAU]; o[R_delta_s] = x[I_DS]; o[R_delta_r] = x[I_DR];
    o[R_theta_ed] = c->theta_ed; o[R_psi_ed] = c->psi_ed;
    o[R_k_theta] = c->k_theta; o[R_k_psi] = c->k_psi;
    o[R_sigma] = x[I_SIGMA]; o[R_u_F] = sg.u_F;
    o[R_x_e] = sg.e.x_e; o[R_y_e] = sg.e.y_e; o[R_z_e] = sg.e.z_e;
    o[R_theta_e] = sg.e.theta_e; o[R_psi_e] = sg.e.psi_e;
    o[R_xi_P] = sg.target.position[0]; o[R_eta_P] = sg.target.position[1];
    o[R_zeta_P] = sg.target.position[2];
    o[R_d_hat_x] = sg.d_hat_x; o[R_d_hat_u] = x[15]; o[R_d_hat_q] = x[16];
    o[R_d_hat_r] = x[17];
    o[R_s1] = sg.surge.s; o[R_s2] = sg.pitch.s; o[R_s3] = sg.yaw.s;
    o[R_qp_status] = c->failed ? 1.0 : 0.0;
    o[R_qp_iterations] = (double)c->iterations;
    v->i[I_qp_failures] = pt->cl.failures;
    {
        double value = 0.0;
        int env = envelope_errors(sg.e.x_e, sg.e.y_e, sg.e.z_e, &value);
        if (env != ENV_INSIDE) {
            pt->cl.diverged = env;
            pt->cl.diverged_value = value;
            pt->cl.diverged_time = pt->t;
        }
        return env;
    }
}

int model_initialize(void *state, ModelValues *v, void *log)
{
    Part *pt = (Part *)state;
    memset(pt, 0, sizeof *pt);
    if (cl_setup(&pt->cl, v, log) != 0) {
        return -1;
    }
    pt->t = 0.0;
    pt->m = 0;
    pt->on_grid = 1;
    pt->fired = -1; /* the law of period 0 fires at the first step, on its inputs */
    v->b[B_path_end] = 0;
    controller_inputs(pt, v);
    if (!all_finite(pt->cl.x) || !isfinite(pt->acc[0]) || !isfinite(pt->acc[3]) ||
        !isfinite(pt->acc[4])) {
        model_log_error(log, "the initial state or the measured inputs are not finite");
        return -1;
    }
    controller_outputs(pt, v);
    return 0;
}

static int part_advance(Part *pt, ModelValues *v, double t_to, double *t_reached, void *log)
{
    CL *cl = &pt->cl;
    int n_sub = v->i[I_run_substeps];
    double dt = v->r[R_run_guidance_period] / (double)n_sub, tol = part_tolerance(t_to);
    double lim = cl->fin_limit;
    double *x = cl->x;
    *t_reached = pt->t;
    if (!(t_to >= pt->t - tol) || !(t_to / dt < 4.0e15)) {
        model_log_error(log, "time %.17g is outside the model's range", t_to);
        return -1;
    }
    if (pt->done) {
        return MODEL_STOPPED;
    }
    controller_inputs(pt, v);
    if (!all_finite(x) || !isfinite(pt->acc[0]) || !isfinite(pt->acc[3]) ||
        !isfinite(pt->acc[4])) {
        model_log_error(log, "a measured input is not finite at t = %.17g", pt->t);
        return -1;
    }
    while (pt->t < t_to - tol) {
        double next = (double)(pt->m + 1) * dt;
        int whole = next <= t_to + tol;
        double t_end = whole ? next : t_to;
        if (pt->on_grid && pt->m % n_sub == 0 && pt->m / n_sub > pt->fired) {
            cl->cmd = guidance_step(cl, v, log); /* the law at k T on the measured pose */
            pt->fired = pt->m / n_sub;
        }
        part_rk4(pt, v, pt->t, t_end - pt->t, 10, N_STATE, controller_f);
        x[I_XTAU] = pymin(pymax(x[I_XTAU], 0.0), cl->thrust_limit);
        x[I_DS] = pymin(pymax(x[I_DS], -lim), lim);
        x[I_DR] = pymin(pymax(x[I_DR], -lim), lim);
        x[I_SIGMA] = pymin(x[I_SIGMA], (double)cl->n_seg);
        if (whole) {
            pt->m += 1;
            pt->on_grid = 1;
        } else {
            pt->on_grid = 0;
        }
        pt->t = t_end;
        if (!all_finite(x)) {
            model_log_error(log, "the controller's state is no longer finite at t = %.17g "
                            "(diverged)", pt->t);
            return -1;
        }
    }
    *t_reached = t_to;
    if (controller_outputs(pt, v) != ENV_INSIDE) {
        pt->done = 1; /* a position error left the envelope, as in record_row */
        return MODEL_FINISHED;
    }
    if (v->b[B_run_stop_at_path_end] && x[I_SIGMA] >= cl->n_seg) {
        pt->done = 1;
        v->b[B_path_end] = 1;
        return MODEL_FINISHED;
    }
    return 0;
}

#endif /* MODEL_PART_CONTROLLER */

int model_advance(void *state, ModelValues *v, double t_to, double *t_reached, void *log)
{
    return part_advance((Part *)state, v, t_to, t_reached, log);
}

int model_do_step(void *state, ModelValues *v, double t, void *log)
{
    Part *pt = (Part *)state;
    double dt = model_internal_step(v), reached;
    (void)t; /* the part's clock */
    return part_advance(pt, v, (double)(pt->m + 1) * dt, &reached, log);
}

int model_check_state(const void *state, const ModelValues *v)
{
    return part_check_common((const Part *)state, v);
}
