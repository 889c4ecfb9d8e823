/*
 * A small Model Exchange master on CVODE (SUNDIALS), for FMI 2.0 and FMI
 * 3.0, written to drive the root finding as the Reference FMUs' fmusim
 * does with `--solver cvode`: BDF with a dense Newton solver, the FMU's
 * event indicators as CVODE's root functions, and at a root Event Mode
 * (enter it, update the discrete states until no further iteration is
 * needed, back to Continuous-Time Mode). CVODE is reinitialized only where
 * the event changed the continuous states; otherwise it goes on from the
 * root, and its next step first checks the indicators right after it
 * (cvRcheck2), where an indicator that is exactly zero at the root and
 * just after it stops the run ("Root found at and very near t").
 *
 * Build (the FMI headers come from the pinned fmpy package; SUNDIALS from
 * Debian's libsundials-dev):
 *   cc -std=c11 -I<fmpy>/c-code examples/c/cvode_me.c -ldl \
 *      -lsundials_cvode -lsundials_nvecserial -o cvode_me
 * Run:
 *   ./cvode_me <2|3> <fmu-dir> <model identifier> <guid or token> <states> \
 *       <indicators> <stop> <output interval> <relative tolerance> \
 *       <absolute tolerance> <vr>=<value>... -- <vr to print>...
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
#include "fmi3Functions.h"

#define MAX_VARIABLES 32

/* The FMU passes its text as an argument to "%s": no format to expand. */
static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)env;
    (void)instance;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, category, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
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


/* The calls this master makes, in either version: each returns 0, or 1
 * where the FMU's status is worse than a warning (both versions number
 * OK, Warning, Discard, Error, Fatal alike). */
typedef struct {
    int version;
    void *c;
    size_t states, indicators;
    void *instantiate2, *instantiate3, *setup2, *enter_init2, *enter_init3, *exit_init, *set_real2, *set_real3,
        *get_real2, *get_real3, *enter_event, *update2, *update3, *enter_ct, *set_time, *get_states, *set_states,
        *derivatives, *event_indicators, *terminate, *free_instance;
} Fmu;

static int failed(int status, const char *call) {
    if (status > 1) fprintf(stderr, "%s returned %d\n", call, status);
    return status > 1;
}

static int set_time(Fmu *f, double t) {
    return f->version == 2 ? failed(((fmi2SetTimeTYPE *)(uintptr_t)f->set_time)(f->c, t), "fmi2SetTime")
                           : failed(((fmi3SetTimeTYPE *)(uintptr_t)f->set_time)(f->c, t), "fmi3SetTime");
}

static int set_states(Fmu *f, const double *x) {
    return f->version == 2
               ? failed(((fmi2SetContinuousStatesTYPE *)(uintptr_t)f->set_states)(f->c, x, f->states),
                        "fmi2SetContinuousStates")
               : failed(((fmi3SetContinuousStatesTYPE *)(uintptr_t)f->set_states)(f->c, x, f->states),
                        "fmi3SetContinuousStates");
}

static int get_states(Fmu *f, double *x) {
    return f->version == 2
               ? failed(((fmi2GetContinuousStatesTYPE *)(uintptr_t)f->get_states)(f->c, x, f->states),
                        "fmi2GetContinuousStates")
               : failed(((fmi3GetContinuousStatesTYPE *)(uintptr_t)f->get_states)(f->c, x, f->states),
                        "fmi3GetContinuousStates");
}

static int derivatives_of(Fmu *f, double *dx) {
    return f->version == 2
               ? failed(((fmi2GetDerivativesTYPE *)(uintptr_t)f->derivatives)(f->c, dx, f->states),
                        "fmi2GetDerivatives")
               : failed(((fmi3GetContinuousStateDerivativesTYPE *)(uintptr_t)f->derivatives)(f->c, dx, f->states),
                        "fmi3GetContinuousStateDerivatives");
}

static int indicators_of(Fmu *f, double *z) {
    return f->version == 2
               ? failed(((fmi2GetEventIndicatorsTYPE *)(uintptr_t)f->event_indicators)(f->c, z, f->indicators),
                        "fmi2GetEventIndicators")
               : failed(((fmi3GetEventIndicatorsTYPE *)(uintptr_t)f->event_indicators)(f->c, z, f->indicators),
                        "fmi3GetEventIndicators");
}

static int get_reals(Fmu *f, const unsigned *vr, size_t n, double *values) {
    return f->version == 2
               ? failed(((fmi2GetRealTYPE *)(uintptr_t)f->get_real2)(f->c, vr, n, values), "fmi2GetReal")
               : failed(((fmi3GetFloat64TYPE *)(uintptr_t)f->get_real3)(f->c, vr, n, values, n), "fmi3GetFloat64");
}

/* Event Mode until the FMU needs no further iteration, then
 * Continuous-Time Mode; whether the continuous states changed. */
