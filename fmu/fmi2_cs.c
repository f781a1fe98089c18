/*
 * fmi2_cs.c -- the FMI 2.0 Co-Simulation adapter around a model core (model_api.h).
 *
 * Every fmi2 function a co-simulation FMU must export is implemented here, as a thin
 * mapping onto the version-neutral fmu_core.c (state machine, value references, get/set,
 * stepping, FMU state, logging). What is FMI 2.0 specific stays here: the callback
 * functions (memory, logger with '%' escaped), fmi2Instantiate's checks, the log
 * categories of fmi2SetDebugLogging, fmi2SetupExperiment, the String functions, the
 * status inquiries and fmi2Discard at the end of a run. All data is instance-local.
 *
 * A communication step may have any size h > 0 and must start at the FMU's current time
 * (fmu_core.c integrates up to it on the core's own grid); a step of h <= 0, NaN, past a
 * defined stop time, or after the run ended (the path-end fmi2Discard) answers fmi2Error
 * with a logged message.
 *
 * Only libc and libm. C99.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_core.h"

typedef struct {
    FmuCore c;            /* first member: an fmi2Component is also an FmuCore */
    fmi2CallbackFunctions cb;
    char name[128];
} Instance;

#define CORE(component) ((FmuCore *)(component))

/* ------------------------------------------------------------------------------------ */
/* the FMI 2.0 flavour of the core                                                      */
/* ------------------------------------------------------------------------------------ */

/* Double every '%' (the environment treats the message as a format string) and hand it
 * to the logger callback. */
static void emit(const FmuCore *c, FmuStatus status, const char *category, const char *msg)
{
    const Instance *inst = (const Instance *)c;
    char esc[2048];
    size_t i, j = 0;
    if (inst->cb.logger == NULL) {
        return;
    }
    for (i = 0; msg[i] != '\0' && j + 2 < sizeof esc; ++i) {
        if (msg[i] == '%') {
            esc[j++] = '%';
        }
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, (fmi2Status)status, category,
                    esc);
}

static void *alloc(const FmuCore *c, size_t size)
{
    return ((const Instance *)c)->cb.allocateMemory(1, size);
}

static void release(const FmuCore *c, void *p)
{
    ((const Instance *)c)->cb.freeMemory(p);
}

static void put(void *values, size_t k, ModelVarType type, double r, int i)
{
    switch (type) {
    case MV_REAL: ((fmi2Real *)values)[k] = r; break;
    case MV_INTEGER: ((fmi2Integer *)values)[k] = i; break;
    case MV_BOOLEAN: ((fmi2Boolean *)values)[k] = i ? fmi2True : fmi2False; break;
    }
}

static void take(const void *values, size_t k, ModelVarType type, double *r, int *i)
{
    switch (type) {
    case MV_REAL: *r = ((const fmi2Real *)values)[k]; break;
    case MV_INTEGER: *i = ((const fmi2Integer *)values)[k]; break;
    case MV_BOOLEAN: *i = ((const fmi2Boolean *)values)[k] != fmi2False; break;
    }
}

static const FmuFlavour FMI2 = {
    "step complete",
    {"Real", "Integer", "Boolean"},
    0x41554C53u,             /* "AULS" */
    "auvlab-fmu-state-v1",
    1,                       /* serial_length_field */
    0,                       /* time_vr */
    1,                       /* tunable_in_step */
    1,                       /* check_stop_time */
    1,                       /* get_logs_call */
    0,                       /* set_checks_args_first */
    emit, alloc, release, put, take,
};

