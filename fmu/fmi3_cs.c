/*
 * fmi3_cs.c -- the FMI 3.0 Co-Simulation adapter around the same model cores as fmi2_cs.c
 * (model_api.h). Variables: Real -> Float64, Integer -> Int32, Boolean -> Boolean, plus
 * the independent variable `time` (value reference MODEL_N_VARS).
 *
 * Every fmi3 function is exported (the standard requires all of them); those of Model
 * Exchange, Scheduled Execution, clocks, event mode and derivatives return fmi3Error with
 * a logged message. The shared work (state machine, value references, get/set, stepping,
 * FMU state, logging) is done by the version-neutral fmu_core.c; this file maps the fmi3
 * API onto it. All data is instance-local; instances use calloc/free (FMI 3.0 has no
 * memory callbacks). A communication step may have any size h > 0 (see fmu_core.c).
 *
 * End of run: when the core reports MODEL_FINISHED (step taken) or MODEL_STOPPED (step
 * not taken), fmi3DoStep sets *terminateSimulation = true and *lastSuccessfulTime to the
 * time of the last valid outputs.
 *
 * Only libc and libm. C99.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_core.h"

typedef struct {
    FmuCore c;            /* first member: an fmi3Instance is also an FmuCore */
    fmi3LogMessageCallback log_cb;
    fmi3InstanceEnvironment env;
} Instance;

#define CORE(instance) ((FmuCore *)(instance))

/* fmi3ValueReference arrays are passed to the core as FmuValueReference arrays */
typedef char vr_size_check[sizeof(fmi3ValueReference) == sizeof(FmuValueReference) ? 1 : -1];

/* ------------------------------------------------------------------------------------ */
/* the FMI 3.0 flavour of the core                                                      */
/* ------------------------------------------------------------------------------------ */

static void emit(const FmuCore *c, FmuStatus status, const char *category, const char *msg)
{
    const Instance *inst = (const Instance *)c;
    if (inst->log_cb != NULL) {
        inst->log_cb(inst->env, (fmi3Status)status, category, msg);
    }
}

static void *alloc(const FmuCore *c, size_t size)
{
    (void)c;
    return calloc(1, size);
}

static void release(const FmuCore *c, void *p)
{
    (void)c;
    free(p);
}

static void put(void *values, size_t k, ModelVarType type, double r, int i)
{
    switch (type) {
    case MV_REAL: ((fmi3Float64 *)values)[k] = r; break;
    case MV_INTEGER: ((fmi3Int32 *)values)[k] = (fmi3Int32)i; break;
    case MV_BOOLEAN: ((fmi3Boolean *)values)[k] = i ? fmi3True : fmi3False; break;
    }
}

static void take(const void *values, size_t k, ModelVarType type, double *r, int *i)
{
    switch (type) {
    case MV_REAL: *r = ((const fmi3Float64 *)values)[k]; break;
    case MV_INTEGER: *i = (int)((const fmi3Int32 *)values)[k]; break;
    case MV_BOOLEAN: *i = ((const fmi3Boolean *)values)[k] ? 1 : 0; break;
    }
}

static const FmuFlavour FMI3 = {
    "step mode",
    {"Float64", "Int32", "Boolean"},
    0x41554C33u,             /* "AUL3" */
    "auvlab-fmu3-state-v1",
    0,                       /* serial_length_field */
    1,                       /* time_vr */
    0,                       /* tunable_in_step */
    0,                       /* check_stop_time */
    0,                       /* get_logs_call */
    1,                       /* set_checks_args_first */
    emit, alloc, release, put, take,
};

static fmi3Status not_supported(fmi3Instance instance, const char *fn)
{
    fmu_log_error(CORE(instance), "%s: not supported by this co-simulation FMU", fn);
    return fmi3Error;
}