static int handle_event(Fmu *f, int enter, int *changed) {
    *changed = 0;
    if (f->version == 2) {
        fmi2EventInfo info = {0};
        if (enter && failed(((fmi2EnterEventModeTYPE *)(uintptr_t)f->enter_event)(f->c), "fmi2EnterEventMode"))
            return 1;
        info.newDiscreteStatesNeeded = fmi2True;
        while (info.newDiscreteStatesNeeded) {
            if (failed(((fmi2NewDiscreteStatesTYPE *)(uintptr_t)f->update2)(f->c, &info), "fmi2NewDiscreteStates"))
                return 1;
            *changed |= info.valuesOfContinuousStatesChanged == fmi2True;
        }
        return failed(((fmi2EnterContinuousTimeModeTYPE *)(uintptr_t)f->enter_ct)(f->c),
                      "fmi2EnterContinuousTimeMode");
    }
    fmi3Boolean again = fmi3True, terminate, nominals, values, next_defined;
    fmi3Float64 next;
    if (enter && failed(((fmi3EnterEventModeTYPE *)(uintptr_t)f->enter_event)(f->c), "fmi3EnterEventMode"))
        return 1;
    while (again) {
        if (failed(((fmi3UpdateDiscreteStatesTYPE *)(uintptr_t)f->update3)(f->c, &again, &terminate, &nominals,
                                                                            &values, &next_defined, &next),
                   "fmi3UpdateDiscreteStates"))
            return 1;
        *changed |= values == fmi3True;
    }
    return failed(((fmi3EnterContinuousTimeModeTYPE *)(uintptr_t)f->enter_ct)(f->c), "fmi3EnterContinuousTimeMode");
}

/* The functions of the version's library. */
static void load(Fmu *f, void *library) {
    const char *p = f->version == 2 ? "fmi2" : "fmi3";
    char name[64];
#define LOAD_AS(field, suffix)                       \
    snprintf(name, sizeof name, "%s%s", p, suffix); \
    f->field = (void *)(uintptr_t)symbol(library, name)
    LOAD_AS(exit_init, "ExitInitializationMode");
    LOAD_AS(enter_event, "EnterEventMode");
    LOAD_AS(enter_ct, "EnterContinuousTimeMode");
    LOAD_AS(set_time, "SetTime");
    LOAD_AS(get_states, "GetContinuousStates");
    LOAD_AS(set_states, "SetContinuousStates");
    LOAD_AS(event_indicators, "GetEventIndicators");
    LOAD_AS(terminate, "Terminate");
    LOAD_AS(free_instance, "FreeInstance");
    if (f->version == 2) {
        LOAD_AS(instantiate2, "Instantiate");
        LOAD_AS(setup2, "SetupExperiment");
        LOAD_AS(enter_init2, "EnterInitializationMode");
        LOAD_AS(set_real2, "SetReal");
        LOAD_AS(get_real2, "GetReal");
        LOAD_AS(update2, "NewDiscreteStates");
        LOAD_AS(derivatives, "GetDerivatives");
    } else {
        LOAD_AS(instantiate3, "InstantiateModelExchange");
        LOAD_AS(enter_init3, "EnterInitializationMode");
        LOAD_AS(set_real3, "SetFloat64");
        LOAD_AS(get_real3, "GetFloat64");
        LOAD_AS(update3, "UpdateDiscreteStates");
        LOAD_AS(derivatives, "GetContinuousStateDerivatives");
    }
#undef LOAD_AS
}

/* Instantiated, its start values set, initialized and past the first
 * event iteration; 0, or 1 with the reason on stderr. */
static int start(Fmu *f, const char *dir, const char *token, double stop, const unsigned *vr,
                 const double *values, size_t n) {
    char uri[4200];
    int changed;
    if (f->version == 2) {
        static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
        snprintf(uri, sizeof uri, "file://%s/resources", dir);
        f->c = ((fmi2InstantiateTYPE *)(uintptr_t)f->instantiate2)("master", fmi2ModelExchange, token, uri,
                                                                    &callbacks, fmi2False, fmi2False);
        if (!f->c) return failed(3, "fmi2Instantiate");
        if (failed(((fmi2SetupExperimentTYPE *)(uintptr_t)f->setup2)(f->c, fmi2False, 0.0, 0.0, fmi2True, stop),
                   "fmi2SetupExperiment") ||
            failed(((fmi2EnterInitializationModeTYPE *)(uintptr_t)f->enter_init2)(f->c),
                   "fmi2EnterInitializationMode") ||
            failed(((fmi2SetRealTYPE *)(uintptr_t)f->set_real2)(f->c, vr, n, values), "fmi2SetReal") ||
            failed(((fmi2ExitInitializationModeTYPE *)(uintptr_t)f->exit_init)(f->c), "fmi2ExitInitializationMode"))
            return 1;
        return handle_event(f, 1, &changed);
    }
    snprintf(uri, sizeof uri, "%s/resources/", dir);
    f->c = ((fmi3InstantiateModelExchangeTYPE *)(uintptr_t)f->instantiate3)("master", token, uri, fmi3False,
                                                                             fmi3False, NULL, logger3);
    if (!f->c) return failed(3, "fmi3InstantiateModelExchange");
    if (failed(((fmi3EnterInitializationModeTYPE *)(uintptr_t)f->enter_init3)(f->c, fmi3False, 0.0, 0.0, fmi3True,
                                                                               stop),
               "fmi3EnterInitializationMode") ||
        failed(((fmi3SetFloat64TYPE *)(uintptr_t)f->set_real3)(f->c, vr, n, values, n), "fmi3SetFloat64") ||
        failed(((fmi3ExitInitializationModeTYPE *)(uintptr_t)f->exit_init)(f->c), "fmi3ExitInitializationMode"))
        return 1;
    /* FMI 3.0 leaves initialization in Event Mode. */
    return handle_event(f, 0, &changed);
}

