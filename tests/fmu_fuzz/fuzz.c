/*
 * fuzz.c -- a fuzzing master for the FMI 2.0 closed-loop FMU, compiled together with the
 * FMU's own sources (fmi2_cs.c, fmu_core.c, closed_loop.c, boxqp.c and the generated
 * model_vars.h of a built FMU) under -fsanitize=address,undefined
 * (tests/test_fmu_fuzz.py, benchmarks/bench_fmu_fuzz.py).
 *
 *   fuzz params|calls N SEED
 *
 * Every case runs in a child process (fork), so a crash or a sanitizer report ends that
 * case only and is counted. Case i uses the random stream SEED + i (reproducible).
 *
 *   params: a random parameter set (each of 1-8 parameters replaced by a random value:
 *           mostly inside its declared range, at or just outside a bound, a special value such
 *           as 0, NaN, +-inf, 5e-324, +-1e300, or the start value scaled), initialised;
 *           if accepted, 3-12 communication steps of random size, every Real output read
 *           after each. "refused": initialisation answered fmi2Error.
 *   calls:  a random sequence of 10-60 FMI calls on up to two instances with random,
 *           often invalid, arguments (NULL pointers, unknown value references, calls out
 *           of order, h <= 0 / NaN / huge, corrupted serialised states, ...).
 *
 * Checked in every case: no crash, every status is OK/Warning/Discard/Error, and no
 * fmi2GetReal that answers fmi2OK returns a non-finite output. The child's exit code
 * says what happened; the parent prints one line of counts:
 *
 *   mode tried refused ran crashed nonfinite_ok sanitizer bad_status
 *
 * The sanitizers must end the child with the exit code SANITIZER_EXIT (set by the caller:
 * ASAN_OPTIONS=exitcode=86, UBSAN_OPTIONS=halt_on_error=1:exitcode=86).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fmi2Functions.h"
#include "model_api.h"

#define SANITIZER_EXIT 86
#define EXIT_REFUSED 10
#define EXIT_RAN 11
#define EXIT_NONFINITE 12
#define EXIT_BAD_STATUS 13

static unsigned long long rng_state;

static unsigned long long rnd(void)
{
    unsigned long long x = rng_state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    rng_state = x;
    return x;
}

static double unif(void) { return (double)(rnd() >> 11) * (1.0 / 9007199254740992.0); }
static int below(int n) { return (int)(rnd() % (unsigned long long)n); }

static int quiet_log = 1;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    if (!quiet_log) {
        fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", (int)status,
                category ? category : "?", message ? message : "?");
    }
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static int nonfinite_ok = 0;
static int bad_status = 0;

static void check_status(fmi2Status s)
{
    if (s != fmi2OK && s != fmi2Warning && s != fmi2Discard && s != fmi2Error) {
        bad_status = 1;
    }
}

/* all Real outputs; a non-finite value with fmi2OK is a failure */
static void read_outputs(fmi2Component c)
{
    static fmi2ValueReference vr[MODEL_N_VARS];
    static fmi2Real val[MODEL_N_VARS];
    size_t n = 0, k;
    int i;
    fmi2Status s;
    for (i = 0; i < MODEL_N_VARS; ++i) {
        if (MODEL_VARS[i].type == MV_REAL && MODEL_VARS[i].causality == MC_OUTPUT) {
            vr[n++] = (fmi2ValueReference)i;
        }
    }
    s = fmi2GetReal(c, vr, n, val);
    check_status(s);
    if (s == fmi2OK) {
        for (k = 0; k < n; ++k) {
            if (!isfinite(val[k])) {
                nonfinite_ok = 1;
                fprintf(stderr, "non-finite output %s = %g with fmi2OK\n",
                        MODEL_VARS[vr[k]].name, val[k]);
            }
        }
    }
}

static double special_value(void)
{
    static const double values[] = {0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e300, -1e300,
                                    1e-7, -1.0, 1.0, 1e6};
    int k = below(14);
    if (k == 11) return NAN;
    if (k == 12) return INFINITY;
    if (k == 13) return -INFINITY;
    return values[k];
}

static double random_real(const ModelVarInfo *vi)
{
    double lo = vi->has_range ? vi->min : -1e3, hi = vi->has_range ? vi->max : 1e3;
    switch (below(9)) {
    case 0: case 6: case 7: case 8: return lo + (hi - lo) * unif();
    case 1: return below(2) ? lo : hi;
    case 2: return below(2) ? lo - (fabs(lo) + 1.0) * 1e-6 : hi + (fabs(hi) + 1.0) * 1e-6;
    case 3: return special_value();
    case 4: return vi->start * pow(10.0, 4.0 * unif() - 2.0);
    default: return (lo > 0.0 ? lo : 1e-9) * pow(10.0, 12.0 * unif());
    }
}

