/*
 * The cost of one FMI call shape of TransfemoralKnee.fmu as a multiple of the
 * bare knee equations in C (the floor), both measured in this process on the
 * same input rows. A shape is which inputs the master sets, in what order, in
 * one fmi2SetReal call or in one call per value, and which outputs it reads:
 *
 *   cs: fmi2SetReal (the shape), fmi2DoStep, fmi2GetReal (the outputs)
 *   me: fmi2SetTime, fmi2SetReal (the shape), fmi2GetReal (the outputs)
 *
 * The floor evaluates tau1 and tau2 from docs/model.md section 2 (the paper's
 * friction form, the force at the foot point) with the FMU's own parameter
 * values and, for the inputs a shape leaves out, the FMU's start values; the
 * host checks that the FMU's tau1 and tau2 equal the floor's before it
 * reports. benches/call_shapes.py runs every shape, one process each.
 *
 * Build: cc -std=c11 -O2 -I<fmpy>/c-code benches/c/call_shapes.c -ldl -lm -o call_shapes
 * Run:   ./call_shapes <library> <guid> cs|me <steps> <input vrs> <parameter vrs>
 *                      <shape> one|each <output vrs> [floor|calls]
 *        input vrs: the 13 inputs in the order of host_gait_rows (host.h);
 *        parameter vrs: m1 r1 I1 L1 m2 r2 I2 L2 g beta1;
 *        shape: positions in the input list, in the order they are set (- for none);
 *        output vrs: tau1, tau2, then any others.
 * Prints floor_ns, call_ns (both per row, best of the runs) and their ratio.
 * With floor or calls last, runs that loop once and prints nothing: for
 * counting instructions (benches/instructions.sh).
 */
#include "host.h"

#define RUNS 7

/* The knee's parameters, in the order of the parameter list. */
typedef struct {
    double m1, r1, I1, L1, m2, r2, I2, L2, g, beta1;
} KneeParams;

/* tau1 and tau2 of docs/model.md section 2 for one input row; not inlined, so
   that the floor is one call per row like the FMU's. */
__attribute__((noinline)) static void knee_floor(const KneeParams *p, const double *x, double *tau) {
    double theta1 = x[0], theta2 = x[1], omega1 = x[2], omega2 = x[3], alpha1 = x[4], alpha2 = x[5];
    double hip_ax = x[6], hip_ay = x[7], beta2 = x[8], F1 = x[9], F2 = x[10];
    double s1 = sin(theta1), c1 = cos(theta1), s2 = sin(theta2), c2 = cos(theta2);
    double s12 = sin(theta1 - theta2), c12 = cos(theta1 - theta2);
    double coupling = p->m2 * p->L1 * p->r2, thigh_moment = p->m1 * p->r1 + p->m2 * p->L1;
    tau[1] = (p->I2 + p->m2 * p->r2 * p->r2) * alpha2 + coupling * c12 * alpha1 - coupling * s12 * omega1 * omega1 +
             p->m2 * p->r2 * (hip_ax * c2 + hip_ay * s2) + p->m2 * p->g * p->r2 * s2 + beta2 * omega2 -
             p->L2 * (F1 * c2 + F2 * s2);
    tau[0] = (p->I1 + p->m1 * p->r1 * p->r1 + p->m2 * p->L1 * p->L1) * alpha1 + coupling * c12 * alpha2 +
             coupling * s12 * omega2 * omega2 + thigh_moment * (hip_ax * c1 + hip_ay * s1) +
             thigh_moment * p->g * s1 + p->beta1 * omega1 - p->L1 * (F1 * c1 + F2 * s1);
}

