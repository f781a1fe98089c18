/*
 * fmi3_cs.c -- the FMI 3.0 Co-Simulation layer around the same model cores as fmi2_cs.c
 * (model_api.h). Variables: Real -> Float64, Integer -> Int32, Boolean -> Boolean, plus
 * the independent variable `time` (value reference MODEL_N_VARS).
 *
 * Every fmi3 function is exported (the standard requires all of them); those of Model
 * Exchange, Scheduled Execution, clocks, event mode and derivatives return fmi3Error with
 * a logged message. All data is instance-local; instances use calloc/free (FMI 3.0 has
 * no memory callbacks). Time is t_start + n_steps * h as in the FMI 2.0 layer, and a
 * communication step must be a whole multiple of the internal step h.
 *
 * End of run: when the core reports MODEL_FINISHED (step taken) or MODEL_STOPPED (step
 * not taken), fmi3DoStep sets *terminateSimulation = true and *lastSuccessfulTime to the
 * time of the last valid outputs.
 *
 * Only libc and libm. C99.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model_api.h"

#define TIME_VR ((fmi3ValueReference)MODEL_N_VARS)

typedef enum {
    PH_INSTANTIATED = 0,
    PH_INITIALIZATION = 1,
    PH_STEP = 2,
    PH_TERMINATED = 3,
    PH_ERROR = 4
} Phase;

typedef struct {
    Phase phase;
    int initialized;
    int finished;
    int stop_time_defined;
    double t_start;
    double t_stop;
    double h;
    long long n_steps;
    ModelValues v;
} Snapshot;

typedef struct {
    Snapshot s;
    void *core;
    size_t core_size;
    fmi3LogMessageCallback log_cb;
    fmi3InstanceEnvironment env;
    char name[128];
    int logging_on;
} Instance;

typedef struct {
    unsigned magic;
    Snapshot s;
    size_t core_size;
} SavedState;

#define STATE_MAGIC 0x41554C33u /* "AUL3" */
#define SERIAL_MAGIC "auvlab-fmu3-state-v1"

/* ------------------------------------------------------------------------------------ */
/* logging                                                                              */
/* ------------------------------------------------------------------------------------ */

static void vlog(const Instance *inst, fmi3Status status, const char *category,
                 const char *fmt, va_list ap)
{
    char buf[1024];
    if (inst == NULL || inst->log_cb == NULL) {
        return;
    }
    vsnprintf(buf, sizeof buf, fmt, ap);
    inst->log_cb(inst->env, status, category, buf);
}

MODEL_PRINTF(2, 3)
static void log_error(const Instance *inst, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(inst, fmi3Error, "logStatusError", fmt, ap);
    va_end(ap);
}

MODEL_PRINTF(2, 3)
static void log_call(const Instance *inst, const char *fmt, ...)
{
    va_list ap;
    if (inst == NULL || !inst->logging_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi3OK, "logCalls", fmt, ap);
    va_end(ap);
}

void model_log_error(void *log, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog((const Instance *)log, fmi3Error, "logStatusError", fmt, ap);
    va_end(ap);
}

void model_log_debug(void *log, const char *fmt, ...)
{
    const Instance *inst = (const Instance *)log;
    va_list ap;
    if (inst == NULL || !inst->logging_on) {
        return;
    }
    va_start(ap, fmt);
    vlog(inst, fmi3OK, "logCalls", fmt, ap);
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
    case PH_STEP: return "step mode";
    case PH_TERMINATED: return "terminated";
    default: return "error";
    }
}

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
#define M_STEP (1u << PH_STEP)
#define M_TERM (1u << PH_TERMINATED)
#define M_ERR (1u << PH_ERROR)
#define M_ANY (M_INST | M_INIT | M_STEP | M_TERM | M_ERR)

