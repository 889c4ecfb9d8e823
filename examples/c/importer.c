/*
 * A minimal FMI 2.0 Co-Simulation importer for TransfemoralKnee.
 *
 * Loads binaries/linux64/TransfemoralKnee.so (built for Windows,
 * binaries/win64/TransfemoralKnee.dll; for aarch64 Linux,
 * binaries/aarch64-linux/TransfemoralKnee.so) from an extracted FMU, feeds
 * it a kinematics CSV written by `knee inputs` (columns time, theta1, theta2,
 * omega1, omega2, alpha1, alpha2, hip_ax, hip_ay), and prints every output
 * at every sample as CSV.
 *
 * Build (the FMI 2.0 headers come from the pinned fmpy package):
 *   cc -std=c11 -DTRANSFEMORALKNEE_CHECK_ABI -I<fmpy>/c-code -ImodelDescription \
 *      examples/c/importer.c -ldl -o importer
 * or for Windows (run it there, or under Wine):
 *   x86_64-w64-mingw32-gcc -std=c11 -static -DTRANSFEMORALKNEE_CHECK_ABI -I<fmpy>/c-code \
 *      -ImodelDescription examples/c/importer.c -o importer.exe
 * Run:
 *   ./importer <fmu-dir> kinematics.csv [beta2 F1 F2] > outputs.csv
 *   ./importer <fmu-dir> --cycles N      (N instantiate/initialize/free cycles, for leak checks)
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "TransfemoralKnee.h"

/* Loading a shared library and its symbols, on POSIX and on Windows. */
#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define LIBRARY "TransfemoralKnee.dll"
typedef HMODULE library_t;
static library_t library_open(const char *path) { return LoadLibraryA(path); }
static int library_symbol(library_t library, const char *name, void *out, size_t size) {
    FARPROC p = GetProcAddress(library, name);
    if (!p || size != sizeof p) return 0;
    memcpy(out, &p, sizeof p);
    return 1;
}
static void library_close(library_t library) { FreeLibrary(library); }
static const char *library_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
#if defined(__aarch64__)
#define PLATFORM "aarch64-linux" /* FMI 2.0 names no aarch64 folder: the FMI 3.0 name */
#else
#define PLATFORM "linux64"
#endif
#define LIBRARY "TransfemoralKnee.so"
typedef void *library_t;
static library_t library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static int library_symbol(library_t library, const char *name, void *out, size_t size) {
    void *p = dlsym(library, name);
    if (!p || size != sizeof p) return 0;
    memcpy(out, &p, sizeof p); /* POSIX: a symbol's address converts to a function pointer */
    return 1;
}
static void library_close(library_t library) { dlclose(library); }
static const char *library_error(void) { return dlerror(); }
#endif

#define MAX_ROWS 100000

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] %s (status %d): ", category, instance, (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