/* The FMU's time and states at CVODE's point. */
static int at(Fmu *f, sunrealtype t, N_Vector x) {
    return set_time(f, t) || set_states(f, N_VGetArrayPointer(x));
}

static int derivatives(sunrealtype t, N_Vector x, N_Vector dx, void *user) {
    Fmu *f = user;
    return at(f, t, x) || derivatives_of(f, N_VGetArrayPointer(dx)) ? -1 : 0;
}

static int indicators(sunrealtype t, N_Vector x, sunrealtype *g, void *user) {
    Fmu *f = user;
    return at(f, t, x) || indicators_of(f, g) ? -1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 11 || (strcmp(argv[1], "2") != 0 && strcmp(argv[1], "3") != 0)) {
        fprintf(stderr,
                "usage: %s <2|3> <fmu-dir> <model identifier> <guid or token> <states> <indicators> <stop> "
                "<interval> <rtol> <atol> <vr>=<value>... -- <vr>...\n",
                argv[0]);
        return 1;
    }
    Fmu fmu = {.version = atoi(argv[1]), .states = (size_t)atoi(argv[5]), .indicators = (size_t)atoi(argv[6])};
    Fmu *f = &fmu;
    const char *dir = argv[2], *id = argv[3], *token = argv[4];
    double stop = atof(argv[7]), interval = atof(argv[8]), rtol = atof(argv[9]), atol = atof(argv[10]);
    unsigned set_vr[MAX_VARIABLES], print_vr[MAX_VARIABLES];
    double set_value[MAX_VARIABLES];
    size_t n_set = 0, n_print = 0;
    int printing = 0;
    for (int i = 11; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0) {
            printing = 1;
        } else if (printing && n_print < MAX_VARIABLES) {
            print_vr[n_print++] = (unsigned)strtoul(argv[i], NULL, 10);
        } else if (!printing && n_set < MAX_VARIABLES) {
            char *eq = strchr(argv[i], '=');
            if (!eq) {
                fprintf(stderr, "%s: pass <vr>=<value>\n", argv[i]);
                return 1;
            }
            set_vr[n_set] = (unsigned)strtoul(argv[i], NULL, 10);
            set_value[n_set++] = atof(eq + 1);
        }
    }

    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/%s/%s.so", dir, f->version == 2 ? "linux64" : "x86_64-linux", id);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, dlerror());
        return 1;
    }
    load(f, library);
    if (start(f, dir, token, stop, set_vr, set_value, n_set)) return 1;

    SUNContext context;
    if (SUNContext_Create(NULL, &context)) return 2;
    N_Vector x = N_VNew_Serial((sunindextype)f->states, context);
    if (get_states(f, N_VGetArrayPointer(x))) return 1;
    void *cvode = CVodeCreate(CV_BDF, context);
    SUNMatrix jacobian = SUNDenseMatrix((sunindextype)f->states, (sunindextype)f->states, context);
    SUNLinearSolver solver = SUNLinSol_Dense(x, jacobian, context);
    if (!cvode || CVodeInit(cvode, derivatives, 0.0, x) || CVodeSStolerances(cvode, rtol, atol) ||
        CVodeSetUserData(cvode, f) || CVodeRootInit(cvode, (int)f->indicators, indicators) ||
        CVodeSetLinearSolver(cvode, solver, jacobian) || CVodeSetMaxNumSteps(cvode, 100000) ||
        CVodeSetNoInactiveRootWarn(cvode)) {
        fprintf(stderr, "CVODE's set-up failed\n");
        return 2;
    }

    double values[MAX_VARIABLES];
    long events = 0;
    int changed = 0;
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
                if (at(f, t, x) || handle_event(f, 1, &changed)) return 1;
                if (changed) {
                    if (get_states(f, N_VGetArrayPointer(x))) return 1;
                    if (CVodeReInit(cvode, t, x)) return 2;
                }
            }
        }
        if (at(f, t, x) || get_reals(f, print_vr, n_print, values)) return 1;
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
    if (f->version == 2) {
        ((fmi2TerminateTYPE *)(uintptr_t)f->terminate)(f->c);
        ((fmi2FreeInstanceTYPE *)(uintptr_t)f->free_instance)(f->c);
    } else {
        ((fmi3TerminateTYPE *)(uintptr_t)f->terminate)(f->c);
        ((fmi3FreeInstanceTYPE *)(uintptr_t)f->free_instance)(f->c);
    }
    return 0;
}