static void reset_instance(Instance *inst)
{
    int k;
    memset(&inst->s, 0, sizeof inst->s);
    memset(inst->core, 0, inst->core_size);
    inst->s.phase = PH_INSTANTIATED;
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

static double current_time(const Instance *inst)
{
    return inst->s.t_start + (double)inst->s.n_steps * inst->s.h;
}

static fmi3Status ensure_initialized(Instance *inst, const char *fn)
{
    double h;
    if (inst->s.initialized) {
        return fmi3OK;
    }
    if (model_initialize(inst->core, &inst->s.v, inst) != 0) {
        log_error(inst, "%s: the model rejected its parameters (see the message above)", fn);
        return fmi3Error;
    }
    h = model_internal_step(&inst->s.v);
    if (!(h > 0.0) || !isfinite(h)) {
        log_error(inst, "%s: internal step %g is not a finite positive number", fn, h);
        return fmi3Error;
    }
    inst->s.h = h;
    inst->s.n_steps = 0;
    inst->s.initialized = 1;
    return fmi3OK;
}

static const ModelVarInfo *lookup(Instance *inst, const char *fn, fmi3ValueReference vr,
                                  ModelVarType type)
{
    static const char *names[] = {"Float64", "Int32", "Boolean"};
    if (vr >= (fmi3ValueReference)MODEL_N_VARS || MODEL_VARS[vr].type != type) {
        log_error(inst, "%s: %u is not the value reference of a %s variable", fn,
                  (unsigned)vr, names[type]);
        return NULL;
    }
    return &MODEL_VARS[vr];
}

static int settable(Instance *inst, const char *fn, const ModelVarInfo *vi)
{
    Phase p = inst->s.phase;
    if (vi->causality == MC_INPUT && (p == PH_INSTANTIATED || p == PH_INITIALIZATION ||
                                      p == PH_STEP)) {
        return 1;
    }
    if (vi->causality == MC_PARAMETER && vi->variability != MVAR_CONSTANT &&
        (p == PH_INSTANTIATED || p == PH_INITIALIZATION)) {
        return 1;
    }
    log_error(inst, "%s: variable '%s' cannot be set in phase '%s'", fn, vi->name,
              phase_name(p));
    return 0;
}

static fmi3Status prepare_get(Instance *inst, const char *fn, size_t nvr)
{
    if (nvr > 0 && inst->s.phase == PH_INITIALIZATION) {
        fmi3Status st = ensure_initialized(inst, fn);
        if (st != fmi3OK) {
            inst->s.phase = PH_ERROR;
        }
        return st;
    }
    return fmi3OK;
}

static fmi3Status not_supported(fmi3Instance instance, const char *fn)
{
    log_error((Instance *)instance, "%s: not supported by this co-simulation FMU", fn);
    return fmi3Error;
}

/* ------------------------------------------------------------------------------------ */
/* inquiry, logging, instantiation                                                      */
/* ------------------------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[])
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!allowed(inst, "fmi3SetDebugLogging", M_ANY)) {
        return fmi3Error;
    }
    for (k = 0; k < nCategories; ++k) {
        if (categories[k] == NULL || (strcmp(categories[k], "logCalls") != 0 &&
                                      strcmp(categories[k], "logStatusError") != 0)) {
            log_error(inst, "fmi3SetDebugLogging: unknown log category '%s'",
                      categories[k] ? categories[k] : "(null)");
            return fmi3Error;
        }
    }
    inst->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn;
    if (logMessage) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU supports co-simulation only");
    }
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only");
    }
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance tmp;
    Instance *inst;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    memset(&tmp, 0, sizeof tmp);
    tmp.log_cb = logMessage;
    tmp.env = instanceEnvironment;
    if (instanceName == NULL || instanceName[0] == '\0') {
        log_error(&tmp, "fmi3InstantiateCoSimulation: missing instance name");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL_GUID) != 0) {
        log_error(&tmp, "fmi3InstantiateCoSimulation: instantiation token '%s' does not "
                        "match the FMU's '%s'",
                  instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    if (eventModeUsed) {
        log_error(&tmp, "fmi3InstantiateCoSimulation: event mode is not supported "
                        "(hasEventMode=false)");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) {
        log_error(&tmp, "fmi3InstantiateCoSimulation: out of memory");
        return NULL;
    }
    inst->log_cb = logMessage;
    inst->env = instanceEnvironment;
    snprintf(inst->name, sizeof inst->name, "%s", instanceName);
    inst->logging_on = loggingOn ? 1 : 0;
    inst->core_size = model_state_size();
    inst->core = calloc(1, inst->core_size > 0 ? inst->core_size : 1);
    if (inst->core == NULL) {
        log_error(&tmp, "fmi3InstantiateCoSimulation: out of memory");
        free(inst);
        return NULL;
    }
    reset_instance(inst);
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL) {
        return;
    }
    free(inst->core);
    free(inst);
}

/* ------------------------------------------------------------------------------------ */
/* initialisation, termination, reset                                                   */
/* ------------------------------------------------------------------------------------ */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *inst = (Instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    if (!allowed(inst, "fmi3EnterInitializationMode", M_INST)) {
        return fmi3Error;
    }
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        log_error(inst, "fmi3EnterInitializationMode: start time %g / stop time %g not valid",
                  startTime, stopTime);
        return fmi3Error;
    }
    inst->s.t_start = startTime;
    inst->s.stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->s.t_stop = stopTimeDefined ? stopTime : 0.0;
    inst->s.phase = PH_INITIALIZATION;
    inst->s.initialized = 0;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3ExitInitializationMode", M_INIT)) {
        return fmi3Error;
    }
    if (ensure_initialized(inst, "fmi3ExitInitializationMode") != fmi3OK) {
        inst->s.phase = PH_ERROR;
        return fmi3Error;
    }
    inst->s.phase = PH_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return not_supported(instance, "fmi3EnterEventMode");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return not_supported(instance, "fmi3EnterStepMode (no event mode)");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3Terminate", M_STEP)) {
        return fmi3Error;
    }
    inst->s.phase = PH_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3Reset", M_ANY)) {
        return fmi3Error;
    }
    reset_instance(inst);
    return fmi3OK;
}

