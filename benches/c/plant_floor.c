/*
 * The cost of TransfemoralLeg.fmu's calls as a multiple of the same work in
 * plain C (the floor), both measured in this process on the same rows.
 * Benchmark tooling for docs/performance.md (benches/plant.py runs it).
 *
 * Shapes:
 *   rhs         Model Exchange, an integrator's right-hand side: fmi2SetTime,
 *               fmi2SetContinuousStates (theta2, omega2), fmi2GetDerivatives;
 *               floor: the shank's acceleration from docs/model.md's second row.
 *   inputs-rhs  the same after fmi2SetReal of the 10 inputs (one call).
 *   step        Co-Simulation: fmi2SetReal of the 10 inputs, fmi2DoStep of
 *               10 ms, fmi2GetReal of theta2 and omega2; floor: the FMU's
 *               integrator in C (classical RK4 on substeps of at most
 *               max_substep on one grid from the step's start, the thigh's
 *               path theta1 + omega1 tau + alpha1 tau^2/2, the stops'
 *               indicators at every substep's end, alpha2 at the step's end).
 * The host checks that the FMU's results equal the floor's (to 1e-9 of their
 * magnitude: the same operations in another order) before it reports; the
 * knee stays free (a spring holds it near 0.8 rad of flexion), so an event
 * in the FMU would show as a difference.
 *
 * Build: cc -std=c11 -O2 -I<fmpy>/c-code benches/c/plant_floor.c -ldl -lm -o plant_floor
 * Run:   ./plant_floor <library> <guid> rhs|inputs-rhs|step <steps> <input vrs> <parameter vrs>
 *                      <parameter values> <theta2,omega2 vrs> [floor|calls]
 *        (inputs in the order theta1 omega1 alpha1 hip_ax hip_ay F1 F2 cop_dx
 *        cop_dy knee_torque; parameters m2 r2 I2 L1 L2 g beta2 stiffness
 *        rest_flexion max_substep theta2_start, comma-separated.)
 * Prints floor_ns, call_ns (per row, best of the runs) and their ratio; with
 * floor or calls last, runs that loop once and prints nothing (for counting
 * instructions).
 */
#include "host.h"

#define RUNS 6
#define PLANT_INPUTS 10
#define PLANT_PARAMETERS 11

typedef struct {
    double m2, r2, i2, l1, l2, g, beta2, stiffness, rest, max_substep, theta2_start;
} PlantParams;

/* docs/model.md's tau2 row solved for alpha2: the knee's actuator and spring,
   the paper's damper beta2 omega2, the force at the foot point. */
static inline double shank_alpha(const PlantParams *p, const double *u, double theta2, double omega2) {
    double d = u[0] - theta2, s = sin(d), c = cos(d), s2 = sin(theta2), c2 = cos(theta2);
    double a = p->m2 * p->l1 * p->r2;
    double tau2 = u[9] + p->stiffness * (d - p->rest);
    double rhs = tau2 - a * c * u[2] + a * s * u[1] * u[1] - p->m2 * p->r2 * (u[3] * c2 + u[4] * s2) -
                 p->m2 * p->g * p->r2 * s2 - p->beta2 * omega2 + p->l2 * (u[5] * c2 + u[6] * s2);
    return rhs / (p->i2 + p->m2 * p->r2 * p->r2);
}

/* One call per row, like the FMU's. */
__attribute__((noinline)) static double floor_rhs(const PlantParams *p, const double *u, const double *x) {
    return shank_alpha(p, u, x[0], x[1]);
}

/* The inputs at tau after the step's start: held, the thigh following its
   acceleration. */
static inline void path_at(const double *u0, double tau, double *u) {
    memcpy(u, u0, PLANT_INPUTS * sizeof *u);
    u[0] = u0[0] + tau * (u0[1] + tau * (u0[2] / 2.0));
    u[1] = u0[1] + tau * u0[2];
}

