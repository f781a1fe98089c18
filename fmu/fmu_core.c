/*
 * fmu_core.c -- the FMI-version-neutral part of the co-simulation layers (fmu_core.h).
 *
 * Time: a communication step may have any size h > 0 and must start at the FMU's current
 * time (to a relative 1e-9); the core integrates up to t + h on its own grid and fires its
 * discrete events at their own instants (model_advance), so the results at a given time
 * do not depend on h. The FMU's time is the master's last communication point. Steps that
 * are not finite or > 0, or that go past a defined stop time (FMI 2.0) or beyond 1e12
 * internal steps, are refused with an error and a logged message, and nothing changes.
 *
 * Every Real output is checked finite after initialisation and after every step; a
 * non-finite one is an error naming the variable (the instance goes to the error state).
 *
 * FMU state: the snapshot and the model's private state are plain data, so getting and
 * setting a state is a copy and serialising it a byte dump behind a small header. A state
 * is validated field by field (phase, flags, finite times and outputs, the core's own
 * counters via model_check_state) before it is accepted.
 *
 * Only libc and libm. C99.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_core.h"

#ifndef MODEL_GUID
#error "model_vars.h must define MODEL_GUID"
#endif

/* A saved FMU state: the snapshot followed by the model state bytes. */
typedef struct {
    unsigned magic;
    FmuSnapshot s;
    size_t core_size;
    /* model state bytes follow */
} SavedState;

/* ------------------------------------------------------------------------------------ */
/* logging                                                                              */
/* ------------------------------------------------------------------------------------ */

/* Is a message of this status logged? Errors if log_error_on, warnings if log_warning_on,
 * calls (FMU_OK, category logCalls) if logging_on and log_calls_on. */
static int enabled(const FmuCore *c, FmuStatus status)
{
    if (c == NULL) {
        return 0;
    }
    switch (status) {
    case FMU_ERROR: return c->log_error_on;
    case FMU_WARNING: return c->log_warning_on;
    default: return c->logging_on && c->log_calls_on;
    }
}

static void vlog(const FmuCore *c, FmuStatus status, const char *fmt, va_list ap)
{
    char buf[1024];
    const char *category = status == FMU_ERROR     ? "logStatusError"
                           : status == FMU_WARNING ? "logStatusWarning"
                                                   : "logCalls";
    if (!enabled(c, status)) {
        return;
    }
    vsnprintf(buf, sizeof buf, fmt, ap);
    c->fl->emit(c, status, category, buf);
}

#define LOG_VARIADIC(c, status, fmt) \
    do {                             \
        va_list ap;                  \
        va_start(ap, fmt);           \
        vlog(c, status, fmt, ap);    \
        va_end(ap);                  \
    } while (0)

void fmu_log_error(const FmuCore *c, const char *fmt, ...) { LOG_VARIADIC(c, FMU_ERROR, fmt); }

void fmu_log_warning(const FmuCore *c, const char *fmt, ...)
{
    LOG_VARIADIC(c, FMU_WARNING, fmt);
}

void fmu_log_call(const FmuCore *c, const char *fmt, ...) { LOG_VARIADIC(c, FMU_OK, fmt); }

/* model_api.h: the model core logs through the handle it was given (an FmuCore). */
void model_log_error(void *log, const char *fmt, ...)
{
    LOG_VARIADIC((const FmuCore *)log, FMU_ERROR, fmt);
}

void model_log_debug(void *log, const char *fmt, ...)
{
    LOG_VARIADIC((const FmuCore *)log, FMU_OK, fmt);
}

/* ------------------------------------------------------------------------------------ */
/* instances and the state machine                                                      */
/* ------------------------------------------------------------------------------------ */

static const char *phase_name(const FmuCore *c, FmuPhase p)
{
    switch (p) {
    case FMU_PH_INSTANTIATED: return "instantiated";
    case FMU_PH_INITIALIZATION: return "initialization mode";
    case FMU_PH_STEP: return c->fl->step_phase_name;
    case FMU_PH_TERMINATED: return "terminated";
    default: return "error";
    }
}

int fmu_allowed(FmuCore *c, const char *fn, unsigned mask)
{
    if (c == NULL) {
        return 0;
    }
    if ((unsigned)c->s.phase > (unsigned)FMU_PH_ERROR) {
        c->s.phase = FMU_PH_ERROR; /* cannot happen with validated states; never shift */
    }
    if (!(mask & (1u << c->s.phase))) {
        fmu_log_error(c, "%s: not allowed in phase '%s'", fn, phase_name(c, c->s.phase));
        return 0;
    }
    fmu_log_call(c, "%s", fn);
    return 1;
}

