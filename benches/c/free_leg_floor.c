/*
 * The cost of TransfemoralFreeLeg.fmu's calls as a multiple of the same work
 * in plain C (the floor), both measured in this process on the same rows.
 * Benchmark tooling for docs/performance.md (benches/plant.py --model
 * free-leg runs it).
 *
 * Shapes:
 *   rhs         Model Exchange, an integrator's right-hand side: fmi2SetTime,
 *               fmi2SetContinuousStates (theta1, theta2, omega1, omega2),
 *               fmi2GetDerivatives; floor: docs/model.md's eq. 17 solved for the
 *               two accelerations (Cramer's rule on the 2 x 2 mass matrix).
 *   inputs-rhs  the same after fmi2SetReal of the 8 inputs (one call).
 *   step        Co-Simulation: fmi2SetReal of the 8 inputs, fmi2DoStep of
 *               10 ms, fmi2GetReal of the four states; floor: the FMU's
 *               integrator in C (classical RK4 on substeps of at most
 *               max_substep on one grid from the step's start, the inputs
 *               held, the stops' indicators at every substep's end, the
 *               accelerations at the step's end).
 * The host checks that the FMU's results equal the floor's (to 1e-9 of their
 * magnitude: the same operations in another order) before it reports; the
 * knee stays free (a spring holds it near 0.8 rad of flexion), so an event
 * in the FMU would show as a difference. The FMU's defaults are the floor's
 * choices: the paper's friction (beta1 omega1, beta2 omega2) and the force
 * at the foot point.
 *
 * Build: cc -std=c11 -O2 -I<fmpy>/c-code benches/c/free_leg_floor.c -ldl -lm -o free_leg_floor
 * Run:   ./free_leg_floor <library> <guid> rhs|inputs-rhs|step <steps> <input vrs> <parameter vrs>
 *                         <parameter values> <state vrs> [floor|calls]
 *        (inputs in the order hip_ax hip_ay F1 F2 cop_dx cop_dy knee_torque
 *        hip_torque; parameters m1 r1 I1 L1 m2 r2 I2 L2 g beta1 beta2
 *        stiffness rest_flexion max_substep theta1_start theta2_start;
 *        states theta1 theta2 omega1 omega2; comma-separated.)
 * Prints floor_ns, call_ns (per row, best of the runs) and their ratio; with
 * floor or calls last, runs that loop once and prints nothing (for counting
 * instructions).
 */
#include "host.h"

#define RUNS 6
#define LEG_INPUTS 8
#define LEG_PARAMETERS 16
#define LEG_STATES 4

typedef struct {
    double m1, r1, i1, l1, m2, r2, i2, l2, g, beta1, beta2, stiffness, rest, max_substep, theta1_start,
        theta2_start;
} LegParams;

/* eq. 17, M alpha = tau - (C + G + B [hip_ax, hip_ay] + fm), with tau =
   [hip_torque - tau2, tau2] and the knee's tau2 = knee_torque + stiffness
   (flexion - rest_flexion). */
static inline void leg_alpha(const LegParams *p, const double *u, const double *x, double *alpha) {
    double d = x[0] - x[1], s = sin(d), c = cos(d);
    double s1 = sin(x[0]), c1 = cos(x[0]), s2 = sin(x[1]), c2 = cos(x[1]);
    double coupling = p->m2 * p->l1 * p->r2, thigh = p->m1 * p->r1 + p->m2 * p->l1, shank = p->m2 * p->r2;
    double m11 = p->i1 + p->m1 * p->r1 * p->r1 + p->m2 * p->l1 * p->l1, m12 = coupling * c;
    double m22 = p->i2 + p->m2 * p->r2 * p->r2;
    double b1 = coupling * s * x[3] * x[3] + thigh * (u[0] * c1 + u[1] * s1) + thigh * p->g * s1 + p->beta1 * x[2] -
                p->l1 * (u[2] * c1 + u[3] * s1);
    double b2 = -coupling * s * x[2] * x[2] + shank * (u[0] * c2 + u[1] * s2) + shank * p->g * s2 + p->beta2 * x[3] -
                p->l2 * (u[2] * c2 + u[3] * s2);
    double tau2 = u[6] + p->stiffness * (d - p->rest);
    double r1 = u[7] - tau2 - b1, r2 = tau2 - b2, det = m11 * m22 - m12 * m12;
    alpha[0] = (r1 * m22 - m12 * r2) / det;
    alpha[1] = (m11 * r2 - m12 * r1) / det;
}

/* dx/dt of the four states at x. */
static inline void leg_rhs(const LegParams *p, const double *u, const double *x, double *dx) {
    double alpha[2];
    leg_alpha(p, u, x, alpha);
    dx[0] = x[2], dx[1] = x[3], dx[2] = alpha[0], dx[3] = alpha[1];
}

/* One call per row, like the FMU's. */
__attribute__((noinline)) static void floor_rhs(const LegParams *p, const double *u, const double *x, double *dx) {
    leg_rhs(p, u, x, dx);
}

/* One Co-Simulation step of length h from x, the inputs held; the
   accelerations at its end into alpha. */