/* ------------------------------------------------------------------------------------ */
/* getting and setting values                                                           */
/* ------------------------------------------------------------------------------------ */

static int check_counts(Instance *inst, const char *fn, size_t nvr, size_t nv,
                        const void *vr, const void *values)
{
    if (inst == NULL) {
        return 0;
    }
    if (nvr != nv) {
        log_error(inst, "%s: %lu values for %lu scalar value references", fn,
                  (unsigned long)nv, (unsigned long)nvr);
        return 0;
    }
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        return 0;
    }
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3GetFloat64", nvr, nValues, vr, values) ||
        prepare_get(inst, "fmi3GetFloat64", nvr) != fmi3OK) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi;
        if (vr[k] == TIME_VR) {
            values[k] = inst->s.initialized ? current_time(inst) : inst->s.t_start;
            continue;
        }
        vi = lookup(inst, "fmi3GetFloat64", vr[k], MV_REAL);
        if (vi == NULL) {
            return fmi3Error;
        }
        values[k] = inst->s.v.r[vi->index];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3GetInt32", nvr, nValues, vr, values) ||
        prepare_get(inst, "fmi3GetInt32", nvr) != fmi3OK) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi3GetInt32", vr[k], MV_INTEGER);
        if (vi == NULL) {
            return fmi3Error;
        }
        values[k] = inst->s.v.i[vi->index];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3GetBoolean", nvr, nValues, vr, values) ||
        prepare_get(inst, "fmi3GetBoolean", nvr) != fmi3OK) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi3GetBoolean", vr[k], MV_BOOLEAN);
        if (vi == NULL) {
            return fmi3Error;
        }
        values[k] = inst->s.v.b[vi->index] ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3SetFloat64", nvr, nValues, vr, values) ||
        !allowed(inst, "fmi3SetFloat64", M_INST | M_INIT | M_STEP)) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi3SetFloat64", vr[k], MV_REAL);
        if (vi == NULL || !settable(inst, "fmi3SetFloat64", vi)) {
            return fmi3Error;
        }
        inst->s.v.r[vi->index] = values[k];
        if (vi->causality == MC_PARAMETER) {
            inst->s.initialized = 0;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3SetInt32", nvr, nValues, vr, values) ||
        !allowed(inst, "fmi3SetInt32", M_INST | M_INIT | M_STEP)) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi3SetInt32", vr[k], MV_INTEGER);
        if (vi == NULL || !settable(inst, "fmi3SetInt32", vi)) {
            return fmi3Error;
        }
        inst->s.v.i[vi->index] = values[k];
        if (vi->causality == MC_PARAMETER) {
            inst->s.initialized = 0;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t k;
    if (!check_counts(inst, "fmi3SetBoolean", nvr, nValues, vr, values) ||
        !allowed(inst, "fmi3SetBoolean", M_INST | M_INIT | M_STEP)) {
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const ModelVarInfo *vi = lookup(inst, "fmi3SetBoolean", vr[k], MV_BOOLEAN);
        if (vi == NULL || !settable(inst, "fmi3SetBoolean", vi)) {
            return fmi3Error;
        }
        inst->s.v.b[vi->index] = values[k] ? 1 : 0;
        if (vi->causality == MC_PARAMETER) {
            inst->s.initialized = 0;
        }
    }
    return fmi3OK;
}