int fmu_core_alloc(FmuCore *c)
{
    c->model_size = model_state_size();
    c->model = c->fl->alloc(c, c->model_size > 0 ? c->model_size : 1);
    return c->model != NULL;
}

void fmu_core_free(FmuCore *c)
{
    c->fl->release(c, c->model);
}

void fmu_core_reset(FmuCore *c)
{
    int k;
    memset(&c->s, 0, sizeof c->s);
    memset(c->model, 0, c->model_size);
    c->s.phase = FMU_PH_INSTANTIATED;
    for (k = 0; k < MODEL_N_VARS; ++k) {
        const ModelVarInfo *vi = &MODEL_VARS[k];
        if (!vi->has_start) {
            continue;
        }
        switch (vi->type) {
        case MV_REAL: c->s.v.r[vi->index] = vi->start; break;
        case MV_INTEGER: c->s.v.i[vi->index] = (int)vi->start; break;
        case MV_BOOLEAN: c->s.v.b[vi->index] = vi->start != 0.0; break;
        }
    }
}

double fmu_time(const FmuCore *c)
{
    return c->s.initialized ? c->s.t_now : c->s.t_start;
}

/* A value the model computes (an output or a local variable), not one set from outside. */
static int is_computed(const ModelVarInfo *vi)
{
    return vi->causality != MC_PARAMETER && vi->causality != MC_INPUT;
}

/* Is every Real output (and local/calculated variable) finite? Logs the first that is not. */
static int outputs_finite(const FmuCore *c, const char *fn)
{
    int k;
    for (k = 0; k < MODEL_N_VARS; ++k) {
        const ModelVarInfo *vi = &MODEL_VARS[k];
        double x;
        if (vi->type != MV_REAL || !is_computed(vi)) {
            continue;
        }
        x = c->s.v.r[vi->index];
        if (!isfinite(x)) {
            fmu_log_error(c, "%s: output %s = %g is not finite at t = %.17g (the run "
                             "diverged or the parameters are not meaningful)",
                          fn, vi->name, x, fmu_time(c));
            return 0;
        }
    }
    return 1;
}

/* Run the model's initialisation if the parameters changed since the last one. */
static FmuStatus ensure_initialized(FmuCore *c, const char *fn)
{
    double h;
    if (c->s.initialized) {
        return FMU_OK;
    }
    if (model_initialize(c->model, &c->s.v, c) != 0) {
        fmu_log_error(c, "%s: the model rejected its parameters (see the message above)", fn);
        return FMU_ERROR;
    }
    h = model_internal_step(&c->s.v);
    if (!(h > 0.0) || !isfinite(h)) {
        fmu_log_error(c, "%s: internal step %g is not a finite positive number", fn, h);
        return FMU_ERROR;
    }
    c->s.h = h;
    c->s.t_now = c->s.t_start;
    c->s.finished = 0;
    c->s.initialized = 1;
    if (!outputs_finite(c, fn)) {
        c->s.initialized = 0;
        return FMU_ERROR;
    }
    return FMU_OK;
}

FmuStatus fmu_setup_experiment(FmuCore *c, const char *fn, double start, int stop_defined,
                               double stop)
{
    if (!isfinite(start) || (stop_defined && !(stop >= start))) {
        fmu_log_error(c, "%s: start time %g / stop time %g not valid", fn, start, stop);
        return FMU_ERROR;
    }
    c->s.t_start = start;
    c->s.start_time_set = 1;
    c->s.stop_time_defined = stop_defined != 0;
    c->s.t_stop = stop_defined ? stop : 0.0;
    return FMU_OK;
}

void fmu_enter_initialization(FmuCore *c)
{
    c->s.phase = FMU_PH_INITIALIZATION;
    c->s.initialized = 0;
}

FmuStatus fmu_exit_initialization(FmuCore *c, const char *fn)
{
    if (!fmu_allowed(c, fn, FMU_M_INIT)) {
        return FMU_ERROR;
    }
    if (ensure_initialized(c, fn) != FMU_OK) {
        c->s.phase = FMU_PH_ERROR;
        return FMU_ERROR;
    }
    c->s.phase = FMU_PH_STEP;
    return FMU_OK;
}

FmuStatus fmu_terminate(FmuCore *c, const char *fn)
{
    if (!fmu_allowed(c, fn, FMU_M_STEP)) {
        return FMU_ERROR;
    }
    c->s.phase = FMU_PH_TERMINATED;
    return FMU_OK;
}