/* One Co-Simulation step of length h from x; returns alpha2 at its end. */
__attribute__((noinline)) static double floor_step(const PlantParams *p, const double *u0, double h, double *x,
                                                   int *events) {
    long n = (long)ceil(h / p->max_substep);
    if (n < 1) n = 1;
    double tau = 0.0, u[PLANT_INPUTS];
    for (long k = 1; k <= n; k++) {
        double next = k == n ? h : h * (double)k / (double)n, dt = next - tau;
        double k1[2], k2[2], k3[2], k4[2], y[2];
        path_at(u0, tau, u);
        k1[0] = x[1], k1[1] = shank_alpha(p, u, x[0], x[1]);
        path_at(u0, tau + dt / 2.0, u);
        y[0] = x[0] + dt / 2.0 * k1[0], y[1] = x[1] + dt / 2.0 * k1[1];
        k2[0] = y[1], k2[1] = shank_alpha(p, u, y[0], y[1]);
        y[0] = x[0] + dt / 2.0 * k2[0], y[1] = x[1] + dt / 2.0 * k2[1];
        k3[0] = y[1], k3[1] = shank_alpha(p, u, y[0], y[1]);
        path_at(u0, tau + dt, u);
        y[0] = x[0] + dt * k3[0], y[1] = x[1] + dt * k3[1];
        k4[0] = y[1], k4[1] = shank_alpha(p, u, y[0], y[1]);
        x[0] += dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
        x[1] += dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
        /* The stops' indicators (the flexion stop at 2.4 rad). */
        double phi = u[0] - x[0];
        if (!(phi > 0.0 && 2.4 - phi > 0.0)) (*events)++;
        tau = next;
    }
    path_at(u0, h, u);
    return shank_alpha(p, u, x[0], x[1]);
}

