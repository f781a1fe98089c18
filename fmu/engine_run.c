/*
 * engine_run.c -- one whole closed-loop run on the FMU's model core, for
 * `--engine c` (auvlab.engine). Not part of the FMU.
 *
 * The core closed_loop.c is compiled into this translation unit unchanged (it is
 * #included, so its private state CL is visible here), with boxqp.c linked beside it:
 * the same numerics as the FMU, driven without the FMI layer. The loop below is the
 * one of auvlab.model.loop.simulate():
 *
 *   model_initialize      x(0), guidance on it, the row at t = 0
 *   model_do_step         `substeps` RK4 steps over [t_k, t_k + T), then the guidance
 *                         law and the row at t_{k+1}; MODEL_STOPPED when the target
 *                         reached the path end during the period (the step is not
 *                         taken, as simulate() ends with the previous sample),
 *                         MODEL_FINISHED when a position error left the envelope
 *                         (the row is kept); when the state left it after an RK4 step
 *                         the run ends with the previous sample (MODEL_STOPPED, or -1
 *                         for a non-finite state, cl->diverged set, no row).
 *
 * Only auvlab_engine_run is exported (the library is compiled with
 * -fvisibility=hidden). Only libc and libm.
 */
/* before any system header, as closed_loop.c asks (clock_gettime of qp_time): defined
 * only there, it came after <math.h> had fixed the feature set, and the step clock fell
 * back to clock(), a system call of microsecond resolution */
#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 199309L
#endif
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <string.h>

#include "closed_loop.c"

#if defined(__GNUC__)
#define ENGINE_EXPORT __attribute__((visibility("default")))
#else
#define ENGINE_EXPORT
#endif

/* Where the run stopped (info[2]); the texts are simulate()'s stop_reason. */
enum {
    ENGINE_DURATION = 0, /* "duration" */
    ENGINE_PATH_END = 1, /* "path end" */
    ENGINE_DIVERGED = 2  /* "diverged": the envelope check in info[4] (closed_loop.c ENV_*,
                          * auvlab/model/envelope.py CODES), at final[1], value final[2] */
};

/* Return codes of auvlab_engine_run. */
#define ENGINE_OK 0
#define ENGINE_INIT_FAILED (-1)   /* model_initialize refused the values: see message */
#define ENGINE_BAD_LAYOUT (-2)    /* the value arrays do not match this build */
#define ENGINE_NO_MEMORY (-3)

typedef struct {
    char *buf;
    int size;
    int used;
} EngineLog;

static void engine_append(void *log, const char *fmt, va_list ap)
{
    EngineLog *lg = (EngineLog *)log;
    int n;
    if (lg == NULL || lg->buf == NULL || lg->size <= 0 || lg->used >= lg->size - 1) {
        return;
    }
    if (lg->used > 0) {
        lg->buf[lg->used++] = '\n';
        lg->buf[lg->used] = '\0';
        if (lg->used >= lg->size - 1) {
            return;
        }
    }
    n = vsnprintf(lg->buf + lg->used, (size_t)(lg->size - lg->used), fmt, ap);
    if (n > 0) {
        lg->used += n < lg->size - lg->used ? n : lg->size - lg->used - 1;
    }
}

/* The layer's logging functions (model_api.h): errors are kept for the caller, debug
 * messages (a failed QP step; counted in the outputs anyway) are dropped. */
void model_log_error(void *log, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    engine_append(log, fmt, ap);
    va_end(ap);
}

void model_log_debug(void *log, const char *fmt, ...)
{
    (void)log;
    (void)fmt;
}

static void engine_row(const ModelValues *v, double t, const int *out_index, int n_out,
                       double *row)
{
    int j;
    row[0] = t;
    for (j = 0; j < n_out; ++j) {
        row[1 + j] = v->r[out_index[j]];
    }
}

/*
 * Run the closed loop whose parameters are real[n_real], integer[n_integer],
 * boolean[n_boolean] (the value arrays of model_vars.h, in index order) for at most
 * max_rows samples (n_steps + 1 of simulate()).
 *
 * rows: max_rows x (1 + n_out) doubles, row k = t_k followed by v.r[out_index[j]].
 * info (5 ints): [0] rows written, [1] QP failures over the written rows, [2] stop
 *       reason (ENGINE_*), [3] 1 if the target reached the path end (stop reason path
 *       end), [4] the envelope check that ended a diverged run (ENV_*; 0 otherwise).
 * final (3 doubles): [0] sigma of the last state (the one simulate() tests for
 *        reached_path_end); for a diverged run [1] the time it left the envelope and
 *        [2] the value of the signal that left it (0 otherwise).
 * message: the core's error messages (NUL-terminated) when ENGINE_INIT_FAILED.
 */