FmuStatus fmu_reset(FmuCore *c, const char *fn)
{
    if (!fmu_allowed(c, fn, FMU_M_ANY)) {
        return FMU_ERROR;
    }
    fmu_core_reset(c);
    return FMU_OK;
}

/* ------------------------------------------------------------------------------------ */
/* getting and setting values                                                           */
/* ------------------------------------------------------------------------------------ */

/* Look up a value reference of the given type; NULL (and a logged error) if invalid. */
static const ModelVarInfo *lookup(FmuCore *c, const char *fn, FmuValueReference vr,
                                  ModelVarType type)
{
    if (vr >= (FmuValueReference)MODEL_N_VARS || MODEL_VARS[vr].type != type) {
        fmu_log_error(c, "%s: %u is not the value reference of a %s variable", fn,
                      (unsigned)vr, c->fl->type_names[type]);
        return NULL;
    }
    return &MODEL_VARS[vr];
}

/* May variable vi be set now? Logs the reason if not. */
static int settable(FmuCore *c, const char *fn, const ModelVarInfo *vi)
{
    FmuPhase p = c->s.phase;
    if (vi->causality == MC_INPUT) {
        if (p == FMU_PH_INSTANTIATED || p == FMU_PH_INITIALIZATION || p == FMU_PH_STEP) {
            return 1;
        }
    } else if (vi->causality == MC_PARAMETER && vi->variability != MVAR_CONSTANT) {
        if (p == FMU_PH_INSTANTIATED || p == FMU_PH_INITIALIZATION) {
            return 1;
        }
        if (c->fl->tunable_in_step && vi->variability == MVAR_TUNABLE && p == FMU_PH_STEP) {
            return 1;
        }
    }
    fmu_log_error(c, "%s: variable '%s' cannot be set in phase '%s'", fn, vi->name,
                  phase_name(c, p));
    return 0;
}

/* An instance, as many values as value references, and arrays unless both are empty. */
static int check_args(FmuCore *c, const char *fn, size_t nvr, size_t nvalues,
                      const void *vr, const void *values)
{
    if (c == NULL) {
        return 0;
    }
    if (nvr != nvalues) {
        fmu_log_error(c, "%s: %lu values for %lu scalar value references", fn,
                      (unsigned long)nvalues, (unsigned long)nvr);
        return 0;
    }
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        fmu_log_error(c, "%s: NULL %s array for %lu values", fn,
                      vr == NULL ? "value reference" : "value", (unsigned long)nvr);
        return 0;
    }
    return 1;
}

FmuStatus fmu_get(FmuCore *c, const char *fn, ModelVarType type, const FmuValueReference vr[],
                  size_t nvr, void *values, size_t nvalues)
{
    size_t k;
    if (!check_args(c, fn, nvr, nvalues, vr, values)) {
        return FMU_ERROR;
    }
    if (c->fl->get_logs_call) {
        fmu_log_call(c, "%s", fn);
    }
    /* getting outputs in initialisation mode computes them first */
    if (nvr > 0 && c->s.phase == FMU_PH_INITIALIZATION && ensure_initialized(c, fn) != FMU_OK) {
        c->s.phase = FMU_PH_ERROR;
        return FMU_ERROR;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi;
        if (c->fl->time_vr && type == MV_REAL && vr[k] == (FmuValueReference)MODEL_N_VARS) {
            c->fl->put(values, k, MV_REAL, c->s.initialized ? fmu_time(c) : c->s.t_start, 0);
            continue;
        }
        vi = lookup(c, fn, vr[k], type);
        if (vi == NULL) {
            return FMU_ERROR;
        }
        if (!c->s.initialized && is_computed(vi)) {
            fmu_log_error(c, "%s: output '%s' has no value before initialisation (phase "
                             "'%s')", fn, vi->name, phase_name(c, c->s.phase));
            return FMU_ERROR;
        }
        switch (type) {
        case MV_REAL: c->fl->put(values, k, type, c->s.v.r[vi->index], 0); break;
        case MV_INTEGER: c->fl->put(values, k, type, 0.0, c->s.v.i[vi->index]); break;
        case MV_BOOLEAN: c->fl->put(values, k, type, 0.0, c->s.v.b[vi->index]); break;
        }
    }
    return FMU_OK;
}

