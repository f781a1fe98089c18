/*
 * fmu_core.h -- the FMI-version-neutral part of the co-simulation layers.
 *
 * fmi2_cs.c and fmi3_cs.c are thin adapters: they map their API (types, status codes,
 * callbacks, function names, FMI 3.0 event/terminate semantics) onto the functions here.
 * The core owns what both share: the instance state machine, start values, value-
 * reference lookup and type checks, getting and setting values (one function for every
 * type), parameter validation at initialisation, stepping a communication interval as
 * whole internal steps, logging, and the FMU state (copy and serialisation).
 *
 * An adapter's instance struct holds an FmuCore as its first member, so the component
 * pointer of either API is also an FmuCore pointer (and the core's callbacks may convert
 * it back). What differs between the versions is described by an FmuFlavour.
 *
 * Only libc and libm. No globals: every call gets its instance's data. C99.
 */
#ifndef AUVLAB_FMU_CORE_H
#define AUVLAB_FMU_CORE_H

#include <stddef.h>

#include "model_api.h"

/* the layer's functions are internal to the FMU (see model_api.h) */
#if defined(__GNUC__) && !defined(_WIN32) && !defined(__CYGWIN__)
#pragma GCC visibility push(hidden)
#define FMU_CORE_VISIBILITY_PUSHED 1
#endif

/* Status codes; the values are those of fmi2Status and fmi3Status (OK..Error). */
typedef enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3 } FmuStatus;

typedef enum {
    FMU_PH_INSTANTIATED = 0,
    FMU_PH_INITIALIZATION = 1,
    FMU_PH_STEP = 2,           /* FMI 2.0 "step complete", FMI 3.0 "step mode" */
    FMU_PH_TERMINATED = 3,
    FMU_PH_ERROR = 4
} FmuPhase;

/* Phase masks for fmu_allowed: bit p set = allowed in phase p. */
#define FMU_M_INST (1u << FMU_PH_INSTANTIATED)
#define FMU_M_INIT (1u << FMU_PH_INITIALIZATION)
#define FMU_M_STEP (1u << FMU_PH_STEP)
#define FMU_M_TERM (1u << FMU_PH_TERMINATED)
#define FMU_M_ERR (1u << FMU_PH_ERROR)
#define FMU_M_ANY (FMU_M_INST | FMU_M_INIT | FMU_M_STEP | FMU_M_TERM | FMU_M_ERR)

/* A value reference as the core sees it (fmi2ValueReference; fmi3ValueReference has the
 * same size, which fmi3_cs.c checks at compile time). */
typedef unsigned int FmuValueReference;

/* Everything a FMU state must capture. Plain data only. */
typedef struct {
    FmuPhase phase;
    int initialized;      /* model_initialize succeeded with the current parameters */
    int finished;         /* the core ended the run (MODEL_FINISHED / MODEL_STOPPED) */
    int start_time_set;
    int stop_time_defined;
    double t_start;
    double t_stop;
    double h;             /* internal step of the core, fixed at initialisation */
    double t_now;         /* the FMU's time: the last communication point reached */
    ModelValues v;
} FmuSnapshot;

typedef struct FmuCore FmuCore;

/* What differs between FMI 2.0 and FMI 3.0, as data and callbacks of the adapter. */
typedef struct {
    const char *step_phase_name;   /* FMU_PH_STEP in messages */
    const char *type_names[3];     /* MV_REAL, MV_INTEGER, MV_BOOLEAN in messages */
    unsigned state_magic;          /* first word of a saved FMU state */
    const char *serial_magic;      /* first bytes (with the NUL) of a serialised state */
    int serial_length_field;       /* 1: an 8-byte little-endian length follows the GUID */
    int time_vr;                   /* 1: MODEL_N_VARS is the Float64 variable `time` */
    int tunable_in_step;           /* 1: tunable parameters may be set in step mode */
    int check_stop_time;           /* 1: refuse a step past a defined stop time */
    int get_logs_call;             /* 1: the get functions write a logCalls line */
    int set_checks_args_first;     /* 1: set checks counts/pointers before the phase */
    /* hand a formatted message to the environment */
    void (*emit)(const FmuCore *c, FmuStatus status, const char *category, const char *msg);
    /* zeroed memory for the model state and FMU states, and its release */
    void *(*alloc)(const FmuCore *c, size_t size);
    void (*release)(const FmuCore *c, void *p);
    /* element k of the caller's value array of `type`: store r (Real) or i (others) */
    void (*put)(void *values, size_t k, ModelVarType type, double r, int i);
    /* element k of the caller's value array of `type`: read into *r (Real) or *i */
    void (*take)(const void *values, size_t k, ModelVarType type, double *r, int *i);
} FmuFlavour;