/* ------------------------------------------------------------------------------------ */
/* inquiry, logging, instantiation                                                      */
/* ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    FmuCore *core = CORE(c);
    int on = loggingOn != 0;
    size_t k;
    if (!fmu_allowed(core, "fmi2SetDebugLogging", FMU_M_ANY)) {
        return fmi2Error;
    }
    if (nCategories > 0 && categories == NULL) {
        fmu_log_error(core, "fmi2SetDebugLogging: NULL categories for nCategories = %lu",
                      (unsigned long)nCategories);
        return fmi2Error;
    }
    core->logging_on = on;
    if (nCategories == 0) {
        core->log_calls_on = on;
        core->log_warning_on = 1;
        core->log_error_on = 1;
        return fmi2OK;
    }
    core->log_calls_on = 0;
    core->log_warning_on = 0;
    core->log_error_on = 0;
    for (k = 0; k < nCategories; ++k) {
        const char *cat = categories[k];
        if (cat == NULL) {
            continue;
        }
        if (strcmp(cat, "logCalls") == 0) {
            core->log_calls_on = on;
        } else if (strcmp(cat, "logStatusWarning") == 0) {
            core->log_warning_on = on;
        } else if (strcmp(cat, "logStatusError") == 0) {
            core->log_error_on = on;
        } else if (strcmp(cat, "logAll") == 0) {
            core->log_calls_on = core->log_warning_on = core->log_error_on = on;
        } else {
            core->log_error_on = 1;
            fmu_log_error(core, "fmi2SetDebugLogging: unknown log category '%s'", cat);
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
    tmp.c.fl = &FMI2;
    tmp.c.log_error_on = 1;
    tmp.cb = *functions;
    snprintf(tmp.name, sizeof tmp.name, "%s", instanceName ? instanceName : "?");
    if (instanceName == NULL || instanceName[0] == '\0') {
        fmu_log_error(&tmp.c, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fmu_log_error(&tmp.c, "fmi2Instantiate: this FMU supports co-simulation only");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        fmu_log_error(&tmp.c, "fmi2Instantiate: GUID '%s' does not match the FMU's '%s'",
                      fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        fmu_log_error(&tmp.c, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memcpy(inst, &tmp, sizeof *inst);
    inst->c.logging_on = loggingOn != 0;
    inst->c.log_calls_on = loggingOn != 0;
    inst->c.log_warning_on = 1;
    if (!fmu_core_alloc(&inst->c)) {
        fmu_log_error(&tmp.c, "fmi2Instantiate: out of memory");
        functions->freeMemory(inst);
        return NULL;
    }
    fmu_core_reset(&inst->c);
    fmu_log_call(&inst->c, "fmi2Instantiate: GUID %s", MODEL_GUID);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    fmi2CallbackFreeMemory release_memory;
    if (inst == NULL) {
        return;
    }
    fmu_log_call(&inst->c, "fmi2FreeInstance");
    release_memory = inst->cb.freeMemory;
    fmu_core_free(&inst->c);
    release_memory(inst);
}

/* ------------------------------------------------------------------------------------ */
/* initialisation, termination, reset                                                   */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    FmuCore *core = CORE(c);
    if (!fmu_allowed(core, "fmi2SetupExperiment", FMU_M_INST)) {
        return fmi2Error;
    }
    if (toleranceDefined) {
        fmu_log_warning(core, "fmi2SetupExperiment: tolerance %g ignored (fixed-step model)",
                        tolerance);
    }
    return (fmi2Status)fmu_setup_experiment(core, "fmi2SetupExperiment", startTime,
                                            stopTimeDefined != 0, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    if (!fmu_allowed(CORE(c), "fmi2EnterInitializationMode", FMU_M_INST)) {
        return fmi2Error;
    }
    fmu_enter_initialization(CORE(c));
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return (fmi2Status)fmu_exit_initialization(CORE(c), "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    return (fmi2Status)fmu_terminate(CORE(c), "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    return (fmi2Status)fmu_reset(CORE(c), "fmi2Reset");
}

/* ------------------------------------------------------------------------------------ */
/* getting and setting values                                                           */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    return (fmi2Status)fmu_get(CORE(c), "fmi2GetReal", MV_REAL, vr, nvr, value, nvr);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return (fmi2Status)fmu_get(CORE(c), "fmi2GetInteger", MV_INTEGER, vr, nvr, value, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return (fmi2Status)fmu_get(CORE(c), "fmi2GetBoolean", MV_BOOLEAN, vr, nvr, value, nvr);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return (fmi2Status)fmu_set(CORE(c), "fmi2SetReal", MV_REAL, vr, nvr, value, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return (fmi2Status)fmu_set(CORE(c), "fmi2SetInteger", MV_INTEGER, vr, nvr, value, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return (fmi2Status)fmu_set(CORE(c), "fmi2SetBoolean", MV_BOOLEAN, vr, nvr, value, nvr);
}

/* This FMU has no String variables: any value reference is an error. */
static fmi2Status no_strings(fmi2Component c, const char *fn, const fmi2ValueReference vr[],
                             size_t nvr)
{
    if (c == NULL) {
        return fmi2Error;
    }
    if (nvr > 0) {
        fmu_log_error(CORE(c), "%s: this FMU has no String variables (value reference %u)",
                      fn, vr ? (unsigned)vr[0] : 0u);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)value;
    return no_strings(c, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)value;
    return no_strings(c, "fmi2SetString", vr, nvr);
}

/* ------------------------------------------------------------------------------------ */
/* FMU state                                                                            */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return (fmi2Status)fmu_get_state(CORE(c), "fmi2GetFMUstate", FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    return (fmi2Status)fmu_set_state(CORE(c), "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || FMUstate == NULL) {
        return fmi2Error;
    }
    fmu_log_call(&inst->c, "fmi2FreeFMUstate");
    if (*FMUstate != NULL) {
        inst->cb.freeMemory(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    return (fmi2Status)fmu_serialized_size(CORE(c), "fmi2SerializedFMUstateSize", size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    return (fmi2Status)fmu_serialize(CORE(c), "fmi2SerializeFMUstate", FMUstate,
                                     serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    return (fmi2Status)fmu_deserialize(CORE(c), "fmi2DeSerializeFMUstate", serializedState,
                                       size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    fmu_log_error(CORE(c), "fmi2GetDirectionalDerivative: not provided by this FMU "
                           "(providesDirectionalDerivative=false)");
    return fmi2Error;
}

/* ------------------------------------------------------------------------------------ */
/* co-simulation                                                                        */
/* ------------------------------------------------------------------------------------ */

/* Input and output derivatives are not provided: any value reference is an error. */
static fmi2Status no_derivatives(fmi2Component c, size_t nvr, const char *msg)
{
    if (c == NULL) {
        return fmi2Error;
    }
    if (nvr == 0) {
        return fmi2OK;
    }
    fmu_log_error(CORE(c), "%s", msg);
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)order;
    (void)value;
    return no_derivatives(c, nvr, "fmi2SetRealInputDerivatives: inputs are held over a "
                                  "communication step (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr;
    (void)order;
    (void)value;
    return no_derivatives(c, nvr, "fmi2GetRealOutputDerivatives: not provided "
                                  "(maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    FmuCore *core = CORE(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!fmu_allowed(core, "fmi2DoStep", FMU_M_STEP)) {
        return fmi2Error;
    }
    switch (fmu_do_step(core, "fmi2DoStep", currentCommunicationPoint, communicationStepSize)) {
    case FMU_STEP_DONE:
        return fmi2OK;
    case FMU_STEP_ENDED:
        /* the master reads fmi2Terminated = true and stops at lastSuccessfulTime */
        fmu_log_call(core, "fmi2DoStep: the model ended the run at t = %.17g", fmu_time(core));
        return fmi2Discard;
    default:
        return fmi2Error;
    }
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    fmu_log_error(CORE(c), "fmi2CancelStep: fmi2DoStep never returns fmi2Pending in this FMU");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    if (c == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2DoStepStatus) {
        *value = CORE(c)->s.phase == FMU_PH_ERROR ? fmi2Error : fmi2OK;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (c == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = fmu_time(CORE(c));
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
        *value = CORE(c)->s.finished ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    if (c == NULL || value == NULL) {
        return fmi2Error;
    }
    if (s == fmi2PendingStatus) {
        *value = "no asynchronous step is pending";
        return fmi2OK;
    }
    return fmi2Discard;
}