FmuStatus fmu_set(FmuCore *c, const char *fn, ModelVarType type, const FmuValueReference vr[],
                  size_t nvr, const void *values, size_t nvalues)
{
    const unsigned phases = FMU_M_INST | FMU_M_INIT | FMU_M_STEP;
    size_t k;
#if defined(MODEL_FEEDTHROUGH)
    int inputs_set = 0;
#endif
    if (c != NULL && c->fl->set_checks_args_first) {
        if (!check_args(c, fn, nvr, nvalues, vr, values) || !fmu_allowed(c, fn, phases)) {
            return FMU_ERROR;
        }
    } else if (!fmu_allowed(c, fn, phases) || !check_args(c, fn, nvr, nvalues, vr, values)) {
        return FMU_ERROR;
    }
    for (k = 0; k < nvr; ++k) {
        double r = 0.0;
        int i = 0;
        const ModelVarInfo *vi = lookup(c, fn, vr[k], type);
        if (vi == NULL || !settable(c, fn, vi)) {
            return FMU_ERROR;
        }
        c->fl->take(values, k, type, &r, &i);
        switch (type) {
        case MV_REAL: c->s.v.r[vi->index] = r; break;
        case MV_INTEGER: c->s.v.i[vi->index] = i; break;
        case MV_BOOLEAN: c->s.v.b[vi->index] = i; break;
        }
        if (vi->causality == MC_PARAMETER && c->s.phase != FMU_PH_STEP) {
            c->s.initialized = 0;
        }
#if defined(MODEL_FEEDTHROUGH)
        if (vi->causality == MC_INPUT) {
            inputs_set = 1;
        }
#endif
    }
#if defined(MODEL_FEEDTHROUGH)
    /* outputs that depend directly on the inputs follow them (model_api.h) */
    if (inputs_set && c->s.initialized && !c->s.finished) {
        model_refresh_outputs(c->model, &c->s.v);
        if (!outputs_finite(c, fn)) {
            return FMU_ERROR; /* names the output; a finite input brings it back */
        }
    }
#endif
    return FMU_OK;
}

/* ------------------------------------------------------------------------------------ */
/* stepping                                                                             */
/* ------------------------------------------------------------------------------------ */

/* Refuse a step that would need more than this many internal steps of the core. */
#define MAX_INTERNAL_STEPS 1e12

FmuStepResult fmu_do_step(FmuCore *c, const char *fn, double t, double dt)
{
    double t_now = fmu_time(c);
    double tol = 1e-9 * (fabs(t_now) > c->s.h ? fabs(t_now) : c->s.h);
    double t_end, reached = 0.0;
    int rc;
    if (!isfinite(t) || fabs(t - t_now) > tol) {
        fmu_log_error(c, "%s: currentCommunicationPoint %.17g is not the FMU's time %.17g",
                      fn, t, t_now);
        return FMU_STEP_ERROR;
    }
    if (!(dt > 0.0) || !isfinite(dt)) {
        fmu_log_error(c, "%s: communicationStepSize %g must be a finite number > 0", fn, dt);
        return FMU_STEP_ERROR;
    }
    t_end = t + dt;
    if (!isfinite(t_end) || !((t_end - c->s.t_start) / c->s.h <= MAX_INTERNAL_STEPS)) {
        fmu_log_error(c, "%s: the step to %.17g is too long (more than %g internal steps "
                         "of %g s from the start)", fn, t_end, MAX_INTERNAL_STEPS, c->s.h);
        return FMU_STEP_ERROR;
    }
    if (c->fl->check_stop_time && c->s.stop_time_defined) {
        double t_stop = c->s.t_stop;
        if (t_end > t_stop + 1e-9 * (fabs(t_stop) > 1.0 ? fabs(t_stop) : 1.0)) {
            fmu_log_error(c, "%s: the step to %.17g goes past the stop time %.17g", fn, t_end,
                          t_stop);
            return FMU_STEP_ERROR;
        }
    }
    if (c->s.finished) {
        fmu_log_error(c, "%s: the run already ended at t = %.17g; no step is possible (call "
                         "terminate or reset)", fn, t_now);
        return FMU_STEP_ERROR;
    }
    rc = model_advance(c->model, &c->s.v, t_end - c->s.t_start, &reached, c);
    if (rc != 0 && rc != MODEL_FINISHED && rc != MODEL_STOPPED) {
        fmu_log_error(c, "%s: the model failed in the step from t = %.17g to %.17g", fn,
                      t_now, t_end);
        c->s.phase = FMU_PH_ERROR;
        return FMU_STEP_ERROR;
    }
    if (rc == 0) {
        c->s.t_now = t_end;
    } else {
        double t_r = c->s.t_start + reached;
        c->s.t_now = fabs(t_r - t_end) <= tol ? t_end : t_r;
        c->s.finished = 1;
    }
    if (!outputs_finite(c, fn)) {
        c->s.phase = FMU_PH_ERROR;
        return FMU_STEP_ERROR;
    }
    return rc == 0 ? FMU_STEP_DONE : FMU_STEP_ENDED;
}

