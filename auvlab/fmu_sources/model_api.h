/*
 * model_api.h -- the narrow interface between the FMI co-simulation layer (fmu_core.c
 * with the adapters fmi2_cs.c / fmi3_cs.c) and a model core (e.g. oscillator.c,
 * closed_loop.c).
 *
 * The layer owns everything FMI: instances, the state machine, value references, start
 * values, logging, FMU state and its serialisation, the mapping of a communication step
 * onto whole internal steps. A core owns only its numerics:
 *
 *   size_t model_state_size(void)        bytes of the core's private state (plain data:
 *                                        no pointers, so it can be memcpy'd and serialised)
 *   int    model_initialize(st, v, log)  check the parameters in v, set the private state
 *                                        and the outputs at the start time; 0 = OK. Must be
 *                                        idempotent (it may be called again after a
 *                                        parameter changes in initialisation mode).
 *   double model_internal_step(v)        the fixed internal step (s) of the core, > 0;
 *                                        communication steps must be whole multiples of it
 *   int    model_do_step(st, v, t, log)  advance one internal step from time t and update
 *                                        the outputs in v; 0 = OK, MODEL_FINISHED = OK and
 *                                        the run is over after this step, MODEL_STOPPED =
 *                                        the run ended before this step (the step is not
 *                                        taken: time, state and outputs stay where they
 *                                        were); in both cases the FMU asks the master to
 *                                        terminate. Anything else = error.
 *
 * Values of all variables (parameters, inputs, outputs) live in ModelValues, one array per
 * type, indexed by the R_/I_/B_ macros of the generated model_vars.h (written by
 * auvlab.fmu from its Python variable table, the single source of truth).
 *
 * Only libc and libm are used. No globals: every call gets its instance's data.
 */
#ifndef AUVLAB_MODEL_API_H
#define AUVLAB_MODEL_API_H

#include <stddef.h>

typedef enum { MV_REAL = 0, MV_INTEGER = 1, MV_BOOLEAN = 2 } ModelVarType;

typedef enum {
    MC_PARAMETER = 0,
    MC_CALCULATED_PARAMETER = 1,
    MC_INPUT = 2,
    MC_OUTPUT = 3,
    MC_LOCAL = 4
} ModelCausality;

typedef enum {
    MVAR_CONSTANT = 0,
    MVAR_FIXED = 1,
    MVAR_TUNABLE = 2,
    MVAR_DISCRETE = 3,
    MVAR_CONTINUOUS = 4
} ModelVariability;

/* One scalar variable: its value reference is its position in MODEL_VARS. */
typedef struct {
    const char *name;
    ModelVarType type;
    int index;            /* index into the array of its type in ModelValues */
    ModelCausality causality;
    ModelVariability variability;
    double start;         /* start value (Real, or Integer/Boolean as a double) */
    int has_start;
} ModelVarInfo;

#include "model_vars.h"   /* generated: MODEL_N_*, R_/I_/B_ macros, MODEL_VARS table */

typedef struct {
    double r[MODEL_N_REAL > 0 ? MODEL_N_REAL : 1];
    int i[MODEL_N_INTEGER > 0 ? MODEL_N_INTEGER : 1];
    int b[MODEL_N_BOOLEAN > 0 ? MODEL_N_BOOLEAN : 1];
} ModelValues;

/* Logging back through the FMU's callback (implemented by the layer). `log` is the
 * opaque handle the layer passes to every core function. */
#if defined(__GNUC__)
#define MODEL_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define MODEL_PRINTF(a, b)
#endif
void model_log_error(void *log, const char *fmt, ...) MODEL_PRINTF(2, 3);
void model_log_debug(void *log, const char *fmt, ...) MODEL_PRINTF(2, 3);

/* model_do_step: the step succeeded and the run has ended (e.g. the path end). */
#define MODEL_FINISHED 1
/* model_do_step: the run had already ended; the step was not taken. */
#define MODEL_STOPPED 2

/* Implemented by the model core. */
size_t model_state_size(void);
int model_initialize(void *state, ModelValues *v, void *log);
double model_internal_step(const ModelValues *v);
int model_do_step(void *state, ModelValues *v, double t, void *log);

#endif /* AUVLAB_MODEL_API_H */