static int fail(const char *what) {
    fprintf(stderr, "%s\n", what);
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 9 && argc != 10) {
        fprintf(stderr, "usage: %s library guid rhs|inputs-rhs|step steps input-vrs parameter-vrs parameter-values "
                        "state-vrs [floor|calls]\n", argv[0]);
        return 2;
    }
    int loops = argc == 9 ? 3 : strcmp(argv[9], "floor") == 0 ? 1 : strcmp(argv[9], "calls") == 0 ? 2 : 0;
    int runs = argc == 9 ? RUNS : 1;
    const char *shape = argv[3];
    int step_shape = strcmp(shape, "step") == 0, with_inputs = strcmp(shape, "inputs-rhs") == 0;
    if (!step_shape && !with_inputs && strcmp(shape, "rhs") != 0) return fail("shape: rhs, inputs-rhs or step");
    long steps = strtol(argv[4], NULL, 10);
    fmi2ValueReference inputs[MAX_VARIABLES], parameters[MAX_VARIABLES], states[MAX_VARIABLES];
    if (host_parse_list(argv[5], inputs) != PLANT_INPUTS || host_parse_list(argv[6], parameters) != PLANT_PARAMETERS ||
        host_parse_list(argv[8], states) != 2 || steps < 1 || loops == 0)
        return fail("expected 10 inputs, 11 parameters, 2 states, steps > 0");
    double values[PLANT_PARAMETERS];
    if (host_parse_values(argv[7], values, PLANT_PARAMETERS) != PLANT_PARAMETERS)
        return fail("expected 11 parameter values");
    PlantParams p = {values[0], values[1], values[2], values[3], values[4], values[5],
                     values[6], values[7], values[8], values[9], values[10]};

    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) return fail(dlerror());
    HostFmi fmi = host_load_fmi(library);
    HostModelExchange me = host_load_model_exchange(library);

    fmi2Component c = host_start_plant(&fmi, "plant_floor", step_shape, argv[2], parameters, PLANT_PARAMETERS, values);
    if (!c) return 1;

    /* The rows: the hosts' gait-like cycle as the plant's inputs (a small
       force, a knee torque of a few N·m) and shank states near the spring's
       rest flexion. */
    static double rows[HOST_ROWS][HOST_INPUTS], u[HOST_ROWS][PLANT_INPUTS], x[HOST_ROWS][2];
    host_gait_rows(rows);
    for (int k = 0; k < HOST_ROWS; k++) {
        const double *r = rows[k];
        double row[PLANT_INPUTS] = {r[0], r[2], r[4], r[6], r[7], 0.05 * r[9], 0.05 * r[10], 0.0, 0.0, 10.0 * r[8]};
        memcpy(u[k], row, sizeof row);
        x[k][0] = r[0] - p.rest + 0.2 * r[1];
        x[k][1] = r[3];
    }
    if (host_end_initialization(&fmi, &me, c, step_shape, inputs, PLANT_INPUTS, u[0]) != 0) return 1;

    const double h = 1e-2;
    double best_floor = INFINITY, best_call = INFINITY, sum_floor = 0.0, sum_call = 0.0, magnitude = 0.0;
    int floor_events = 0;
    /* Every result goes here, so that the compiler keeps every floor call. */
    static volatile double sink;
    double t = 0.0; /* the FMU's time goes on from run to run */
    /* Run 0 warms up and is the one compared; later runs of the step shape
       go on from where the FMU's first ended (the floor's start again). */
    for (int run = 0; run < runs; run++) {
        double xs[2] = {p.theta2_start, 0.0}, out[2] = {0.0, 0.0}, dx[2] = {0.0, 0.0}, alpha = 0.0;
        double start_ns = host_now_ns();
        if (loops & 1) {
            for (long k = 0; k < steps; k++) {
                /* The rhs shape leaves the inputs as initialized (row 0). */
                const double *row = step_shape || with_inputs ? u[k % HOST_ROWS] : u[0];
                alpha = step_shape ? floor_step(&p, row, h, xs, &floor_events) : floor_rhs(&p, row, x[k % HOST_ROWS]);
                sink = alpha;
                if (run == 0 && k < HOST_ROWS) {
                    sum_floor += step_shape ? xs[0] + xs[1] : alpha;
                    magnitude += fabs(step_shape ? xs[0] : alpha);
                }
            }
        }
        double floor_ns = (host_now_ns() - start_ns) / steps;
        start_ns = host_now_ns();
        if (loops & 2) {
            for (long k = 0; k < steps; k++) {
                const double *row = u[k % HOST_ROWS];
                fmi2Status status;
                if (step_shape) {
                    status = fmi.set_real(c, inputs, PLANT_INPUTS, row);
                    status |= fmi.do_step(c, t, h, fmi2True);
                    status |= fmi.get_real(c, states, 2, out);
                    t += h;
                } else {
                    status = with_inputs ? fmi.set_real(c, inputs, PLANT_INPUTS, row) : fmi2OK;
                    status |= me.set_time(c, t);
                    status |= me.set_states(c, x[k % HOST_ROWS], 2);
                    status |= me.get_derivatives(c, dx, 2);
                    out[0] = out[1] = 0.0;
                    t += 1e-6;
                }
                if (status != fmi2OK) return fail("a call failed");
                sink = dx[1] + out[0];
                if (run == 0 && k < HOST_ROWS) sum_call += step_shape ? out[0] + out[1] : dx[1];
            }
        }
        double call_ns = (host_now_ns() - start_ns) / steps;
        if (run > 0 && floor_ns < best_floor) best_floor = floor_ns;
        if (run > 0 && call_ns < best_call) best_call = call_ns;
    }
    fmi.free_instance(c);
    (void)sink;
    if (loops != 3) return 0;
    if (floor_events != 0) return fail("the floor's knee reached a stop: the rows are not what the bench assumes");
    if (!(fabs(sum_call - sum_floor) <= 1e-9 * magnitude)) {
        fprintf(stderr, "the FMU's results differ from the floor's: %.17g against %.17g\n", sum_call, sum_floor);
        return 1;
    }
    printf("floor_ns=%.3f call_ns=%.3f ratio=%.3f\n", best_floor, best_call, best_call / best_floor);
    return 0;
}