/* ------------------------------------------------------------------------------------ */
/* FMU state                                                                            */
/* ------------------------------------------------------------------------------------ */

static size_t saved_size(const FmuCore *c)
{
    return sizeof(SavedState) + c->model_size;
}

static int is_own_state(const FmuCore *c, const SavedState *st)
{
    return st != NULL && st->magic == c->fl->state_magic && st->core_size == c->model_size;
}

static int is_flag(int x) { return x == 0 || x == 1; }

/* Is the saved state self-consistent? Logs the first problem found. */
static int state_valid(const FmuCore *c, const char *fn, const SavedState *st)
{
    const FmuSnapshot *s = &st->s;
    const char *why = NULL;
    int k;
    if ((unsigned)s->phase > (unsigned)FMU_PH_ERROR) {
        why = "phase out of range";
    } else if (!is_flag(s->initialized) || !is_flag(s->finished) ||
               !is_flag(s->start_time_set) || !is_flag(s->stop_time_defined)) {
        why = "a flag is neither 0 nor 1";
    } else if (!isfinite(s->t_start) || !isfinite(s->t_now) ||
               (s->stop_time_defined && !(s->t_stop >= s->t_start && isfinite(s->t_stop)))) {
        why = "a time is not finite or the stop time precedes the start";
    } else if ((s->phase == FMU_PH_STEP || s->phase == FMU_PH_TERMINATED) && !s->initialized) {
        why = "step mode without initialisation";
    } else if (s->initialized && (!(s->h > 0.0) || !isfinite(s->h) || !(s->t_now >= s->t_start)
                                  || (s->t_now - s->t_start) / s->h > MAX_INTERNAL_STEPS)) {
        why = "internal step or time out of range";
    }
    for (k = 0; why == NULL && k < MODEL_N_VARS; ++k) {
        const ModelVarInfo *vi = &MODEL_VARS[k];
        if (vi->type == MV_BOOLEAN && !is_flag(s->v.b[vi->index])) {
            why = "a Boolean value is neither 0 nor 1";
        } else if (s->initialized && vi->type == MV_REAL && is_computed(vi) &&
                   !isfinite(s->v.r[vi->index])) {
            why = "an output is not finite";
        }
    }
    if (why == NULL && s->initialized &&
        model_check_state((const unsigned char *)st + sizeof(SavedState), &s->v) != 0) {
        why = "the model's own state is inconsistent";
    }
    if (why != NULL) {
        fmu_log_error(c, "%s: corrupt FMU state (%s); not accepted", fn, why);
        return 0;
    }
    return 1;
}

/* Serialised layout: the flavour's magic text (with its NUL), the GUID (with its NUL),
 * for FMI 2.0 the byte count of the saved state as 8 little-endian bytes, then the saved
 * state bytes. The state bytes are in this platform's layout (a state is only restored by
 * the same binary, which the GUID check enforces). */
static size_t header_size(const FmuCore *c)
{
    return strlen(c->fl->serial_magic) + 1 + sizeof MODEL_GUID +
           (c->fl->serial_length_field ? 8u : 0u);
}

FmuStatus fmu_get_state(FmuCore *c, const char *fn, void **state)
{
    SavedState *st;
    if (!fmu_allowed(c, fn, FMU_M_ANY) || state == NULL) {
        return FMU_ERROR;
    }
    st = (SavedState *)*state;
    if (st == NULL) {
        st = (SavedState *)c->fl->alloc(c, saved_size(c));
        if (st == NULL) {
            fmu_log_error(c, "%s: out of memory", fn);
            return FMU_ERROR;
        }
    } else if (!is_own_state(c, st)) {
        fmu_log_error(c, "%s: the state to overwrite was not made by this FMU", fn);
        return FMU_ERROR;
    }
    st->magic = c->fl->state_magic;
    st->s = c->s;
    st->core_size = c->model_size;
    memcpy((unsigned char *)st + sizeof(SavedState), c->model, c->model_size);
    *state = st;
    return FMU_OK;
}