__attribute__((noinline)) static void floor_step(const LegParams *p, const double *u, double h, double *x,
                                                 double *alpha, int *events) {
    long n = (long)ceil(h / p->max_substep);
    if (n < 1) n = 1;
    double tau = 0.0;
    for (long k = 1; k <= n; k++) {
        double next = k == n ? h : h * (double)k / (double)n, dt = next - tau;
        double k1[LEG_STATES], k2[LEG_STATES], k3[LEG_STATES], k4[LEG_STATES], y[LEG_STATES];
        leg_rhs(p, u, x, k1);
        for (int i = 0; i < LEG_STATES; i++) y[i] = x[i] + dt / 2.0 * k1[i];
        leg_rhs(p, u, y, k2);
        for (int i = 0; i < LEG_STATES; i++) y[i] = x[i] + dt / 2.0 * k2[i];
        leg_rhs(p, u, y, k3);
        for (int i = 0; i < LEG_STATES; i++) y[i] = x[i] + dt * k3[i];
        leg_rhs(p, u, y, k4);
        for (int i = 0; i < LEG_STATES; i++) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        /* The stops' indicators (extension at 0, flexion at 2.4 rad). */
        double phi = x[0] - x[1];
        if (!(phi > 0.0 && 2.4 - phi > 0.0)) (*events)++;
        tau = next;
    }
    leg_alpha(p, u, x, alpha);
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
    if (host_parse_list(argv[5], inputs) != LEG_INPUTS || host_parse_list(argv[6], parameters) != LEG_PARAMETERS ||
        host_parse_list(argv[8], states) != LEG_STATES || steps < 1 || loops == 0)
        return fail("expected 8 inputs, 16 parameters, 4 states, steps > 0");
    double values[LEG_PARAMETERS];
    if (host_parse_values(argv[7], values, LEG_PARAMETERS) != LEG_PARAMETERS)
        return fail("expected 16 parameter values");
    LegParams p = {values[0], values[1], values[2],  values[3],  values[4],  values[5],  values[6],  values[7],
                   values[8], values[9], values[10], values[11], values[12], values[13], values[14], values[15]};

    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) return fail(dlerror());
    HostFmi fmi = host_load_fmi(library);
    HostModelExchange me = host_load_model_exchange(library);

    fmi2Component c = host_start_plant(&fmi, "free_leg_floor", step_shape, argv[2], parameters, LEG_PARAMETERS, values);
    if (!c) return 1;

    /* The rows: the hosts' gait-like cycle as the leg's inputs (the hip's
       accelerations, a small force, knee and hip torques of a few N·m) and
       states near the spring's rest flexion. */
    static double rows[HOST_ROWS][HOST_INPUTS], u[HOST_ROWS][LEG_INPUTS], x[HOST_ROWS][LEG_STATES];
    host_gait_rows(rows);
    for (int k = 0; k < HOST_ROWS; k++) {
        const double *r = rows[k];
        double row[LEG_INPUTS] = {r[6], r[7], 0.05 * r[9], 0.05 * r[10], 0.0, 0.0, 10.0 * r[8], 5.0 * r[8]};
        memcpy(u[k], row, sizeof row);
        double state[LEG_STATES] = {r[0], r[0] - p.rest + 0.2 * r[1], r[2], r[3]};
        memcpy(x[k], state, sizeof state);
    }
    if (host_end_initialization(&fmi, &me, c, step_shape, inputs, LEG_INPUTS, u[0]) != 0) return 1;

    const double h = 1e-2;
    double best_floor = INFINITY, best_call = INFINITY, sum_floor = 0.0, sum_call = 0.0, magnitude = 0.0;
    int floor_events = 0;
    /* Every result goes here, so that the compiler keeps every floor call. */
    static volatile double sink;
    double t = 0.0; /* the FMU's time goes on from run to run */
    /* Run 0 warms up and is the one compared; later runs of the step shape
       go on from where the FMU's first ended (the floor's start again). */
    for (int run = 0; run < runs; run++) {
        double xs[LEG_STATES] = {p.theta1_start, p.theta2_start, 0.0, 0.0}, out[LEG_STATES] = {0.0},
               dx[LEG_STATES] = {0.0}, alpha[2] = {0.0}, d[LEG_STATES] = {0.0};
        double start_ns = host_now_ns();
        if (loops & 1) {
            for (long k = 0; k < steps; k++) {
                /* The rhs shape leaves the inputs as initialized (row 0). */
                const double *row = step_shape || with_inputs ? u[k % HOST_ROWS] : u[0];
                double result;
                if (step_shape) {
                    floor_step(&p, row, h, xs, alpha, &floor_events);
                    result = xs[0] + xs[1] + xs[2] + xs[3];
                } else {
                    floor_rhs(&p, row, x[k % HOST_ROWS], d);
                    result = d[2] + d[3];
                }
                sink = result + alpha[0];
                if (run == 0 && k < HOST_ROWS) {
                    sum_floor += result;
                    magnitude += step_shape ? fabs(xs[0]) + fabs(xs[1]) : fabs(d[2]) + fabs(d[3]);
                }
            }
        }
        double floor_ns = (host_now_ns() - start_ns) / steps;
        start_ns = host_now_ns();
        if (loops & 2) {
            for (long k = 0; k < steps; k++) {
                const double *row = u[k % HOST_ROWS];
                fmi2Status status;
                double result;
                if (step_shape) {
                    status = fmi.set_real(c, inputs, LEG_INPUTS, row);
                    status |= fmi.do_step(c, t, h, fmi2True);
                    status |= fmi.get_real(c, states, LEG_STATES, out);
                    result = out[0] + out[1] + out[2] + out[3];
                    t += h;
                } else {
                    status = with_inputs ? fmi.set_real(c, inputs, LEG_INPUTS, row) : fmi2OK;
                    status |= me.set_time(c, t);
                    status |= me.set_states(c, x[k % HOST_ROWS], LEG_STATES);
                    status |= me.get_derivatives(c, dx, LEG_STATES);
                    result = dx[2] + dx[3];
                    t += 1e-6;
                }
                if (status != fmi2OK) return fail("a call failed");
                sink = result;
                if (run == 0 && k < HOST_ROWS) sum_call += result;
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
