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
 *   double model_internal_step(v)        the fixed internal step (s) of the core, > 0
 *                                        (its discrete-time period; the layer uses it for
 *                                        tolerances and to refuse absurdly long steps)
 *   int    model_advance(st, v, t_to, &t_reached, log)
 *                                        advance from the core's current time to the model
 *                                        time t_to (any later time, not only whole internal
 *                                        steps): integrate on the core's own grid, fire its
 *                                        discrete events at their instants, take a partial
 *                                        integration step to reach a t_to off the grid, and
 *                                        leave the outputs at t_to in v. Returns 0 (reached
 *                                        t_to), MODEL_FINISHED or MODEL_STOPPED (the run is
 *                                        over; *t_reached = time of the outputs in v), or
 *                                        anything else = error.
 *   int    model_check_state(st, v)      0 if a restored private state is self-consistent
 *                                        (counters, flags, sizes in range, finite values)
 *                                        for the parameters in v; used on deserialised FMU
 *                                        states before they are accepted
 *   void   model_refresh_outputs(st, v)  only with MODEL_FEEDTHROUGH: outputs for new
 *                                        inputs at the current time (see below)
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

#include <math.h>
#include <stddef.h>

/* Symbol visibility: everything declared from here on (the layer's and the cores'
 * functions) is hidden, whatever flags a rebuild uses; only the FMI functions, declared
 * by the standard's headers with FMI2_Export / FMI3_Export (visibility "default"), are
 * exported. Two FMUs loaded into one process (even RTLD_GLOBAL) then never bind each
 * other's internals. */
#if defined(__GNUC__) && !defined(_WIN32) && !defined(__CYGWIN__)
#pragma GCC visibility push(hidden)
#define AUVLAB_VISIBILITY_PUSHED 1
#endif

/* Old glibc (AUVLAB_GLIBC_COMPAT, defined by auvlab's own build of the shipped binary):
 * bind the libm functions whose default symbol version is newer than 2.17 (exp, log, pow
 * got new versions in glibc 2.29, without the SVID error wrapper; the results are the
 * same) to their original versions, so the binary loads on any glibc >= 2.17. Only for
 * glibc on the architectures listed (base version of each). A versioned reference needs
 * libm on the link line; a rebuild without the macro binds the local glibc's versions. */
#if defined(AUVLAB_GLIBC_COMPAT) && defined(__linux__) && defined(__GLIBC__)
#if defined(__x86_64__) && !defined(__ILP32__)
#define AUVLAB_LIBM_BASE "GLIBC_2.2.5"
#elif defined(__aarch64__)
#define AUVLAB_LIBM_BASE "GLIBC_2.17"
#elif defined(__i386__)
#define AUVLAB_LIBM_BASE "GLIBC_2.0"
#endif
#if defined(AUVLAB_LIBM_BASE)
__asm__(".symver exp,exp@" AUVLAB_LIBM_BASE);
__asm__(".symver log,log@" AUVLAB_LIBM_BASE);
__asm__(".symver pow,pow@" AUVLAB_LIBM_BASE);
#endif
#endif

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
    double min;           /* declared range [min, max] (modelDescription.xml min/max) */
    double max;
    int has_range;        /* 1: a parameter whose value must lie in [min, max] */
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
int model_advance(void *state, ModelValues *v, double t_to, double *t_reached, void *log);
int model_check_state(const void *state, const ModelValues *v);

/* Only for a core with outputs that depend directly on its inputs (model_vars.h defines
 * MODEL_FEEDTHROUGH): recompute the outputs in v for the inputs now in v, at the core's
 * current time, without advancing. The layer calls it after an input is set once the
 * model is initialised, so that outputs read next reflect the new inputs. */
#if defined(MODEL_FEEDTHROUGH)
void model_refresh_outputs(void *state, ModelValues *v);
#endif

#if defined(AUVLAB_VISIBILITY_PUSHED)
#pragma GCC visibility pop
#endif

#endif /* AUVLAB_MODEL_API_H */