static int fail(const char *what) {
    fprintf(stderr, "%s\n", what);
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 10 && argc != 11) {
        fprintf(stderr, "usage: %s library guid cs|me steps input-vrs parameter-vrs shape one|each output-vrs [floor|calls]\n",
                argv[0]);
        return 2;
    }
    int model_exchange = strcmp(argv[3], "me") == 0, each = strcmp(argv[8], "each") == 0;
    long steps = strtol(argv[4], NULL, 10);
    /* Which loops run (1 floor, 2 the calls) and how often. */
    int loops = argc == 10 ? 3 : strcmp(argv[10], "floor") == 0 ? 1 : strcmp(argv[10], "calls") == 0 ? 2 : 0;
    int runs = argc == 10 ? RUNS : 1;
    fmi2ValueReference input_vrs[MAX_VARIABLES], parameter_vrs[MAX_VARIABLES], shape[MAX_VARIABLES],
        outputs[MAX_VARIABLES];
    size_t n_inputs = host_parse_list(argv[5], input_vrs), n_parameters = host_parse_list(argv[6], parameter_vrs),
           n_shape = host_parse_list(argv[7], shape), n_outputs = host_parse_list(argv[9], outputs);
    if (n_inputs != HOST_INPUTS || n_parameters != 10 || n_outputs < 2 || steps < 1 ||
        (!model_exchange && strcmp(argv[3], "cs") != 0) || (!each && strcmp(argv[8], "one") != 0) || !loops) {
        fprintf(stderr, "expected cs|me, steps > 0, 13 inputs, 10 parameters, one|each, tau1, tau2 and more\n");
        return 2;
    }
    fmi2ValueReference shape_vrs[MAX_VARIABLES];
    for (size_t j = 0; j < n_shape; j++) {
        if (shape[j] >= HOST_INPUTS) return fail("a shape position is not one of the 13 inputs");
        shape_vrs[j] = input_vrs[shape[j]];
    }

    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) return fail(dlerror());
    HostFmi fmi = host_load_fmi(library);
    fmi2EnterContinuousTimeModeTYPE *enter_continuous;
    fmi2SetTimeTYPE *set_time;
    HOST_LOAD(library, enter_continuous, "fmi2EnterContinuousTimeMode");
    HOST_LOAD(library, set_time, "fmi2SetTime");

    fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi.instantiate("call_shapes", model_exchange ? fmi2ModelExchange : fmi2CoSimulation, argv[2],
                                  NULL, &callbacks, fmi2False, fmi2False);
    if (!c || fmi.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK || fmi.enter(c) != fmi2OK ||
        fmi.exit_init(c) != fmi2OK || (model_exchange && enter_continuous(c) != fmi2OK))
        return fail("instantiation failed");

    /* The floor sees what the FMU sees: its parameters, the shape's inputs
       from the rows and its start values for the others. */
    double p[10], start[HOST_INPUTS];
    if (fmi.get_real(c, parameter_vrs, n_parameters, p) != fmi2OK ||
        fmi.get_real(c, input_vrs, n_inputs, start) != fmi2OK)
        return fail("reading the parameters and start values failed");
    KneeParams params = {p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]};
    static double rows[HOST_ROWS][HOST_INPUTS], floor_rows[HOST_ROWS][HOST_INPUTS], shaped[HOST_ROWS][MAX_VARIABLES];
    host_gait_rows(rows);
    for (int k = 0; k < HOST_ROWS; k++) {
        memcpy(floor_rows[k], start, sizeof start);
        for (size_t j = 0; j < n_shape; j++) {
            floor_rows[k][shape[j]] = rows[k][shape[j]];
            shaped[k][j] = rows[k][shape[j]];
        }
    }

    const double h = 1e-3;
    double t = 0.0, best_floor = INFINITY, best_call = INFINITY, y[MAX_VARIABLES], tau[2];
    double sum_floor[2] = {0, 0}, sum_call[2] = {0, 0}, magnitude = 0.0;
    for (int run = 0; run < runs; run++) { /* run 0 warms up */
        double start_ns = host_now_ns();
        for (long k = 0; k < (loops & 1 ? steps : 0); k++) {
            knee_floor(&params, floor_rows[k % HOST_ROWS], tau);
            if (run == 0) {
                sum_floor[0] += tau[0];
                sum_floor[1] += tau[1];
                magnitude += fabs(tau[0]) + fabs(tau[1]);
            }
        }
        double floor_ns = (host_now_ns() - start_ns) / steps;

        start_ns = host_now_ns();
        for (long k = 0; k < (loops & 2 ? steps : 0); k++) {
            const double *values = shaped[k % HOST_ROWS];
            fmi2Status status = model_exchange ? set_time(c, t) : fmi2OK;
            if (each) {
                for (size_t j = 0; j < n_shape; j++) status |= fmi.set_real(c, &shape_vrs[j], 1, &values[j]);
            } else {
                status |= fmi.set_real(c, shape_vrs, n_shape, values);
            }
            if (!model_exchange) status |= fmi.do_step(c, t, h, fmi2True);
            status |= fmi.get_real(c, outputs, n_outputs, y);
            if (status != fmi2OK) return fail("a call failed");
            t += h;
            if (run == 0) {
                sum_call[0] += y[0];
                sum_call[1] += y[1];
            }
        }
        double call_ns = (host_now_ns() - start_ns) / steps;
        if (run > 0 && floor_ns < best_floor) best_floor = floor_ns;
        if (run > 0 && call_ns < best_call) best_call = call_ns;
    }
    fmi.free_instance(c);
    dlclose(library);
    if (loops != 3) return 0;
    /* Different operation orders round differently: equal to 1e-12 of the sum of magnitudes. */
    for (int i = 0; i < 2; i++) {
        if (!(fabs(sum_call[i] - sum_floor[i]) <= 1e-12 * magnitude)) {
            fprintf(stderr, "tau%d: FMU sum %.17g, floor sum %.17g\n", i + 1, sum_call[i], sum_floor[i]);
            return fail("the FMU and the floor disagree");
        }
    }
    printf("floor_ns=%.2f call_ns=%.2f ratio=%.3f\n", best_floor, best_call, best_call / best_floor);
    return 0;
}
