/*
 * fmi2_cs.c -- a generic FMI 2.0 Co-Simulation layer around a model core (model_api.h).
 *
 * Every fmi2 function a co-simulation FMU must export is implemented here. All data is
 * instance-local (no globals), so several instances in one process are independent.
 * The instance's whole simulation state (FMI phase, time as a count of internal steps,
 * variable values and the core's private state) is plain data, which makes FMU state
 * get/set a copy and serialisation a byte dump with a small header.
 *
 * Time: the layer keeps t = t_start + n_steps * h where h is the core's fixed internal
 * step, so time never drifts however many communication steps are taken. A communication
 * step must be a whole multiple of h (to a relative 1e-9) and start at the FMU's current
 * time; otherwise fmi2DoStep refuses it with fmi2Error and a logged message.
 *
 * Only libc and libm. C99.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_api.h"

#ifndef MODEL_GUID
#error "model_vars.h must define MODEL_GUID"
#endif

typedef enum {
    PH_INSTANTIATED = 0,
    PH_INITIALIZATION = 1,
    PH_STEP_COMPLETE = 2,
    PH_TERMINATED = 3,
    PH_ERROR = 4
} Phase;

/* Everything a FMU state must capture. Plain data only. */
typedef struct {
    Phase phase;
    int initialized;      /* model_initialize succeeded with the current parameters */
    int finished;         /* the core ended the run (MODEL_FINISHED) */
    int start_time_set;
    int stop_time_defined;
    double t_start;
    double t_stop;
    double h;             /* internal step of the core, fixed at initialisation */
    long long n_steps;    /* internal steps taken since t_start */
    ModelValues v;
} Snapshot;

typedef struct {
    Snapshot s;
    void *core;           /* model_state_size() bytes */
    size_t core_size;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging_on;
    int log_error_on;
    int log_warning_on;
    int log_calls_on;
} Instance;

/* A saved FMU state: the snapshot followed by the core bytes. */
typedef struct {
    unsigned magic;
    Snapshot s;
    size_t core_size;
    /* core bytes follow */
} SavedState;

#define STATE_MAGIC 0x41554C53u /* "AULS" */
#define SERIAL_MAGIC "auvlab-fmu-state-v1"

/* ------------------------------------------------------------------------------------ */
/* logging                                                                              */
/* ------------------------------------------------------------------------------------ */

/* Format the message, double every '%' (the environment treats it as a format string),
 * and hand it to the logger callback. */
static void vlog(const Instance *inst, fmi2Status status, const char *category,
                 const char *fmt, va_list ap)
{
    char raw[1024];
    char esc[2048];
    size_t i, j = 0;
    if (inst == NULL || inst->cb.logger == NULL) {
        return;
    }
    vsnprintf(raw, sizeof raw, fmt, ap);
    for (i = 0; raw[i] != '\0' && j + 2 < sizeof esc; ++i) {
        if (raw[i] == '%') {
            esc[j++] = '%';
        }
        esc[j++] = raw[i];
    }
    esc[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, esc);
}