/* ------------------------------------------------------------------------------------ */
/* inquiry, logging, instantiation                                                      */
/* ------------------------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[])
{
    FmuCore *core = CORE(instance);
    size_t k;
    if (!fmu_allowed(core, "fmi3SetDebugLogging", FMU_M_ANY)) {
        return fmi3Error;
    }
    if (nCategories > 0 && categories == NULL) {
        fmu_log_error(core, "fmi3SetDebugLogging: NULL categories for nCategories = %lu",
                      (unsigned long)nCategories);
        return fmi3Error;
    }
    for (k = 0; k < nCategories; ++k) {
        if (categories[k] == NULL || (strcmp(categories[k], "logCalls") != 0 &&
                                      strcmp(categories[k], "logStatusError") != 0)) {
            fmu_log_error(core, "fmi3SetDebugLogging: unknown log category '%s'",
                          categories[k] ? categories[k] : "(null)");
            return fmi3Error;
        }
    }
    core->logging_on = loggingOn ? 1 : 0;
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
    /* errors are always logged, calls when loggingOn; FMI 3.0 has no warning category */
    memset(&tmp, 0, sizeof tmp);
    tmp.c.fl = &FMI3;
    tmp.c.log_error_on = 1;
    tmp.c.log_calls_on = 1;
    tmp.log_cb = logMessage;
    tmp.env = instanceEnvironment;
    if (instanceName == NULL || instanceName[0] == '\0') {
        fmu_log_error(&tmp.c, "fmi3InstantiateCoSimulation: missing instance name");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL_GUID) != 0) {
        fmu_log_error(&tmp.c, "fmi3InstantiateCoSimulation: instantiation token '%s' does "
                              "not match the FMU's '%s'",
                      instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    if (eventModeUsed) {
        fmu_log_error(&tmp.c, "fmi3InstantiateCoSimulation: event mode is not supported "
                              "(hasEventMode=false)");
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) {
        fmu_log_error(&tmp.c, "fmi3InstantiateCoSimulation: out of memory");
        return NULL;
    }
    memcpy(inst, &tmp, sizeof *inst);
    inst->c.logging_on = loggingOn ? 1 : 0;
    if (!fmu_core_alloc(&inst->c)) {
        fmu_log_error(&tmp.c, "fmi3InstantiateCoSimulation: out of memory");
        free(inst);
        return NULL;
    }
    fmu_core_reset(&inst->c);
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    if (instance == NULL) {
        return;
    }
    fmu_core_free(CORE(instance));
    free(instance);
}

/* ------------------------------------------------------------------------------------ */
/* initialisation, termination, reset                                                   */
/* ------------------------------------------------------------------------------------ */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    FmuCore *core = CORE(instance);
    (void)toleranceDefined;
    (void)tolerance;
    if (!fmu_allowed(core, "fmi3EnterInitializationMode", FMU_M_INST) ||
        fmu_setup_experiment(core, "fmi3EnterInitializationMode", startTime,
                             stopTimeDefined ? 1 : 0, stopTime) != FMU_OK) {
        return fmi3Error;
    }
    fmu_enter_initialization(core);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return (fmi3Status)fmu_exit_initialization(CORE(instance), "fmi3ExitInitializationMode");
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
    return (fmi3Status)fmu_terminate(CORE(instance), "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    return (fmi3Status)fmu_reset(CORE(instance), "fmi3Reset");
}

/* ------------------------------------------------------------------------------------ */
/* getting and setting values                                                           */
/* ------------------------------------------------------------------------------------ */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    return (fmi3Status)fmu_get(CORE(instance), "fmi3GetFloat64", MV_REAL,
                               (const FmuValueReference *)vr, nvr, values, nValues);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    return (fmi3Status)fmu_get(CORE(instance), "fmi3GetInt32", MV_INTEGER,
                               (const FmuValueReference *)vr, nvr, values, nValues);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    return (fmi3Status)fmu_get(CORE(instance), "fmi3GetBoolean", MV_BOOLEAN,
                               (const FmuValueReference *)vr, nvr, values, nValues);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    return (fmi3Status)fmu_set(CORE(instance), "fmi3SetFloat64", MV_REAL,
                               (const FmuValueReference *)vr, nvr, values, nValues);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    return (fmi3Status)fmu_set(CORE(instance), "fmi3SetInt32", MV_INTEGER,
                               (const FmuValueReference *)vr, nvr, values, nValues);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    return (fmi3Status)fmu_set(CORE(instance), "fmi3SetBoolean", MV_BOOLEAN,
                               (const FmuValueReference *)vr, nvr, values, nValues);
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
        fmu_log_error(CORE(instance), "%s: this FMU has no variables of this type", #fn);\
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

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return (fmi3Status)fmu_get_state(CORE(instance), "fmi3GetFMUState", FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return (fmi3Status)fmu_set_state(CORE(instance), "fmi3SetFMUState", FMUState);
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
    (void)FMUState;
    return (fmi3Status)fmu_serialized_size(CORE(instance), "fmi3SerializedFMUStateSize", size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    return (fmi3Status)fmu_serialize(CORE(instance), "fmi3SerializeFMUState", FMUState,
                                     serializedState, size);
}

/* the bytes always go into a new FMU state */
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    void *st = NULL;
    fmi3Status status;
    if (FMUState == NULL) {
        /* what the core says for a missing output pointer (and the logCalls line) */
        return (fmi3Status)fmu_deserialize(CORE(instance), "fmi3DeserializeFMUState",
                                           serializedState, size, NULL);
    }
    status = (fmi3Status)fmu_deserialize(CORE(instance), "fmi3DeserializeFMUState",
                                         serializedState, size, &st);
    if (status == fmi3OK) {
        *FMUState = st;
    }
    return status;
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
    FmuCore *core = CORE(instance);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!fmu_allowed(core, "fmi3DoStep", FMU_M_STEP)) {
        return fmi3Error;
    }
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = fmu_time(core);
    switch (fmu_do_step(core, "fmi3DoStep", currentCommunicationPoint, communicationStepSize)) {
    case FMU_STEP_DONE:
        break;
    case FMU_STEP_ENDED:
        if (terminateSimulation) *terminateSimulation = fmi3True;
        break;
    default:
        return fmi3Error;
    }
    if (lastSuccessfulTime) *lastSuccessfulTime = fmu_time(core);
    return fmi3OK;
}
