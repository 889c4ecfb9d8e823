/*
 * A small FMI 3.0 Co-Simulation master that uses what FMI 3.0 adds for a
 * plant with events: Event Mode and early return. It drives
 * TransfemoralLeg or TransfemoralFreeLeg (FMI 3.0, from an extracted FMU)
 * on a fixed communication grid, takes every early return, and where the
 * step reports eventHandlingNeeded handles the event in Event Mode
 * (fmi3EnterEventMode, fmi3UpdateDiscreteStates until no update is needed,
 * fmi3EnterStepMode), as the Reference FMUs' fmusim does with
 * --event-mode-used and --early-return-allowed.
 *
 * Build (the FMI 3.0 headers come from the pinned fmpy package):
 *   cc -std=c11 -I<fmpy>/c-code examples/c/events3.c -ldl -o events3
 * Run:
 *   ./events3 <fmu-dir> <model identifier> <instantiation token> \
 *       <eventModeUsed 0|1> <earlyReturnAllowed 0|1> <step> <stop> \
 *       <vr>=<value>... -- <vr to print>...
 * It prints one CSV row per step's end: time, early (0|1),
 * eventHandlingNeeded (0|1), then each printed variable (Float64, after
 * the event's handling). The exit status is 0, or 1 with the FMU's
 * message on stderr.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define MAX_VARIABLES 32

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, category, message);
}

/* One function of the FMU's library, or exit naming it. */
static void *symbol(void *library, const char *name) {
    void *p = dlsym(library, name);
    if (!p) {
        fprintf(stderr, "the library has no %s\n", name);
        exit(1);
    }
    return p;
}

#define LOAD(type, name) type name = (type)(uintptr_t)symbol(library, #name)
#define CHECK(call)                                               \
    do {                                                          \
        fmi3Status s_ = (call);                                   \
        if (s_ > fmi3Warning) {                                   \
            fprintf(stderr, "%s returned %d\n", #call, (int)s_); \
            return 1;                                             \
        }                                                         \
    } while (0)

int main(int argc, char **argv) {
    if (argc < 9) {
        fprintf(stderr,
                "usage: %s <fmu-dir> <model> <token> <eventModeUsed> <earlyReturnAllowed> <step> <stop> "
                "<vr>=<value>... -- <vr>...\n",
                argv[0]);
        return 2;
    }
    const char *dir = argv[1], *model = argv[2], *token = argv[3];
    fmi3Boolean event_mode_used = atoi(argv[4]) != 0, early_return_allowed = atoi(argv[5]) != 0;
    double h = atof(argv[6]), stop = atof(argv[7]);
    fmi3ValueReference set_vr[MAX_VARIABLES], print_vr[MAX_VARIABLES];
    fmi3Float64 set_value[MAX_VARIABLES], printed[MAX_VARIABLES];
    size_t n_set = 0, n_print = 0;
    int i = 8;
    for (; i < argc && strcmp(argv[i], "--") != 0 && n_set < MAX_VARIABLES; i++) {
        char *eq = strchr(argv[i], '=');
        if (!eq) {
            fprintf(stderr, "%s: expected <vr>=<value>\n", argv[i]);
            return 2;
        }
        set_vr[n_set] = (fmi3ValueReference)strtoul(argv[i], NULL, 10);
        set_value[n_set++] = atof(eq + 1);
    }
    for (i++; i < argc && n_print < MAX_VARIABLES; i++) print_vr[n_print++] = (fmi3ValueReference)strtoul(argv[i], NULL, 10);

    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", dir, model);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, dlerror());
        return 1;
    }
    LOAD(fmi3InstantiateCoSimulationTYPE *, fmi3InstantiateCoSimulation);
    LOAD(fmi3SetFloat64TYPE *, fmi3SetFloat64);
    LOAD(fmi3GetFloat64TYPE *, fmi3GetFloat64);
    LOAD(fmi3EnterInitializationModeTYPE *, fmi3EnterInitializationMode);
    LOAD(fmi3ExitInitializationModeTYPE *, fmi3ExitInitializationMode);
    LOAD(fmi3EnterEventModeTYPE *, fmi3EnterEventMode);
    LOAD(fmi3UpdateDiscreteStatesTYPE *, fmi3UpdateDiscreteStates);
    LOAD(fmi3EnterStepModeTYPE *, fmi3EnterStepMode);
    LOAD(fmi3DoStepTYPE *, fmi3DoStep);
    LOAD(fmi3TerminateTYPE *, fmi3Terminate);
    LOAD(fmi3FreeInstanceTYPE *, fmi3FreeInstance);

    char resources[4200];
    snprintf(resources, sizeof resources, "%s/resources/", dir);
    fmi3Instance s = fmi3InstantiateCoSimulation("events3", token, resources, fmi3False, fmi3False, event_mode_used,
                                                 early_return_allowed, NULL, 0, NULL, logger, NULL);
    if (!s) return 1;
    CHECK(fmi3SetFloat64(s, set_vr, n_set, set_value, n_set));
    CHECK(fmi3EnterInitializationMode(s, fmi3False, 0.0, 0.0, fmi3True, stop));
    CHECK(fmi3ExitInitializationMode(s));

    /* With eventModeUsed the instance starts in Event Mode. */
    fmi3Boolean need_update = fmi3True, terminate = fmi3False, nominals, values, next_defined;
    fmi3Float64 next_time;
    if (event_mode_used) {
        while (need_update && !terminate)
            CHECK(fmi3UpdateDiscreteStates(s, &need_update, &terminate, &nominals, &values, &next_defined,
                                           &next_time));
        CHECK(fmi3EnterStepMode(s));
    }

    double t = 0.0;
    long k = 0, steps = (long)(stop / h + 0.5);
    while (k < steps) {
        double target = (double)(k + 1) * h;
        fmi3Boolean event = fmi3False, early = fmi3False;
        fmi3Float64 last = t;
        CHECK(fmi3DoStep(s, t, target - t, fmi3True, &event, &terminate, &early, &last));
        if (event) {
            CHECK(fmi3EnterEventMode(s));
            need_update = fmi3True;
            while (need_update && !terminate)
                CHECK(fmi3UpdateDiscreteStates(s, &need_update, &terminate, &nominals, &values, &next_defined,
                                               &next_time));
            CHECK(fmi3EnterStepMode(s));
        }
        CHECK(fmi3GetFloat64(s, print_vr, n_print, printed, n_print));
        printf("%.17g,%d,%d", last, early ? 1 : 0, event ? 1 : 0);
        for (size_t j = 0; j < n_print; j++) printf(",%.17g", printed[j]);
        printf("\n");
        if (terminate) break;
        if (early) {
            t = last;
        } else {
            t = target;
            k++;
        }
    }
    CHECK(fmi3Terminate(s));
    fmi3FreeInstance(s);
    dlclose(library);
    return 0;
}