static int random_int(const ModelVarInfo *vi)
{
    int lo = vi->has_range ? (int)vi->min : -10, hi = vi->has_range ? (int)vi->max : 10;
    switch (below(4)) {
    case 0: return lo + below(hi - lo + 1);
    case 1: return below(2) ? lo - 1 - below(3) : hi + 1 + below(3);
    case 2: return below(2) ? -2147483647 - 1 : 2147483647;
    default: return (int)vi->start;
    }
}

static fmi2Component instantiate(void)
{
    return fmi2Instantiate("fuzz", fmi2CoSimulation, MODEL_GUID, "", &CALLBACKS, fmi2False,
                           fmi2False);
}

static double random_step(void)
{
    static const double steps[] = {0.1, 0.05, 0.01, 0.25, 1.0 / 3.0, 1.0, 0.37, 0.2};
    return below(3) ? steps[below(8)] : 0.001 + unif();
}

/* ------------------------------------------------------------------ params mode ---- */

static int run_params(void)
{
    fmi2Component c = instantiate();
    int n = 1 + below(8), k, steps, rc;
    double t = 0.0;
    if (c == NULL) {
        return EXIT_BAD_STATUS;
    }
    for (k = 0; k < n; ++k) {
        int vr;
        const ModelVarInfo *vi;
        do {
            vr = below(MODEL_N_VARS);
        } while (MODEL_VARS[vr].causality != MC_PARAMETER);
        vi = &MODEL_VARS[vr];
        {
            fmi2ValueReference r = (fmi2ValueReference)vr;
            if (vi->type == MV_REAL) {
                fmi2Real x = random_real(vi);
                check_status(fmi2SetReal(c, &r, 1, &x));
            } else if (vi->type == MV_INTEGER) {
                fmi2Integer x = random_int(vi);
                check_status(fmi2SetInteger(c, &r, 1, &x));
            } else {
                fmi2Boolean x = below(2);
                check_status(fmi2SetBoolean(c, &r, 1, &x));
            }
        }
    }
    check_status(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    check_status(fmi2EnterInitializationMode(c));
    if (fmi2ExitInitializationMode(c) != fmi2OK) {
        fmi2FreeInstance(c);
        return bad_status ? EXIT_BAD_STATUS : EXIT_REFUSED;
    }
    read_outputs(c);
    steps = 3 + below(10);
    for (k = 0; k < steps; ++k) {
        double h = random_step();
        fmi2Status s = fmi2DoStep(c, t, h, fmi2True);
        check_status(s);
        if (s != fmi2OK) {
            break;
        }
        t += h;
        read_outputs(c);
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    rc = bad_status ? EXIT_BAD_STATUS : (nonfinite_ok ? EXIT_NONFINITE : EXIT_RAN);
    return rc;
}

/* ------------------------------------------------------------------- calls mode ---- */

static const char *random_category(void)
{
    static const char *cats[] = {"logCalls", "logStatusError", "logStatusWarning", "logAll",
                                 "bogus", ""};
    return cats[below(6)];
}

static fmi2ValueReference random_vr(void)
{
    int k = below(10);
    if (k == 0) return (fmi2ValueReference)MODEL_N_VARS + (fmi2ValueReference)below(5);
    if (k == 1) return (fmi2ValueReference)0xFFFFFFFFu;
    return (fmi2ValueReference)below(MODEL_N_VARS);
}

static double call_step(void)
{
    switch (below(8)) {
    case 0: return 0.0;
    case 1: return -0.1;
    case 2: return NAN;
    case 3: return below(2) ? INFINITY : 1e300;
    case 4: return 5e-324;
    default: return random_step() * (below(4) ? 1.0 : 20.0);
    }
}

static void one_call(fmi2Component *inst, double *time, fmi2FMUstate *states)
{
    int which = below(2);
    fmi2Component c = inst[which];
    fmi2Status s = fmi2OK;
    fmi2ValueReference vr[3];
    fmi2Real rv[3];
    fmi2Integer iv[3];
    fmi2Boolean bv[3];
    size_t n = (size_t)below(4), k;
    int op = below(26);
    if (c == NULL && op != 0 && below(4) != 0) {
        op = 0; /* mostly create an instance first; sometimes call on NULL */
    }
    for (k = 0; k < 3; ++k) {
        vr[k] = random_vr();
        rv[k] = below(3) ? 1.0 + unif() : special_value();
        iv[k] = below(3) ? below(5) : -7;
        bv[k] = below(3);
    }
    switch (op) {
    case 0:
        if (c == NULL) {
            switch (below(6)) {
            case 0: inst[which] = fmi2Instantiate(NULL, fmi2CoSimulation, MODEL_GUID, "",
                                                  &CALLBACKS, fmi2False, fmi2False); break;
            case 1: inst[which] = fmi2Instantiate("x", fmi2CoSimulation, "{wrong}", "",
                                                  &CALLBACKS, fmi2False, fmi2False); break;
            case 2: inst[which] = fmi2Instantiate("x", fmi2ModelExchange, MODEL_GUID, "",
                                                  &CALLBACKS, fmi2False, fmi2True); break;
            case 3: inst[which] = fmi2Instantiate("x", fmi2CoSimulation, MODEL_GUID, "",
                                                  NULL, fmi2False, fmi2False); break;
            default: inst[which] = instantiate(); break;
            }
            time[which] = 0.0;
        }
        return;
    case 1:
        if (states[which] != NULL) {
            fmi2FreeFMUstate(c, &states[which]);
        }
        fmi2FreeInstance(c);
        inst[which] = NULL;
        states[which] = NULL;
        return;
    case 2: {
        const char *cats[3];
        for (k = 0; k < 3; ++k) cats[k] = random_category();
        s = fmi2SetDebugLogging(c, below(2), n, below(4) ? cats : NULL);
        break;
    }
    case 3: {
        double start = below(5) ? 0.0 : special_value();
        s = fmi2SetupExperiment(c, below(2), 1e-6, start, below(2), below(2) ? 146.3 : -1.0);
        if (s == fmi2OK) time[which] = start;
        break;
    }
    case 4: s = fmi2EnterInitializationMode(c); break;
    case 5: s = fmi2ExitInitializationMode(c); break;
    case 6: s = fmi2Terminate(c); break;
    case 7: s = fmi2Reset(c); time[which] = 0.0; break;
    case 8: s = fmi2SetReal(c, below(8) ? vr : NULL, n, below(8) ? rv : NULL); break;
    case 9: s = fmi2SetInteger(c, vr, n, iv); break;
    case 10: s = fmi2SetBoolean(c, vr, n, bv); break;
    case 11:
        s = fmi2GetReal(c, below(8) ? vr : NULL, n, below(8) ? rv : NULL);
        if (s == fmi2OK && below(8)) {
            for (k = 0; k < n; ++k) {
                if (vr[k] < (fmi2ValueReference)MODEL_N_VARS &&
                    MODEL_VARS[vr[k]].causality == MC_OUTPUT && !isfinite(rv[k])) {
                    nonfinite_ok = 1;
                }
            }
        }
        break;
    case 12: s = fmi2GetInteger(c, vr, n, iv); break;
    case 13: s = fmi2GetBoolean(c, vr, n, bv); break;
    case 14: {
        fmi2String str[3] = {"a", "b", "c"};
        s = below(2) ? fmi2GetString(c, vr, n, str) : fmi2SetString(c, vr, n, str);
        break;
    }
    case 15:
    case 16:
    case 17: {
        double h = call_step();
        double t = below(8) ? time[which] : time[which] + 1.0;
        s = fmi2DoStep(c, t, h, fmi2True);
        if (s == fmi2OK) {
            time[which] = t + h;
            read_outputs(c);
        } else if (s == fmi2Discard) {
            fmi2Real last = 0.0;
            fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last);
            time[which] = last;
        }
        break;
    }
    case 18: s = fmi2GetFMUstate(c, below(8) ? &states[which] : NULL); break;
    case 19: s = fmi2SetFMUstate(c, states[which]); if (s == fmi2OK) {
            fmi2Real last = 0.0;
            fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last);
            time[which] = last;
        }
        break;
    case 20: s = fmi2FreeFMUstate(c, &states[which]); break;
    case 21: {
        size_t size = 0;
        if (states[which] == NULL || fmi2SerializedFMUstateSize(c, states[which], &size) !=
            fmi2OK || size == 0) {
            s = fmi2SerializedFMUstateSize(c, states[which], below(2) ? &size : NULL);
            break;
        }
        {
            fmi2Byte *buf = (fmi2Byte *)malloc(size);
            fmi2FMUstate st = NULL;
            size_t used = size;
            if (buf == NULL) break;
            s = fmi2SerializeFMUstate(c, states[which], buf, size);
            check_status(s);
            if (below(4) != 0) { /* corrupt it */
                int flips = 1 + below(8), f;
                for (f = 0; f < flips; ++f) {
                    buf[rnd() % size] ^= (fmi2Byte)(1 + below(255));
                }
            }
            if (below(6) == 0) used = size - 1 - (size_t)below((int)(size > 8 ? 8 : 1));
            s = fmi2DeSerializeFMUstate(c, buf, used, below(2) ? &st : &states[which]);
            check_status(s);
            if (s == fmi2OK && st != NULL) {
                s = fmi2SetFMUstate(c, st);
                check_status(s);
                if (s == fmi2OK) {
                    fmi2Real last = 0.0;
                    fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last);
                    time[which] = last;
                }
                fmi2FreeFMUstate(c, &st);
            }
            free(buf);
        }
        break;
    }
    case 22: {
        fmi2Status st;
        fmi2Real r;
        fmi2Boolean b;
        fmi2Integer i;
        fmi2String str;
        s = fmi2GetStatus(c, fmi2DoStepStatus, below(2) ? &st : NULL);
        check_status(s);
        s = fmi2GetRealStatus(c, (fmi2StatusKind)below(5), below(2) ? &r : NULL);
        check_status(s);
        s = fmi2GetBooleanStatus(c, (fmi2StatusKind)below(5), &b);
        check_status(s);
        s = fmi2GetIntegerStatus(c, (fmi2StatusKind)below(5), &i);
        check_status(s);
        s = fmi2GetStringStatus(c, (fmi2StatusKind)below(5), &str);
        break;
    }
    case 23: s = fmi2CancelStep(c); break;
    case 24: {
        fmi2Real dv[3] = {1, 1, 1}, out[3];
        fmi2Integer order[3] = {1, 1, 1};
        s = below(2) ? fmi2GetDirectionalDerivative(c, vr, n, vr, n, dv, out)
                     : fmi2SetRealInputDerivatives(c, vr, n, order, dv);
        break;
    }
    default:
        if (c != NULL) {
            read_outputs(c);
        }
        return;
    }
    check_status(s);
}