FmuStatus fmu_set_state(FmuCore *c, const char *fn, const void *state)
{
    const SavedState *st = (const SavedState *)state;
    if (!fmu_allowed(c, fn, FMU_M_ANY)) {
        return FMU_ERROR;
    }
    if (!is_own_state(c, st)) {
        fmu_log_error(c, "%s: not a state of this FMU", fn);
        return FMU_ERROR;
    }
    if (!state_valid(c, fn, st)) {
        return FMU_ERROR;
    }
    c->s = st->s;
    memcpy(c->model, (const unsigned char *)st + sizeof(SavedState), c->model_size);
    return FMU_OK;
}

FmuStatus fmu_serialized_size(FmuCore *c, const char *fn, size_t *size)
{
    if (!fmu_allowed(c, fn, FMU_M_ANY) || size == NULL) {
        return FMU_ERROR;
    }
    *size = header_size(c) + saved_size(c);
    return FMU_OK;
}

FmuStatus fmu_serialize(FmuCore *c, const char *fn, const void *state, void *bytes,
                        size_t size)
{
    const SavedState *st = (const SavedState *)state;
    unsigned char *p = (unsigned char *)bytes;
    size_t magic = strlen(c != NULL ? c->fl->serial_magic : "") + 1;
    int k;
    if (!fmu_allowed(c, fn, FMU_M_ANY)) {
        return FMU_ERROR;
    }
    if (!is_own_state(c, st)) {
        fmu_log_error(c, "%s: not a state of this FMU", fn);
        return FMU_ERROR;
    }
    if (p == NULL || size < header_size(c) + saved_size(c)) {
        fmu_log_error(c, "%s: buffer of %lu bytes, %lu needed", fn, (unsigned long)size,
                      (unsigned long)(header_size(c) + saved_size(c)));
        return FMU_ERROR;
    }
    memcpy(p, c->fl->serial_magic, magic);
    p += magic;
    memcpy(p, MODEL_GUID, sizeof MODEL_GUID);
    p += sizeof MODEL_GUID;
    if (c->fl->serial_length_field) {
        unsigned long long n = (unsigned long long)saved_size(c);
        for (k = 0; k < 8; ++k) {
            *p++ = (unsigned char)((n >> (8 * k)) & 0xFFu);
        }
    }
    memcpy(p, st, saved_size(c));
    return FMU_OK;
}

FmuStatus fmu_deserialize(FmuCore *c, const char *fn, const void *bytes, size_t size,
                          void **state)
{
    const unsigned char *p = (const unsigned char *)bytes;
    size_t magic = strlen(c != NULL ? c->fl->serial_magic : "") + 1;
    SavedState *st;
    int k;
    if (!fmu_allowed(c, fn, FMU_M_ANY) || state == NULL) {
        return FMU_ERROR;
    }
    if (p == NULL || size != header_size(c) + saved_size(c) ||
        memcmp(p, c->fl->serial_magic, magic) != 0 ||
        memcmp(p + magic, MODEL_GUID, sizeof MODEL_GUID) != 0) {
        fmu_log_error(c, "%s: the bytes are not a state of this FMU", fn);
        return FMU_ERROR;
    }
    p += magic + sizeof MODEL_GUID;
    if (c->fl->serial_length_field) {
        unsigned long long n = 0;
        for (k = 0; k < 8; ++k) {
            n |= (unsigned long long)p[k] << (8 * k);
        }
        p += 8;
        if (n != (unsigned long long)saved_size(c)) {
            fmu_log_error(c, "%s: size mismatch", fn);
            return FMU_ERROR;
        }
    }
    /* checked in a fresh copy first: a corrupt state never overwrites the caller's */
    st = (SavedState *)c->fl->alloc(c, saved_size(c));
    if (st == NULL) {
        fmu_log_error(c, "%s: out of memory", fn);
        return FMU_ERROR;
    }
    memcpy(st, p, saved_size(c));
    if (!is_own_state(c, st) || !state_valid(c, fn, st)) {
        fmu_log_error(c, "%s: corrupt state", fn);
        c->fl->release(c, st);
        return FMU_ERROR;
    }
    if (*state != NULL) {
        if (!is_own_state(c, (const SavedState *)*state)) {
            fmu_log_error(c, "%s: the state to overwrite was not made by this FMU", fn);
            c->fl->release(c, st);
            return FMU_ERROR;
        }
        memcpy(*state, st, saved_size(c));
        c->fl->release(c, st);
        return FMU_OK;
    }
    *state = st;
    return FMU_OK;
}