struct FmuCore {
    FmuSnapshot s;
    void *model;          /* model_state_size() bytes of the core's private state */
    size_t model_size;
    const FmuFlavour *fl;
    int logging_on;
    int log_error_on;
    int log_warning_on;
    int log_calls_on;
};

/* logging: errors if log_error_on, warnings if log_warning_on, calls if logging_on and
 * log_calls_on; the message is formatted into 1024 bytes and handed to fl->emit */
void fmu_log_error(const FmuCore *c, const char *fmt, ...) MODEL_PRINTF(2, 3);
void fmu_log_warning(const FmuCore *c, const char *fmt, ...) MODEL_PRINTF(2, 3);
void fmu_log_call(const FmuCore *c, const char *fmt, ...) MODEL_PRINTF(2, 3);

/* instances: allocate the model state (0 = out of memory) and put the instance into
 * its just-instantiated state (start values, zeroed model state); free the model state */
int fmu_core_alloc(FmuCore *c);
void fmu_core_reset(FmuCore *c);
void fmu_core_free(FmuCore *c);

/* Is c an instance and the call fn allowed in its phase? Logs the call or the refusal. */
int fmu_allowed(FmuCore *c, const char *fn, unsigned mask);

/* the FMU's current time (t_start before initialisation) */
double fmu_time(const FmuCore *c);

/* the state machine (fmu_allowed already passed) */
FmuStatus fmu_setup_experiment(FmuCore *c, const char *fn, double start, int stop_defined,
                               double stop);
void fmu_enter_initialization(FmuCore *c);
/* each of these checks fmu_allowed itself */
FmuStatus fmu_exit_initialization(FmuCore *c, const char *fn);
FmuStatus fmu_terminate(FmuCore *c, const char *fn);
FmuStatus fmu_reset(FmuCore *c, const char *fn);

/* Get or set nvr values of `type` (nvalues must equal nvr); values is the caller's array,
 * accessed only through fl->put / fl->take. */
FmuStatus fmu_get(FmuCore *c, const char *fn, ModelVarType type, const FmuValueReference vr[],
                  size_t nvr, void *values, size_t nvalues);
FmuStatus fmu_set(FmuCore *c, const char *fn, ModelVarType type, const FmuValueReference vr[],
                  size_t nvr, const void *values, size_t nvalues);

/* One communication step of any size dt > 0 (fmu_allowed already passed): the core
 * integrates up to t + dt on its own grid (model_advance). */
typedef enum {
    FMU_STEP_DONE = 0,        /* t + dt reached */
    FMU_STEP_ENDED = 1,       /* the model ended the run during this step (at fmu_time) */
    FMU_STEP_ERROR = 3        /* refused (nothing changed) or failed; logged */
} FmuStepResult;
FmuStepResult fmu_do_step(FmuCore *c, const char *fn, double t, double dt);

/* FMU state: get (allocating *state if NULL), set, serialise, deserialise (into *state if
 * not NULL, else into a new allocation). */
FmuStatus fmu_get_state(FmuCore *c, const char *fn, void **state);
FmuStatus fmu_set_state(FmuCore *c, const char *fn, const void *state);
FmuStatus fmu_serialized_size(FmuCore *c, const char *fn, size_t *size);
FmuStatus fmu_serialize(FmuCore *c, const char *fn, const void *state, void *bytes,
                        size_t size);
FmuStatus fmu_deserialize(FmuCore *c, const char *fn, const void *bytes, size_t size,
                          void **state);

#if defined(FMU_CORE_VISIBILITY_PUSHED)
#pragma GCC visibility pop
#endif

#endif /* AUVLAB_FMU_CORE_H */