MODEL_PRINTF(2, 3)
static void log_error(const Instance *inst, const char *fmt, ...)
{
    va_list ap;
    if (inst == NULL || !inst->log_error_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

MODEL_PRINTF(2, 3)
static void log_warning(const Instance *inst, const char *fmt, ...)
{
    va_list ap;
    if (inst == NULL || !inst->log_warning_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi2Warning, "logStatusWarning", fmt, ap);
    va_end(ap);
}

MODEL_PRINTF(2, 3)
static void log_call(const Instance *inst, const char *fmt, ...)
{
    va_list ap;
    if (inst == NULL || !inst->logging_on || !inst->log_calls_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi2OK, "logCalls", fmt, ap);
    va_end(ap);
}

void model_log_error(void *log, const char *fmt, ...)
{
    const Instance *inst = (const Instance *)log;
    va_list ap;
    if (inst == NULL || !inst->log_error_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
}

void model_log_debug(void *log, const char *fmt, ...)
{
    const Instance *inst = (const Instance *)log;
    va_list ap;
    if (inst == NULL || !inst->logging_on || !inst->log_calls_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi2OK, "logCalls", fmt, ap);
    va_end(ap);
}

/* ------------------------------------------------------------------------------------ */
/* helpers                                                                              */
/* ------------------------------------------------------------------------------------ */

static const char *phase_name(Phase p)
{
    switch (p) {
    case PH_INSTANTIATED: return "instantiated";
    case PH_INITIALIZATION: return "initialization mode";
    case PH_STEP_COMPLETE: return "step complete";
    case PH_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* Check that `c` is an instance and that the call is allowed in its phase
 * (mask: bit p set = allowed in phase p). */
static int allowed(Instance *inst, const char *fn, unsigned mask)
{
    if (inst == NULL) {
        return 0;
    }
    if (!(mask & (1u << inst->s.phase))) {
        log_error(inst, "%s: not allowed in phase '%s'", fn, phase_name(inst->s.phase));
        return 0;
    }
    log_call(inst, "%s", fn);
    return 1;
}

#define M_INST (1u << PH_INSTANTIATED)
#define M_INIT (1u << PH_INITIALIZATION)
#define M_STEP (1u << PH_STEP_COMPLETE)
#define M_TERM (1u << PH_TERMINATED)
#define M_ERR (1u << PH_ERROR)
#define M_ANY (M_INST | M_INIT | M_STEP | M_TERM | M_ERR)

static void set_start_values(Instance *inst)
{
    int k;
    memset(&inst->s.v, 0, sizeof inst->s.v);
    for (k = 0; k < MODEL_N_VARS; ++k) {
        const ModelVarInfo *vi = &MODEL_VARS[k];
        if (!vi->has_start) {
            continue;
        }
        switch (vi->type) {
        case MV_REAL: inst->s.v.r[vi->index] = vi->start; break;
        case MV_INTEGER: inst->s.v.i[vi->index] = (int)vi->start; break;
        case MV_BOOLEAN: inst->s.v.b[vi->index] = vi->start != 0.0; break;
        }
    }
}

static void reset_instance(Instance *inst)
{
    memset(&inst->s, 0, sizeof inst->s);
    memset(inst->core, 0, inst->core_size);
    inst->s.phase = PH_INSTANTIATED;
    set_start_values(inst);
}

static double current_time(const Instance *inst)
{
    return inst->s.t_start + (double)inst->s.n_steps * inst->s.h;
}

/* Run the core's initialisation if the parameters changed since the last one. */
static fmi2Status ensure_initialized(Instance *inst, const char *fn)
{
    double h;
    if (inst->s.initialized) {
        return fmi2OK;
    }
    if (model_initialize(inst->core, &inst->s.v, inst) != 0) {
        log_error(inst, "%s: the model rejected its parameters (see the message above)", fn);
        return fmi2Error;
    }
    h = model_internal_step(&inst->s.v);
    if (!(h > 0.0) || !isfinite(h)) {
        log_error(inst, "%s: internal step %g is not a finite positive number", fn, h);
        return fmi2Error;
    }
    inst->s.h = h;
    inst->s.n_steps = 0;
    inst->s.initialized = 1;
    return fmi2OK;
}

/* Look up a value reference of the given type; NULL (and a logged error) if invalid. */
static const ModelVarInfo *lookup(Instance *inst, const char *fn, fmi2ValueReference vr,
                                  ModelVarType type)
{
    static const char *names[] = {"Real", "Integer", "Boolean"};
    if (vr >= (fmi2ValueReference)MODEL_N_VARS || MODEL_VARS[vr].type != type) {
        log_error(inst, "%s: %u is not the value reference of a %s variable", fn,
                  (unsigned)vr, names[type]);
        return NULL;
    }
    return &MODEL_VARS[vr];
}

/* May variable vi be set now? Logs the reason if not. */
static int settable(Instance *inst, const char *fn, const ModelVarInfo *vi)
{
    Phase p = inst->s.phase;
    if (vi->causality == MC_INPUT) {
        if (p == PH_INSTANTIATED || p == PH_INITIALIZATION || p == PH_STEP_COMPLETE) {
            return 1;
        }
    } else if (vi->causality == MC_PARAMETER && vi->variability != MVAR_CONSTANT) {
        if (p == PH_INSTANTIATED || p == PH_INITIALIZATION) {
            return 1;
        }
        if (vi->variability == MVAR_TUNABLE && p == PH_STEP_COMPLETE) {
            return 1;
        }
    }
    log_error(inst, "%s: variable '%s' cannot be set in phase '%s'", fn, vi->name,
              phase_name(p));
    return 0;
}

/* Getting outputs in initialisation mode computes them first. */
static fmi2Status prepare_get(Instance *inst, const char *fn, size_t nvr)
{
    if (nvr > 0 && inst->s.phase == PH_INITIALIZATION) {
        fmi2Status st = ensure_initialized(inst, fn);
        if (st != fmi2OK) {
            inst->s.phase = PH_ERROR;
        }
        return st;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* inquiry, logging, instantiation                                                      */
/* ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (!allowed(inst, "fmi2SetDebugLogging", M_ANY)) {
        return fmi2Error;
    }
    inst->logging_on = loggingOn != 0;
    if (nCategories == 0) {
        inst->log_calls_on = loggingOn != 0;
        inst->log_warning_on = 1;
        inst->log_error_on = 1;
        return fmi2OK;
    }
    inst->log_calls_on = 0;
    inst->log_warning_on = 0;
    inst->log_error_on = 0;
    for (k = 0; k < nCategories; ++k) {
        const char *cat = categories[k];
        if (cat == NULL) {
            continue;
        }
        if (strcmp(cat, "logCalls") == 0) {
            inst->log_calls_on = loggingOn != 0;
        } else if (strcmp(cat, "logStatusWarning") == 0) {
            inst->log_warning_on = loggingOn != 0;
        } else if (strcmp(cat, "logStatusError") == 0) {
            inst->log_error_on = loggingOn != 0;
        } else if (strcmp(cat, "logAll") == 0) {
            inst->log_calls_on = inst->log_warning_on = inst->log_error_on = loggingOn != 0;
        } else {
            inst->log_error_on = 1;
            log_error(inst, "fmi2SetDebugLogging: unknown log category '%s'", cat);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *inst;
    Instance tmp;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL ||
        functions->freeMemory == NULL) {
        return NULL;
    }
    /* a temporary instance, only to log through the caller's logger before allocation */
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.log_error_on = 1;
    snprintf(tmp.name, sizeof tmp.name, "%s", instanceName ? instanceName : "?");
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_error(&tmp, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_error(&tmp, "fmi2Instantiate: this FMU supports co-simulation only");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        log_error(&tmp, "fmi2Instantiate: GUID '%s' does not match the FMU's '%s'",
                  fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        log_error(&tmp, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    inst->cb = *functions;
    memcpy(inst->name, tmp.name, sizeof inst->name);
    inst->logging_on = loggingOn != 0;
    inst->log_calls_on = loggingOn != 0;
    inst->log_error_on = 1;
    inst->log_warning_on = 1;
    inst->core_size = model_state_size();
    inst->core = functions->allocateMemory(1, inst->core_size > 0 ? inst->core_size : 1);
    if (inst->core == NULL) {
        log_error(&tmp, "fmi2Instantiate: out of memory");
        functions->freeMemory(inst);
        return NULL;
    }
    reset_instance(inst);
    log_call(inst, "fmi2Instantiate: GUID %s", MODEL_GUID);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    fmi2CallbackFreeMemory release;
    if (inst == NULL) {
        return;
    }
    log_call(inst, "fmi2FreeInstance");
    release = inst->cb.freeMemory;
    release(inst->core);
    release(inst);
}

/* ------------------------------------------------------------------------------------ */
/* initialisation, termination, reset                                                   */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SetupExperiment", M_INST)) {
        return fmi2Error;
    }
    if (toleranceDefined) {
        log_warning(inst, "fmi2SetupExperiment: tolerance %g ignored (fixed-step model)",
                    tolerance);
    }
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        log_error(inst, "fmi2SetupExperiment: start time %g / stop time %g not valid",
                  startTime, stopTime);
        return fmi2Error;
    }
    inst->s.t_start = startTime;
    inst->s.start_time_set = 1;
    inst->s.stop_time_defined = stopTimeDefined != 0;
    inst->s.t_stop = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", M_INST)) {
        return fmi2Error;
    }
    inst->s.phase = PH_INITIALIZATION;
    inst->s.initialized = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    fmi2Status st;
    if (!allowed(inst, "fmi2ExitInitializationMode", M_INIT)) {
        return fmi2Error;
    }
    st = ensure_initialized(inst, "fmi2ExitInitializationMode");
    if (st != fmi2OK) {
        inst->s.phase = PH_ERROR;
        return st;
    }
    inst->s.phase = PH_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Terminate", M_STEP)) {
        return fmi2Error;
    }
    inst->s.phase = PH_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Reset", M_ANY)) {
        return fmi2Error;
    }
    reset_instance(inst);
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* getting and setting values                                                           */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (inst == NULL || (nvr > 0 && (vr == NULL || value == NULL))) {
        return fmi2Error;
    }
    log_call(inst, "fmi2GetReal");
    if (prepare_get(inst, "fmi2GetReal", nvr) != fmi2OK) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2GetReal", vr[k], MV_REAL);
        if (vi == NULL) {
            return fmi2Error;
        }
        value[k] = inst->s.v.r[vi->index];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (inst == NULL || (nvr > 0 && (vr == NULL || value == NULL))) {
        return fmi2Error;
    }
    log_call(inst, "fmi2GetInteger");
    if (prepare_get(inst, "fmi2GetInteger", nvr) != fmi2OK) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2GetInteger", vr[k], MV_INTEGER);
        if (vi == NULL) {
            return fmi2Error;
        }
        value[k] = inst->s.v.i[vi->index];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (inst == NULL || (nvr > 0 && (vr == NULL || value == NULL))) {
        return fmi2Error;
    }
    log_call(inst, "fmi2GetBoolean");
    if (prepare_get(inst, "fmi2GetBoolean", nvr) != fmi2OK) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2GetBoolean", vr[k], MV_BOOLEAN);
        if (vi == NULL) {
            return fmi2Error;
        }
        value[k] = inst->s.v.b[vi->index] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    Instance *inst = (Instance *)c;
    (void)value;
    if (inst == NULL) {
        return fmi2Error;
    }
    if (nvr > 0) {
        log_error(inst, "fmi2GetString: this FMU has no String variables (value reference %u)",
                  vr ? (unsigned)vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (!allowed(inst, "fmi2SetReal", M_INST | M_INIT | M_STEP)) {
        return fmi2Error;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2SetReal", vr[k], MV_REAL);
        if (vi == NULL || !settable(inst, "fmi2SetReal", vi)) {
            return fmi2Error;
        }
        inst->s.v.r[vi->index] = value[k];
        if (vi->causality == MC_PARAMETER && inst->s.phase != PH_STEP_COMPLETE) {
            inst->s.initialized = 0;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (!allowed(inst, "fmi2SetInteger", M_INST | M_INIT | M_STEP)) {
        return fmi2Error;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2SetInteger", vr[k], MV_INTEGER);
        if (vi == NULL || !settable(inst, "fmi2SetInteger", vi)) {
            return fmi2Error;
        }
        inst->s.v.i[vi->index] = value[k];
        if (vi->causality == MC_PARAMETER && inst->s.phase != PH_STEP_COMPLETE) {
            inst->s.initialized = 0;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t k;
    if (!allowed(inst, "fmi2SetBoolean", M_INST | M_INIT | M_STEP)) {
        return fmi2Error;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi2SetBoolean", vr[k], MV_BOOLEAN);
        if (vi == NULL || !settable(inst, "fmi2SetBoolean", vi)) {
            return fmi2Error;
        }
        inst->s.v.b[vi->index] = value[k] != fmi2False;
        if (vi->causality == MC_PARAMETER && inst->s.phase != PH_STEP_COMPLETE) {
            inst->s.initialized = 0;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Instance *inst = (Instance *)c;
    (void)value;
    if (inst == NULL) {
        return fmi2Error;
    }
    if (nvr > 0) {
        log_error(inst, "fmi2SetString: this FMU has no String variables (value reference %u)",
                  vr ? (unsigned)vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* FMU state                                                                            */
/* ------------------------------------------------------------------------------------ */

static size_t saved_size(const Instance *inst)
{
    return sizeof(SavedState) + inst->core_size;
}

static void save_into(const Instance *inst, SavedState *st)
{
    st->magic = STATE_MAGIC;
    st->s = inst->s;
    st->core_size = inst->core_size;
    memcpy((unsigned char *)st + sizeof(SavedState), inst->core, inst->core_size);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    SavedState *st;
    if (!allowed(inst, "fmi2GetFMUstate", M_ANY) || FMUstate == NULL) {
        return fmi2Error;
    }
    st = (SavedState *)*FMUstate;
    if (st == NULL) {
        st = (SavedState *)inst->cb.allocateMemory(1, saved_size(inst));
        if (st == NULL) {
            log_error(inst, "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
    } else if (st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi2GetFMUstate: the state to overwrite was not made by this FMU");
        return fmi2Error;
    }
    save_into(inst, st);
    *FMUstate = st;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *inst = (Instance *)c;
    const SavedState *st = (const SavedState *)FMUstate;
    if (!allowed(inst, "fmi2SetFMUstate", M_ANY)) {
        return fmi2Error;
    }
    if (st == NULL || st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi2SetFMUstate: not a state of this FMU");
        return fmi2Error;
    }
    inst->s = st->s;
    memcpy(inst->core, (const unsigned char *)st + sizeof(SavedState), inst->core_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || FMUstate == NULL) {
        return fmi2Error;
    }
    log_call(inst, "fmi2FreeFMUstate");
    if (*FMUstate != NULL) {
        inst->cb.freeMemory(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

/* Serialised layout: the text SERIAL_MAGIC (with its NUL), the GUID (with its NUL), the
 * byte count of the saved state as 8 little-endian bytes, then the saved state bytes. The
 * state bytes are in this platform's layout (a state is only restored by the same binary,
 * which the GUID check enforces). */
static size_t serial_size(const Instance *inst)
{
    return sizeof SERIAL_MAGIC + sizeof MODEL_GUID + 8 + saved_size(inst);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2SerializedFMUstateSize", M_ANY) || size == NULL) {
        return fmi2Error;
    }
    (void)FMUstate;
    *size = serial_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)c;
    const SavedState *st = (const SavedState *)FMUstate;
    unsigned char *p = (unsigned char *)serializedState;
    unsigned long long n;
    int k;
    if (!allowed(inst, "fmi2SerializeFMUstate", M_ANY)) {
        return fmi2Error;
    }
    if (st == NULL || st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi2SerializeFMUstate: not a state of this FMU");
        return fmi2Error;
    }
    if (serializedState == NULL || size < serial_size(inst)) {
        log_error(inst, "fmi2SerializeFMUstate: buffer of %lu bytes, %lu needed",
                  (unsigned long)size, (unsigned long)serial_size(inst));
        return fmi2Error;
    }
    memcpy(p, SERIAL_MAGIC, sizeof SERIAL_MAGIC);
    p += sizeof SERIAL_MAGIC;
    memcpy(p, MODEL_GUID, sizeof MODEL_GUID);
    p += sizeof MODEL_GUID;
    n = (unsigned long long)saved_size(inst);
    for (k = 0; k < 8; ++k) {
        *p++ = (unsigned char)((n >> (8 * k)) & 0xFFu);
    }
    memcpy(p, st, saved_size(inst));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    const unsigned char *p = (const unsigned char *)serializedState;
    unsigned long long n = 0;
    SavedState *st;
    int k;
    if (!allowed(inst, "fmi2DeSerializeFMUstate", M_ANY) || FMUstate == NULL) {
        return fmi2Error;
    }
    if (p == NULL || size != serial_size(inst) ||
        memcmp(p, SERIAL_MAGIC, sizeof SERIAL_MAGIC) != 0 ||
        memcmp(p + sizeof SERIAL_MAGIC, MODEL_GUID, sizeof MODEL_GUID) != 0) {
        log_error(inst, "fmi2DeSerializeFMUstate: the bytes are not a state of this FMU");
        return fmi2Error;
    }
    p += sizeof SERIAL_MAGIC + sizeof MODEL_GUID;
    for (k = 0; k < 8; ++k) {
        n |= (unsigned long long)p[k] << (8 * k);
    }
    p += 8;
    if (n != (unsigned long long)saved_size(inst)) {
        log_error(inst, "fmi2DeSerializeFMUstate: size mismatch");
        return fmi2Error;
    }
    st = (SavedState *)*FMUstate;
    if (st == NULL) {
        st = (SavedState *)inst->cb.allocateMemory(1, saved_size(inst));
        if (st == NULL) {
            log_error(inst, "fmi2DeSerializeFMUstate: out of memory");
            return fmi2Error;
        }
    }
    memcpy(st, p, saved_size(inst));
    if (st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi2DeSerializeFMUstate: corrupt state");
        if (*FMUstate == NULL) {
            inst->cb.freeMemory(st);
        }
        return fmi2Error;
    }
    *FMUstate = st;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    Instance *inst = (Instance *)c;
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    log_error(inst, "fmi2GetDirectionalDerivative: not provided by this FMU "
                    "(providesDirectionalDerivative=false)");
    return fmi2Error;
}

/* ------------------------------------------------------------------------------------ */
/* co-simulation                                                                        */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    (void)vr;
    (void)order;
    (void)value;
    if (inst == NULL) {
        return fmi2Error;
    }
    if (nvr == 0) {
        return fmi2OK;
    }
    log_error(inst, "fmi2SetRealInputDerivatives: inputs are held over a communication step "
                    "(canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    (void)vr;
    (void)order;
    (void)value;
    if (inst == NULL) {
        return fmi2Error;
    }
    if (nvr == 0) {
        return fmi2OK;
    }
    log_error(inst, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    double t_now, ratio, tol;
    long long n, k;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi2DoStep", M_STEP)) {
        return fmi2Error;
    }
    t_now = current_time(inst);
    tol = 1e-9 * (fabs(t_now) > inst->s.h ? fabs(t_now) : inst->s.h);
    if (!isfinite(currentCommunicationPoint) || fabs(currentCommunicationPoint - t_now) > tol) {
        log_error(inst, "fmi2DoStep: currentCommunicationPoint %.17g is not the FMU's time %.17g",
                  currentCommunicationPoint, t_now);
        return fmi2Error;
    }
    if (!(communicationStepSize >= 0.0) || !isfinite(communicationStepSize)) {
        log_error(inst, "fmi2DoStep: communicationStepSize %g must be >= 0",
                  communicationStepSize);
        return fmi2Error;
    }
    ratio = communicationStepSize / inst->s.h;
    n = llround(ratio);
    if (fabs(ratio - (double)n) > 1e-9 * (ratio > 1.0 ? ratio : 1.0)) {
        log_error(inst, "fmi2DoStep: communicationStepSize %.17g is not a whole multiple of the "
                        "internal step %.17g; use a multiple of it (output interval)",
                  communicationStepSize, inst->s.h);
        return fmi2Error;
    }
    if (inst->s.stop_time_defined) {
        double t_end = inst->s.t_start + (double)(inst->s.n_steps + n) * inst->s.h;
        if (t_end > inst->s.t_stop + 1e-9 * (fabs(inst->s.t_stop) > 1.0 ? fabs(inst->s.t_stop)
                                                                          : 1.0)) {
            log_error(inst, "fmi2DoStep: the step to %.17g goes past the stop time %.17g",
                      t_end, inst->s.t_stop);
            return fmi2Error;
        }
    }
    if (inst->s.finished) {
        log_warning(inst, "fmi2DoStep: the run ended at t = %.17g; nothing more to simulate",
                    t_now);
        return fmi2Discard;
    }
    for (k = 0; k < n; ++k) {
        int rc = model_do_step(inst->core, &inst->s.v, current_time(inst), inst);
        if (rc != 0 && rc != MODEL_FINISHED && rc != MODEL_STOPPED) {
            log_error(inst, "fmi2DoStep: the model failed at t = %.17g", current_time(inst));
            inst->s.phase = PH_ERROR;
            return fmi2Error;
        }
        if (rc != MODEL_STOPPED) {
            inst->s.n_steps += 1;
        }
        if (rc != 0) {
            /* the master reads fmi2Terminated = true and stops at lastSuccessfulTime */
            inst->s.finished = 1;
            log_call(inst, "fmi2DoStep: the model ended the run at t = %.17g",
                     current_time(inst));
            return fmi2Discard;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    log_error(inst, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending in this FMU");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2DoStepStatus) {
        *value = inst->s.phase == PH_ERROR ? fmi2Error : fmi2OK;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = current_time(inst);
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    if (c == NULL || value == NULL) {
        return fmi2Error;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (c == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2Terminated) {
        *value = ((Instance *)c)->s.finished ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2PendingStatus) {
        *value = "no asynchronous step is pending";
        return fmi2OK;
    }
    return fmi2Discard;
}
