/*
 * host.c -- a plain C co-simulation master for the tests (tests/test_fmu_steps.py,
 * tests/test_fmu_portable.py): no Python, no fmpy, only libc and the dynamic loader.
 *
 *   host [--global] [--stop-time-defined] START STOP H  FMU [FMU ...]
 *
 * Each FMU argument is "VERSION:LIBRARY:TOKEN:VRS": VERSION 2 or 3, the shared library of
 * the FMU's binary, its GUID / instantiation token, and a comma-separated list of Real
 * (Float64) value references to print. All FMUs are loaded first (dlopen RTLD_NOW, with
 * RTLD_GLOBAL under --global), instantiated and initialised, then stepped together from
 * START with communication steps H (the last one shortened to end at STOP). After
 * initialisation and after every step one line per FMU is printed:
 *
 *   <fmu index> <time> <value> <value> ...      (%.17g)
 *
 * and a step that does not answer OK prints "<fmu index> status <code> <time>" and ends
 * that FMU's run (fmi2Discard / terminateSimulation end it normally). Exit code 0 unless
 * loading, instantiation or initialisation failed.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAX_FMUS 4
#define MAX_VRS 64

typedef struct {
    int version;
    void *lib;
    char token[128];
    unsigned vr[MAX_VRS];
    size_t nvr;
    int running;
    double t;
    void *inst;
    /* FMI 2.0 */
    fmi2InstantiateTYPE *i2;
    fmi2SetupExperimentTYPE *setup2;
    fmi2EnterInitializationModeTYPE *enter2;
    fmi2ExitInitializationModeTYPE *exit2;
    fmi2DoStepTYPE *step2;
    fmi2GetRealTYPE *get2;
    fmi2TerminateTYPE *term2;
    fmi2FreeInstanceTYPE *free2;
    /* FMI 3.0 */
    fmi3InstantiateCoSimulationTYPE *i3;
    fmi3EnterInitializationModeTYPE *enter3;
    fmi3ExitInitializationModeTYPE *exit3;
    fmi3DoStepTYPE *step3;
    fmi3GetFloat64TYPE *get3;
    fmi3TerminateTYPE *term3;
    fmi3FreeInstanceTYPE *free3;
} Fmu;

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...)
{
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", name, (int)status, category, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    (void)env;
    fprintf(stderr, "[fmi3 %d %s] %s\n", (int)status, category, message);
}

static void *sym(Fmu *f, const char *name)
{
    void *p = dlsym(f->lib, name);
    if (p == NULL) {
        fprintf(stderr, "missing symbol %s: %s\n", name, dlerror());
        exit(2);
    }
    return p;
}