/* the types this FMU has no variables of: any value reference is an error */
#define NO_VARIABLES(fn, ctype, qual)                                                      \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,         \
                  qual ctype values[], size_t nValues)                                      \
    {                                                                                       \
        (void)vr;                                                                           \
        (void)values;                                                                       \
        (void)nValues;                                                                      \
        if (nvr == 0) {                                                                     \
            return fmi3OK;                                                                  \
        }                                                                                   \
        log_error((Instance *)instance, "%s: this FMU has no variables of this type", #fn); \
        return fmi3Error;                                                                   \
    }

#define NOTHING
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, NOTHING)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, NOTHING)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, NOTHING)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, NOTHING)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, NOTHING)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, NOTHING)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, NOTHING)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, NOTHING)
NO_VARIABLES(fmi3GetString, fmi3String, NOTHING)
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return nvr == 0 ? fmi3OK : not_supported(instance, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return nvr == 0 ? fmi3OK : not_supported(instance, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)vr; (void)values;
    return nvr == 0 ? fmi3OK : not_supported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)vr; (void)values;
    return nvr == 0 ? fmi3OK : not_supported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return not_supported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return not_supported(instance, "fmi3GetVariableDependencies");
}

/* ------------------------------------------------------------------------------------ */
/* FMU state                                                                            */
/* ------------------------------------------------------------------------------------ */

static size_t saved_size(const Instance *inst) { return sizeof(SavedState) + inst->core_size; }

static size_t serial_size(const Instance *inst)
{
    return sizeof SERIAL_MAGIC + sizeof MODEL_GUID + saved_size(inst);
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    SavedState *st;
    if (!allowed(inst, "fmi3GetFMUState", M_ANY) || FMUState == NULL) {
        return fmi3Error;
    }
    st = (SavedState *)*FMUState;
    if (st == NULL) {
        st = (SavedState *)calloc(1, saved_size(inst));
        if (st == NULL) {
            log_error(inst, "fmi3GetFMUState: out of memory");
            return fmi3Error;
        }
    } else if (st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi3GetFMUState: the state to overwrite was not made by this FMU");
        return fmi3Error;
    }
    st->magic = STATE_MAGIC;
    st->s = inst->s;
    st->core_size = inst->core_size;
    memcpy((unsigned char *)st + sizeof(SavedState), inst->core, inst->core_size);
    *FMUState = st;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance *inst = (Instance *)instance;
    const SavedState *st = (const SavedState *)FMUState;
    if (!allowed(inst, "fmi3SetFMUState", M_ANY)) {
        return fmi3Error;
    }
    if (st == NULL || st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi3SetFMUState: not a state of this FMU");
        return fmi3Error;
    }
    inst->s = st->s;
    memcpy(inst->core, (const unsigned char *)st + sizeof(SavedState), inst->core_size);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState == NULL) {
        return fmi3Error;
    }
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    Instance *inst = (Instance *)instance;
    (void)FMUState;
    if (!allowed(inst, "fmi3SerializedFMUStateSize", M_ANY) || size == NULL) {
        return fmi3Error;
    }
    *size = serial_size(inst);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)instance;
    const SavedState *st = (const SavedState *)FMUState;
    unsigned char *p = (unsigned char *)serializedState;
    if (!allowed(inst, "fmi3SerializeFMUState", M_ANY)) {
        return fmi3Error;
    }
    if (st == NULL || st->magic != STATE_MAGIC || st->core_size != inst->core_size ||
        p == NULL || size < serial_size(inst)) {
        log_error(inst, "fmi3SerializeFMUState: not a state of this FMU, or buffer too small");
        return fmi3Error;
    }
    memcpy(p, SERIAL_MAGIC, sizeof SERIAL_MAGIC);
    memcpy(p + sizeof SERIAL_MAGIC, MODEL_GUID, sizeof MODEL_GUID);
    memcpy(p + sizeof SERIAL_MAGIC + sizeof MODEL_GUID, st, saved_size(inst));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    const unsigned char *p = (const unsigned char *)serializedState;
    SavedState *st;
    if (!allowed(inst, "fmi3DeserializeFMUState", M_ANY) || FMUState == NULL) {
        return fmi3Error;
    }
    if (p == NULL || size != serial_size(inst) ||
        memcmp(p, SERIAL_MAGIC, sizeof SERIAL_MAGIC) != 0 ||
        memcmp(p + sizeof SERIAL_MAGIC, MODEL_GUID, sizeof MODEL_GUID) != 0) {
        log_error(inst, "fmi3DeserializeFMUState: the bytes are not a state of this FMU");
        return fmi3Error;
    }
    st = (SavedState *)calloc(1, saved_size(inst));
    if (st == NULL) {
        log_error(inst, "fmi3DeserializeFMUState: out of memory");
        return fmi3Error;
    }
    memcpy(st, p + sizeof SERIAL_MAGIC + sizeof MODEL_GUID, saved_size(inst));
    if (st->magic != STATE_MAGIC || st->core_size != inst->core_size) {
        log_error(inst, "fmi3DeserializeFMUState: corrupt state");
        free(st);
        return fmi3Error;
    }
    *FMUState = st;
    return fmi3OK;
}