#define LOAD(name)                                                                   \
    name##TYPE *name;                                                                \
    if (!library_symbol(library, #name, &name, sizeof name)) {                       \
        fprintf(stderr, "missing symbol %s\n", #name);                               \
        return 1;                                                                    \
    }

#define CHECK(call)                                                                  \
    do {                                                                             \
        fmi2Status s_ = (call);                                                      \
        if (s_ > fmi2Warning) {                                                      \
            fprintf(stderr, "%s failed with status %d\n", #call, (int)s_);           \
            return 1;                                                                \
        }                                                                            \
    } while (0)

static fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4 && argc != 6) {
        fprintf(stderr, "usage: %s <fmu-dir> kinematics.csv [beta2 F1 F2]\n"
                        "       %s <fmu-dir> --cycles N\n", argv[0], argv[0]);
        return 2;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/" LIBRARY, argv[1]);
    library_t library = library_open(path);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", path, library_error());
        return 1;
    }
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2SetReal)
    LOAD(fmi2GetReal)
    LOAD(fmi2DoStep)
    LOAD(fmi2Terminate)
    LOAD(fmi2FreeInstance)

    if (argc == 4) {
        if (strcmp(argv[2], "--cycles") != 0) {
            fprintf(stderr, "expected --cycles N\n");
            return 2;
        }
        long cycles = atol(argv[3]);
        for (long k = 0; k < cycles; k++) {
            fmi2Component c = fmi2Instantiate("cycle", k % 2 ? fmi2CoSimulation : fmi2ModelExchange,
                                              TRANSFEMORALKNEE_GUID, "", &callbacks, fmi2False, fmi2False);
            if (!c) {
                fprintf(stderr, "fmi2Instantiate failed in cycle %ld\n", k);
                return 1;
            }
            CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            CHECK(fmi2EnterInitializationMode(c));
            CHECK(fmi2ExitInitializationMode(c));
            fmi2FreeInstance(c);
        }
        library_close(library);
        printf("%ld cycles\n", cycles);
        return 0;
    }

    FILE *csv = fopen(argv[2], "r");
    if (!csv) {
        perror(argv[2]);
        return 1;
    }
    static double rows[MAX_ROWS][9];
    char line[4096];
    size_t n = 0;
    if (!fgets(line, sizeof line, csv)) {
        fprintf(stderr, "%s: empty file\n", argv[2]);
        return 1;
    }
    while (n < MAX_ROWS && fgets(line, sizeof line, csv)) {
        char *p = line;
        for (int j = 0; j < 9; j++) {
            char *end;
            rows[n][j] = strtod(p, &end);
            if (end == p) {
                fprintf(stderr, "%s:%lu: column %d is not a number\n", argv[2],
                        (unsigned long)(n + 2), j + 1);
                return 1;
            }
            p = (*end == ',') ? end + 1 : end;
        }
        n++;
    }
    fclose(csv);
    if (n < 2) {
        fprintf(stderr, "%s: need at least two rows\n", argv[2]);
        return 1;
    }
    double beta2 = argc == 6 ? atof(argv[3]) : 0.3;
    double f1 = argc == 6 ? atof(argv[4]) : 0.0;
    double f2 = argc == 6 ? atof(argv[5]) : 0.0;

    fmi2Component c = fmi2Instantiate("importer", fmi2CoSimulation, TRANSFEMORALKNEE_GUID, "",
                                      &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    double t0 = rows[0][0];
    double dt = (rows[n - 1][0] - t0) / (double)(n - 1);
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, t0, fmi2False, 0.0));
    CHECK(fmi2EnterInitializationMode(c));
    CHECK(fmi2ExitInitializationMode(c));

    const fmi2ValueReference inputs[11] = {
        TRANSFEMORALKNEE_VR_THETA1, TRANSFEMORALKNEE_VR_THETA2, TRANSFEMORALKNEE_VR_OMEGA1,
        TRANSFEMORALKNEE_VR_OMEGA2, TRANSFEMORALKNEE_VR_ALPHA1, TRANSFEMORALKNEE_VR_ALPHA2,
        TRANSFEMORALKNEE_VR_HIP_AX, TRANSFEMORALKNEE_VR_HIP_AY, TRANSFEMORALKNEE_VR_BETA2,
        TRANSFEMORALKNEE_VR_F1,     TRANSFEMORALKNEE_VR_F2};
    const fmi2ValueReference outputs[11] = {
        TRANSFEMORALKNEE_VR_TAU1,          TRANSFEMORALKNEE_VR_TAU2,
        TRANSFEMORALKNEE_VR_TAU_HIP,       TRANSFEMORALKNEE_VR_KNEE_ANGLE,
        TRANSFEMORALKNEE_VR_KNEE_POWER,    TRANSFEMORALKNEE_VR_TAU2_INERTIAL,
        TRANSFEMORALKNEE_VR_TAU2_CENTRIPETAL, TRANSFEMORALKNEE_VR_TAU2_HIP_ACCELERATION,
        TRANSFEMORALKNEE_VR_TAU2_GRAVITY,  TRANSFEMORALKNEE_VR_TAU2_FRICTION,
        TRANSFEMORALKNEE_VR_TAU2_GRF};
    printf("time,tau1,tau2,tau_hip,knee_angle,knee_power,tau2_inertial,tau2_centripetal,"
           "tau2_hip_acceleration,tau2_gravity,tau2_friction,tau2_grf\n");
    for (size_t i = 0; i < n; i++) {
        double u[11], y[11];
        for (int j = 0; j < 8; j++) u[j] = rows[i][j + 1];
        u[8] = beta2;
        u[9] = f1;
        u[10] = f2;
        CHECK(fmi2SetReal(c, inputs, 11, u));
        CHECK(fmi2GetReal(c, outputs, 11, y));
        printf("%.17g", rows[i][0]);
        for (int j = 0; j < 11; j++) printf(",%.17g", y[j]);
        printf("\n");
        if (i + 1 < n) CHECK(fmi2DoStep(c, t0 + (double)i * dt, dt, fmi2True));
    }
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    library_close(library);
    return 0;
}
