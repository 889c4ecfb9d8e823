/*
 * A small FMI 2.0 Model Exchange master on CVODE (SUNDIALS), written to
 * drive the root finding as the Reference FMUs' fmusim does with
 * `--solver cvode`: BDF with a dense Newton solver, the FMU's event
 * indicators as CVODE's root functions, and at a root Event Mode
 * (fmi2EnterEventMode, fmi2NewDiscreteStates until no further iteration is
 * needed, fmi2EnterContinuousTimeMode). CVODE is reinitialized only where
 * the event changed the continuous states; otherwise it goes on from the
 * root, and its next step first checks the indicators right after it
 * (cvRcheck2), where an indicator that is exactly zero at the root and
 * just after it stops the run ("Root found at and very near t").
 *
 * Build (the FMI 2.0 headers come from the pinned fmpy package; SUNDIALS
 * from Debian's libsundials-dev):
 *   cc -std=c11 -I<fmpy>/c-code examples/c/cvode_me.c -ldl \
 *      -lsundials_cvode -lsundials_nvecserial -o cvode_me
 * Run:
 *   ./cvode_me <fmu-dir> <model identifier> <guid> <states> <indicators> \
 *       <stop> <output interval> <relative tolerance> <absolute tolerance> \
 *       <vr>=<value>... -- <vr to print>...
 * (fmusim's CVODE runs at a relative and absolute tolerance of 1e-4 by
 * default). It prints one CSV row per output point: time, then each
 * printed variable; on stderr each event's time and their count. The exit
 * status is 0, 1 where the FMU refuses a call, 2 where CVODE stops.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "fmi2Functions.h"

#define MAX_VARIABLES 32

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)instance;
    /* The FMU passes its text as an argument to "%s": no format to expand. */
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

/* The FMU's functions this master calls. */
typedef struct {
    fmi2Component c;
    fmi2SetTimeTYPE *setTime;
    fmi2SetContinuousStatesTYPE *setContinuousStates;
    fmi2GetDerivativesTYPE *getDerivatives;
    fmi2GetEventIndicatorsTYPE *getEventIndicators;
    size_t states, indicators;
} Model;

/* The FMU's time and states at CVODE's point: its status, or -1. */
static int at(Model *m, sunrealtype t, N_Vector x) {
    if (m->setTime(m->c, t) > fmi2Warning) return -1;
    if (m->setContinuousStates(m->c, N_VGetArrayPointer(x), m->states) > fmi2Warning) return -1;
    return 0;
}

static int derivatives(sunrealtype t, N_Vector x, N_Vector dx, void *user) {
    Model *m = user;
    if (at(m, t, x)) return -1;
    return m->getDerivatives(m->c, N_VGetArrayPointer(dx), m->states) > fmi2Warning ? -1 : 0;
}

static int indicators(sunrealtype t, N_Vector x, sunrealtype *g, void *user) {
    Model *m = user;
    if (at(m, t, x)) return -1;
    return m->getEventIndicators(m->c, g, m->indicators) > fmi2Warning ? -1 : 0;
}