ENGINE_EXPORT int auvlab_engine_run(const double *real, int n_real, const int *integer,
                                    int n_integer, const int *boolean, int n_boolean,
                                    const int *out_index, int n_out, int max_rows,
                                    double *rows, int *info, double *final, char *message,
                                    int message_size)
{
    ModelValues v;
    EngineLog lg;
    CL *cl;
    int n = 0, rc, width = 1 + n_out, j;
    double T;
    lg.buf = message;
    lg.size = message_size;
    lg.used = 0;
    if (message != NULL && message_size > 0) {
        message[0] = '\0';
    }
    if (n_real != MODEL_N_REAL || n_integer != MODEL_N_INTEGER || n_boolean != MODEL_N_BOOLEAN
        || n_out < 0 || max_rows < 1) {
        return ENGINE_BAD_LAYOUT;
    }
    for (j = 0; j < n_out; ++j) {
        if (out_index[j] < 0 || out_index[j] >= MODEL_N_REAL) {
            return ENGINE_BAD_LAYOUT;
        }
    }
    memset(&v, 0, sizeof v);
    memcpy(v.r, real, sizeof(double) * (size_t)MODEL_N_REAL);
    if (MODEL_N_INTEGER > 0) {
        memcpy(v.i, integer, sizeof(int) * (size_t)MODEL_N_INTEGER);
    }
    if (MODEL_N_BOOLEAN > 0) {
        memcpy(v.b, boolean, sizeof(int) * (size_t)MODEL_N_BOOLEAN);
    }
    cl = (CL *)calloc(1, model_state_size());
    if (cl == NULL) {
        return ENGINE_NO_MEMORY;
    }
    info[0] = info[1] = info[2] = info[3] = info[4] = 0;
    final[0] = final[1] = final[2] = 0.0;
    if (model_initialize(cl, &v, &lg) != 0) {
        free(cl);
        return ENGINE_INIT_FAILED;
    }
    T = v.r[R_run_guidance_period];
    if (cl->diverged != ENV_INSIDE) {
        /* outside the envelope at t = 0 (e.g. a start more than 1 km from the path, even
         * where the target starts at the path end): one row, diverged */
        engine_row(&v, 0.0, out_index, n_out, rows);
        n = 1;
        info[2] = ENGINE_DIVERGED;
    } else if (cl->done && v.b[B_path_end]) {
        /* simulate(): the target starts at the path end, no sample is taken */
        info[2] = ENGINE_PATH_END;
        info[3] = 1;
    } else {
        engine_row(&v, 0.0, out_index, n_out, rows);
        n = 1;
        info[2] = ENGINE_DURATION;
        while (!cl->done && n < max_rows) {
            /* model_do_step fails (-1) or stops early only with cl->diverged set, or
             * stops (MODEL_STOPPED) at the path end */
            rc = model_do_step(cl, &v, (double)cl->k * T, &lg);
            if (cl->diverged != ENV_INSIDE && rc != MODEL_FINISHED) {
                /* the state left the envelope inside the period: no row for it */
                info[2] = ENGINE_DIVERGED;
                break;
            }
            if (rc == MODEL_STOPPED) {
                info[2] = ENGINE_PATH_END;
                info[3] = 1;
                break;
            }
            engine_row(&v, (double)cl->k * T, out_index, n_out, rows + (size_t)n * width);
            n += 1;
            if (rc == MODEL_FINISHED) { /* a position error left the envelope: row kept */
                info[2] = ENGINE_DIVERGED;
            }
        }
    }
    info[0] = n;
    info[1] = v.i[I_qp_failures];
    info[4] = info[2] == ENGINE_DIVERGED ? cl->diverged : 0;
    final[0] = cl->x[I_SIGMA];
    if (cl->diverged != ENV_INSIDE) {
        final[1] = cl->diverged_time;
        final[2] = cl->diverged_value;
    }
    free(cl);
    return ENGINE_OK;
}