static void parse(Fmu *f, char *spec, int global)
{
    char *version = strtok(spec, ":");
    char *lib = strtok(NULL, ":");
    char *token = strtok(NULL, ":");
    char *vrs = strtok(NULL, ":");
    char *v;
    if (version == NULL || lib == NULL || token == NULL || vrs == NULL) {
        fprintf(stderr, "bad FMU argument\n");
        exit(2);
    }
    f->version = atoi(version);
    snprintf(f->token, sizeof f->token, "%s", token);
    for (v = strtok(vrs, ","); v != NULL && f->nvr < MAX_VRS; v = strtok(NULL, ",")) {
        f->vr[f->nvr++] = (unsigned)strtoul(v, NULL, 10);
    }
    f->lib = dlopen(lib, RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
    if (f->lib == NULL) {
        fprintf(stderr, "dlopen failed: %s\n", dlerror());
        exit(2);
    }
    if (f->version == 2) {
        f->i2 = (fmi2InstantiateTYPE *)sym(f, "fmi2Instantiate");
        f->setup2 = (fmi2SetupExperimentTYPE *)sym(f, "fmi2SetupExperiment");
        f->enter2 = (fmi2EnterInitializationModeTYPE *)sym(f, "fmi2EnterInitializationMode");
        f->exit2 = (fmi2ExitInitializationModeTYPE *)sym(f, "fmi2ExitInitializationMode");
        f->step2 = (fmi2DoStepTYPE *)sym(f, "fmi2DoStep");
        f->get2 = (fmi2GetRealTYPE *)sym(f, "fmi2GetReal");
        f->term2 = (fmi2TerminateTYPE *)sym(f, "fmi2Terminate");
        f->free2 = (fmi2FreeInstanceTYPE *)sym(f, "fmi2FreeInstance");
    } else {
        f->i3 = (fmi3InstantiateCoSimulationTYPE *)sym(f, "fmi3InstantiateCoSimulation");
        f->enter3 = (fmi3EnterInitializationModeTYPE *)sym(f, "fmi3EnterInitializationMode");
        f->exit3 = (fmi3ExitInitializationModeTYPE *)sym(f, "fmi3ExitInitializationMode");
        f->step3 = (fmi3DoStepTYPE *)sym(f, "fmi3DoStep");
        f->get3 = (fmi3GetFloat64TYPE *)sym(f, "fmi3GetFloat64");
        f->term3 = (fmi3TerminateTYPE *)sym(f, "fmi3Terminate");
        f->free3 = (fmi3FreeInstanceTYPE *)sym(f, "fmi3FreeInstance");
    }
}

static void print_row(int index, Fmu *f)
{
    double values[MAX_VRS];
    size_t k;
    int rc = f->version == 2 ? (int)f->get2(f->inst, f->vr, f->nvr, values)
                             : (int)f->get3(f->inst, f->vr, f->nvr, values, f->nvr);
    if (rc != 0) {
        printf("%d getstatus %d %.17g\n", index, rc, f->t);
        return;
    }
    printf("%d %.17g", index, f->t);
    for (k = 0; k < f->nvr; ++k) {
        printf(" %.17g", values[k]);
    }
    printf("\n");
}

int main(int argc, char **argv)
{
    static fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
    Fmu fmus[MAX_FMUS];
    int n = 0, a = 1, global = 0, stop_defined = 0, k, live;
    double start, stop, h;
    long long step = 0;
    memset(fmus, 0, sizeof fmus);
    for (; a < argc && strncmp(argv[a], "--", 2) == 0; ++a) {
        if (strcmp(argv[a], "--global") == 0) {
            global = 1;
        } else if (strcmp(argv[a], "--stop-time-defined") == 0) {
            stop_defined = 1;
        }
    }
    if (argc - a < 4) {
        fprintf(stderr, "usage: host [--global] [--stop-time-defined] START STOP H FMU...\n");
        return 2;
    }
    start = strtod(argv[a], NULL);
    stop = strtod(argv[a + 1], NULL);
    h = strtod(argv[a + 2], NULL);
    for (a += 3; a < argc && n < MAX_FMUS; ++a, ++n) {
        parse(&fmus[n], argv[a], global);
    }
    for (k = 0; k < n; ++k) {
        Fmu *f = &fmus[k];
        char name[16];
        snprintf(name, sizeof name, "fmu%d", k);
        if (f->version == 2) {
            f->inst = f->i2(name, fmi2CoSimulation, f->token, "", &cb, fmi2False, fmi2False);
            if (f->inst == NULL || f->setup2(f->inst, fmi2False, 0.0, start,
                                             stop_defined ? fmi2True : fmi2False, stop) ||
                f->enter2(f->inst) || f->exit2(f->inst)) {
                fprintf(stderr, "initialisation of FMU %d failed\n", k);
                return 1;
            }
        } else {
            f->inst = f->i3(name, f->token, "", fmi3False, fmi3False, fmi3False, fmi3False,
                            NULL, 0, NULL, logger3, NULL);
            if (f->inst == NULL ||
                f->enter3(f->inst, fmi3False, 0.0, start, stop_defined ? fmi3True : fmi3False,
                          stop) || f->exit3(f->inst)) {
                fprintf(stderr, "initialisation of FMU %d failed\n", k);
                return 1;
            }
        }
        f->t = start;
        f->running = 1;
        print_row(k, f);
    }
    do {
        double next = start + (double)(step + 1) * h;
        live = 0;
        if (next > stop) {
            next = stop;
        }
        for (k = 0; k < n; ++k) {
            Fmu *f = &fmus[k];
            int rc;
            if (!f->running || !(next > f->t)) {
                continue;
            }
            if (f->version == 2) {
                rc = (int)f->step2(f->inst, f->t, next - f->t, fmi2True);
            } else {
                fmi3Boolean ev = fmi3False, term = fmi3False, early = fmi3False;
                double last = f->t;
                rc = (int)f->step3(f->inst, f->t, next - f->t, fmi3True, &ev, &term, &early,
                                   &last);
                if (rc == 0 && term) {
                    f->t = last;
                    printf("%d status terminate %.17g\n", k, last);
                    print_row(k, f);
                    f->running = 0;
                    continue;
                }
            }
            if (rc != 0) {
                printf("%d status %d %.17g\n", k, rc, f->t);
                f->running = 0;
                continue;
            }
            f->t = next;
            print_row(k, f);
            live = 1;
        }
        step += 1;
    } while (live && start + (double)step * h < stop);
    for (k = 0; k < n; ++k) {
        Fmu *f = &fmus[k];
        if (f->version == 2) {
            f->term2(f->inst);
            f->free2(f->inst);
        } else {
            f->term3(f->inst);
            f->free3(f->inst);
        }
    }
    return 0;
}