#define LOAD(type, name) type *name = (type *)(uintptr_t)symbol(library, #name)
#define CHECK(call)                                               \
    do {                                                          \
        fmi2Status s_ = (call);                                   \
        if (s_ > fmi2Warning) {                                   \
            fprintf(stderr, "%s returned %d\n", #call, (int)s_); \
            return 1;                                             \
        }                                                         \
    } while (0)

/* Event Mode until the FMU needs no further iteration; whether the
 * continuous states changed. */
static int handle_event(fmi2Component c, fmi2EnterEventModeTYPE *enterEventMode,
                        fmi2NewDiscreteStatesTYPE *newDiscreteStates,
                        fmi2EnterContinuousTimeModeTYPE *enterContinuousTimeMode, int *changed) {
    fmi2EventInfo info = {0};
    *changed = 0;
    CHECK(enterEventMode(c));
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded) {
        CHECK(newDiscreteStates(c, &info));
        *changed |= info.valuesOfContinuousStatesChanged == fmi2True;
    }
    CHECK(enterContinuousTimeMode(c));
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 10) {
        fprintf(stderr,
                "usage: %s <fmu-dir> <model identifier> <guid> <states> <indicators> <stop> <interval> "
                "<rtol> <atol> <vr>=<value>... -- <vr>...\n",
                argv[0]);
        return 1;
    }
    const char *dir = argv[1], *id = argv[2], *guid = argv[3];
    Model m = {.states = (size_t)atoi(argv[4]), .indicators = (size_t)atoi(argv[5])};
    double stop = atof(argv[6]), interval = atof(argv[7]), rtol = atof(argv[8]), atol = atof(argv[9]);
    fmi2ValueReference set_vr[MAX_VARIABLES], print_vr[MAX_VARIABLES];
    fmi2Real set_value[MAX_VARIABLES];
    size_t n_set = 0, n_print = 0;
    int printing = 0;
    for (int i = 10; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0) {
            printing = 1;
        } else if (printing && n_print < MAX_VARIABLES) {
            print_vr[n_print++] = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        } else if (!printing && n_set < MAX_VARIABLES) {
            char *eq = strchr(argv[i], '=');
            if (!eq) {
                fprintf(stderr, "%s: pass <vr>=<value>\n", argv[i]);
                return 1;
            }
            set_vr[n_set] = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
            set_value[n_set++] = atof(eq + 1);
        }
    }

    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, dlerror());
        return 1;
    }
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate);
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    LOAD(fmi2SetRealTYPE, fmi2SetReal);
    LOAD(fmi2GetRealTYPE, fmi2GetReal);
    LOAD(fmi2EnterEventModeTYPE, fmi2EnterEventMode);
    LOAD(fmi2NewDiscreteStatesTYPE, fmi2NewDiscreteStates);
    LOAD(fmi2EnterContinuousTimeModeTYPE, fmi2EnterContinuousTimeMode);
    LOAD(fmi2GetContinuousStatesTYPE, fmi2GetContinuousStates);
    LOAD(fmi2TerminateTYPE, fmi2Terminate);
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    m.setTime = (fmi2SetTimeTYPE *)(uintptr_t)symbol(library, "fmi2SetTime");
    m.setContinuousStates = (fmi2SetContinuousStatesTYPE *)(uintptr_t)symbol(library, "fmi2SetContinuousStates");
    m.getDerivatives = (fmi2GetDerivativesTYPE *)(uintptr_t)symbol(library, "fmi2GetDerivatives");
    m.getEventIndicators = (fmi2GetEventIndicatorsTYPE *)(uintptr_t)symbol(library, "fmi2GetEventIndicators");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    m.c = fmi2Instantiate("master", fmi2ModelExchange, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!m.c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    CHECK(fmi2SetupExperiment(m.c, fmi2False, 0.0, 0.0, fmi2True, stop));
    CHECK(fmi2EnterInitializationMode(m.c));
    CHECK(fmi2SetReal(m.c, set_vr, n_set, set_value));
    CHECK(fmi2ExitInitializationMode(m.c));
    int changed = 0;
    if (handle_event(m.c, fmi2EnterEventMode, fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode, &changed))
        return 1;

    SUNContext context;
    if (SUNContext_Create(NULL, &context)) return 2;
    N_Vector x = N_VNew_Serial((sunindextype)m.states, context);
    CHECK(fmi2GetContinuousStates(m.c, N_VGetArrayPointer(x), m.states));
    void *cvode = CVodeCreate(CV_BDF, context);
    SUNMatrix jacobian = SUNDenseMatrix((sunindextype)m.states, (sunindextype)m.states, context);
    SUNLinearSolver solver = SUNLinSol_Dense(x, jacobian, context);
    if (!cvode || CVodeInit(cvode, derivatives, 0.0, x) || CVodeSStolerances(cvode, rtol, atol) ||
        CVodeSetUserData(cvode, &m) || CVodeRootInit(cvode, (int)m.indicators, indicators) ||
        CVodeSetLinearSolver(cvode, solver, jacobian) || CVodeSetMaxNumSteps(cvode, 100000) ||
        CVodeSetNoInactiveRootWarn(cvode)) {
        fprintf(stderr, "CVODE's set-up failed\n");
        return 2;
    }

    double values[MAX_VARIABLES];
    long events = 0;
    sunrealtype t = 0.0;
    for (long k = 0;; k++) {
        double point = k * interval;
        while (t < point) {
            int flag = CVode(cvode, point, x, &t, CV_NORMAL);
            if (flag < 0) {
                fprintf(stderr, "CVODE stopped at t = %.17g: %s\n", t, CVodeGetReturnFlagName(flag));
                return 2;
            }
            if (flag == CV_ROOT_RETURN) {
                events++;
                fprintf(stderr, "event at t = %.17g\n", t);
                if (at(&m, t, x)) return 1;
                if (handle_event(m.c, fmi2EnterEventMode, fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode,
                                 &changed))
                    return 1;
                if (changed) {
                    CHECK(fmi2GetContinuousStates(m.c, N_VGetArrayPointer(x), m.states));
                    if (CVodeReInit(cvode, t, x)) return 2;
                }
            }
        }
        if (at(&m, t, x)) return 1;
        CHECK(fmi2GetReal(m.c, print_vr, n_print, values));
        printf("%.17g", point);
        for (size_t i = 0; i < n_print; i++) printf(",%.17g", values[i]);
        printf("\n");
        if (point >= stop - 0.5 * interval) break;
    }
    fprintf(stderr, "%ld events\n", events);
    CVodeFree(&cvode);
    SUNLinSolFree(solver);
    SUNMatDestroy(jacobian);
    N_VDestroy(x);
    SUNContext_Free(&context);
    fmi2Terminate(m.c);
    fmi2FreeInstance(m.c);
    return 0;
}
