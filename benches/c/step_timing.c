/*
 * Times the co-simulation step of any FMI 2.0 FMU from C, the way a master
 * calls it: fmi2SetReal of the given inputs with values that change every
 * step, fmi2DoStep, fmi2GetReal of the given outputs. Benchmark tooling for
 * docs/performance.md (benches/pythonfmu/compare.py runs it on
 * TransfemoralKnee.fmu and on a PythonFMU implementation of the same model).
 *
 * Build: cc -std=c11 -O2 -I<fmpy>/c-code benches/c/step_timing.c -ldl -lm -o step_timing
 * Run:   ./step_timing <shared library> <guid> <resource URI or -> <steps> <input vrs> <output vrs>
 *                      [<parameters> [<outputs.csv>]]
 *        (value references as comma-separated lists, the inputs in the order
 *        theta1 theta2 omega1 omega2 alpha1 alpha2 hip_ax hip_ay beta2 F1 F2;
 *        parameters as vr=value,vr=value,… set in initialization mode;
 *        outputs.csv receives the outputs of the first 1024 steps)
 * Prints the best of five runs in nanoseconds per step.
 */
#include "host.h"

int main(int argc, char **argv) {
    if (argc < 7 || argc > 9) {
        fprintf(stderr, "usage: %s library guid resource-uri|- steps input-vrs output-vrs [parameters [outputs.csv]]\n", argv[0]);
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    HostFmi fmi = host_load_fmi(library);

    long steps = strtol(argv[4], NULL, 10);
    fmi2ValueReference inputs[MAX_VARIABLES], outputs[MAX_VARIABLES];
    size_t n_inputs = host_parse_list(argv[5], inputs), n_outputs = host_parse_list(argv[6], outputs);
    if (n_inputs < 11 || n_inputs > 13 || n_outputs < 1 || steps < 1) {
        fprintf(stderr, "expected 11 to 13 input value references, outputs and steps > 0\n");
        return 2;
    }
    static double rows[HOST_ROWS][HOST_INPUTS];
    host_gait_rows(rows);

    fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    const char *resources = strcmp(argv[3], "-") == 0 ? NULL : argv[3];
    fmi2Component c = fmi.instantiate("timing", fmi2CoSimulation, argv[2], resources, &callbacks,
                                  fmi2False, fmi2False);
    if (!c || fmi.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || fmi.enter(c) != fmi2OK) {
        fprintf(stderr, "instantiation failed\n");
        return 1;
    }
    if (argc > 7) {
        char *copy = strdup(argv[7]);
        for (char *item = strtok(copy, ","); item; item = strtok(NULL, ",")) {
            char *equals = strchr(item, '=');
            if (!equals) continue;
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(item, NULL, 10);
            fmi2Real value = strtod(equals + 1, NULL);
            if (fmi.set_real(c, &vr, 1, &value) != fmi2OK) {
                fprintf(stderr, "parameter %s refused\n", item);
                return 1;
            }
        }
        free(copy);
    }
    if (fmi.exit_init(c) != fmi2OK) {
        fprintf(stderr, "initialization failed\n");
        return 1;
    }
    FILE *csv = argc > 8 ? fopen(argv[8], "w") : NULL;
    const double h = 1e-3;
    double t = 0.0, checksum = 0.0, best = INFINITY, y[MAX_VARIABLES];
    long step = 0;
    for (int run = 0; run < 6; run++) { /* run 0 warms up */
        double start = host_now_ns();
        for (long k = 0; k < steps; k++, step++) {
            if (fmi.set_real(c, inputs, n_inputs, rows[step % HOST_ROWS]) != fmi2OK ||
                fmi.do_step(c, t, h, fmi2True) != fmi2OK ||
                fmi.get_real(c, outputs, n_outputs, y) != fmi2OK) {
                fprintf(stderr, "step %ld failed\n", step);
                return 1;
            }
            t += h;
            checksum += y[0];
            if (csv && step < HOST_ROWS) {
                for (size_t j = 0; j < n_outputs; j++) fprintf(csv, j ? ",%.17g" : "%.17g", y[j]);
                fputc('\n', csv);
            }
        }
        if (csv) {
            fclose(csv);
            csv = NULL;
        }
        double per_step = (host_now_ns() - start) / steps;
        if (run > 0 && per_step < best) best = per_step;
    }
    fmi.free_instance(c);
    dlclose(library);
    printf("ns_per_step=%.1f checksum=%.17g\n", best, checksum);
    return 0;
}