/* ------------------------------------------------------------------------------------ */
/* derivatives, configuration, clocks, discrete states: not provided                    */
/* ------------------------------------------------------------------------------------ */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return not_supported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return not_supported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return not_supported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return not_supported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return not_supported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return not_supported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return not_supported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_supported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    return not_supported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_supported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return not_supported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_supported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return not_supported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return not_supported(instance, "fmi3UpdateDiscreteStates");
}

/* Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return not_supported(instance, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return not_supported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return not_supported(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return not_supported(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives; (void)nContinuousStates;
    return not_supported(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    (void)eventIndicators; (void)nEventIndicators;
    return not_supported(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return not_supported(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    (void)nominals; (void)nContinuousStates;
    return not_supported(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return not_supported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return not_supported(instance, "fmi3GetNumberOfContinuousStates");
}

/* Scheduled Execution */
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return not_supported(instance, "fmi3ActivateModelPartition");
}

/* ------------------------------------------------------------------------------------ */
/* co-simulation                                                                        */
/* ------------------------------------------------------------------------------------ */

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr; (void)orders; (void)values; (void)nValues;
    return nvr == 0 ? fmi3OK : not_supported(instance, "fmi3GetOutputDerivatives "
                                                       "(maxOutputDerivativeOrder=0)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = (Instance *)instance;
    double t_now, ratio, tol;
    long long n, k;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(inst, "fmi3DoStep", M_STEP)) {
        return fmi3Error;
    }
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    t_now = current_time(inst);
    if (lastSuccessfulTime) *lastSuccessfulTime = t_now;
    tol = 1e-9 * (fabs(t_now) > inst->s.h ? fabs(t_now) : inst->s.h);
    if (!isfinite(currentCommunicationPoint) || fabs(currentCommunicationPoint - t_now) > tol) {
        log_error(inst, "fmi3DoStep: currentCommunicationPoint %.17g is not the FMU's time %.17g",
                  currentCommunicationPoint, t_now);
        return fmi3Error;
    }
    if (!(communicationStepSize >= 0.0) || !isfinite(communicationStepSize)) {
        log_error(inst, "fmi3DoStep: communicationStepSize %g must be >= 0",
                  communicationStepSize);
        return fmi3Error;
    }
    ratio = communicationStepSize / inst->s.h;
    n = llround(ratio);
    if (fabs(ratio - (double)n) > 1e-9 * (ratio > 1.0 ? ratio : 1.0)) {
        log_error(inst, "fmi3DoStep: communicationStepSize %.17g is not a whole multiple of the "
                        "internal step %.17g; use a multiple of it (output interval)",
                  communicationStepSize, inst->s.h);
        return fmi3Error;
    }
    if (inst->s.finished) {
        if (terminateSimulation) *terminateSimulation = fmi3True;
        return fmi3OK;
    }
    for (k = 0; k < n; ++k) {
        int rc = model_do_step(inst->core, &inst->s.v, current_time(inst), inst);
        if (rc != 0 && rc != MODEL_FINISHED && rc != MODEL_STOPPED) {
            log_error(inst, "fmi3DoStep: the model failed at t = %.17g", current_time(inst));
            inst->s.phase = PH_ERROR;
            return fmi3Error;
        }
        if (rc != MODEL_STOPPED) {
            inst->s.n_steps += 1;
        }
        if (rc != 0) {
            inst->s.finished = 1;
            if (terminateSimulation) *terminateSimulation = fmi3True;
            break;
        }
    }
    if (lastSuccessfulTime) *lastSuccessfulTime = current_time(inst);
    return fmi3OK;
}