static int run_calls(void)
{
    fmi2Component inst[2] = {NULL, NULL};
    fmi2FMUstate states[2] = {NULL, NULL};
    double time[2] = {0.0, 0.0};
    int n = 10 + below(51), k;
    for (k = 0; k < n; ++k) {
        one_call(inst, time, states);
    }
    for (k = 0; k < 2; ++k) {
        if (states[k] != NULL) {
            fmi2FreeFMUstate(inst[k], &states[k]);
        }
        fmi2FreeInstance(inst[k]);
    }
    return bad_status ? EXIT_BAD_STATUS : (nonfinite_ok ? EXIT_NONFINITE : EXIT_RAN);
}

/* ------------------------------------------------------------------------- main ---- */

int main(int argc, char **argv)
{
    int calls, n, i, refused = 0, ran = 0, crashed = 0, nonfinite = 0, sanitizer = 0;
    int bad = 0;
    unsigned long long seed;
    if (argc < 4) {
        fprintf(stderr, "usage: fuzz params|calls N SEED [verbose]\n");
        return 2;
    }
    calls = strcmp(argv[1], "calls") == 0;
    n = atoi(argv[2]);
    seed = strtoull(argv[3], NULL, 10);
    quiet_log = argc < 5;
    for (i = 0; i < n; ++i) {
        pid_t pid;
        int status = 0;
        fflush(stdout);
        fflush(stderr);
        pid = fork();
        if (pid == 0) {
            /* the stream of case i: a mixed seed, never 0 */
            rng_state = (seed + (unsigned long long)i) * 0x9E3779B97F4A7C15ull + 1ull;
            rnd();
            _exit(calls ? run_calls() : run_params());
        }
        if (pid < 0 || waitpid(pid, &status, 0) != pid) {
            fprintf(stderr, "fork failed\n");
            return 2;
        }
        if (WIFSIGNALED(status)) {
            crashed += 1;
            fprintf(stderr, "case %d (seed %llu): signal %d\n", i, seed, WTERMSIG(status));
            continue;
        }
        switch (WEXITSTATUS(status)) {
        case EXIT_REFUSED: refused += 1; break;
        case EXIT_RAN: ran += 1; break;
        case EXIT_NONFINITE:
            ran += 1;
            nonfinite += 1;
            fprintf(stderr, "case %d: non-finite output with fmi2OK\n", i);
            break;
        case EXIT_BAD_STATUS:
            bad += 1;
            fprintf(stderr, "case %d: invalid status\n", i);
            break;
        case SANITIZER_EXIT:
            sanitizer += 1;
            fprintf(stderr, "case %d: sanitizer report\n", i);
            break;
        default:
            crashed += 1;
            fprintf(stderr, "case %d: exit code %d\n", i, WEXITSTATUS(status));
            break;
        }
    }
    printf("%s tried %d refused %d ran %d crashed %d nonfinite_ok %d sanitizer %d "
           "bad_status %d\n", calls ? "calls" : "params", n, refused, ran, crashed, nonfinite,
           sanitizer, bad);
    return 0;
}
