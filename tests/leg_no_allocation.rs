//! TransfemoralLeg's hot paths make no heap allocation: an integrator's
//! right-hand side in Model Exchange (fmi2SetReal of the inputs,
//! fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives,
//! fmi2GetEventIndicators, fmi2CompletedIntegratorStep) and a
//! Co-Simulation step (fmi2SetReal, fmi2DoStep of 10 ms, fmi2GetReal),
//! 10 000 times each, through the layer the C functions drive. A counting
//! global allocator sees none; it counts on the test's own thread only.
//! (A first version of the layer's array-size check formatted its message
//! before it knew the size was wrong: 20 allocations per right-hand side.)

#[path = "support/counting_allocator.rs"]
mod counting;
use transfemoral_knee::fmi::instance::{Instance, InterfaceType};
use transfemoral_knee::leg_fmu::Leg;
use transfemoral_knee::leg_fmu::variables::TABLE;

use counting::{allocations, count, reset};

fn vr(name: &str) -> u32 {
    TABLE.value_reference(TABLE.by_name(name).expect("a variable"))
}

const INPUTS: [&str; 10] = [
    "theta1",
    "omega1",
    "alpha1",
    "hip_ax",
    "hip_ay",
    "F1",
    "F2",
    "cop_dx",
    "cop_dy",
    "knee_torque",
];

/// An initialized instance whose knee a spring holds near 0.8 rad of
/// flexion, away from both stops.
fn leg(interface: InterfaceType) -> Instance<Leg> {
    let mut i: Instance<Leg> = Instance::new("leg", interface, false, Box::new(|_, _, _| {}));
    for (name, value) in [
        ("stiffness", 40.0),
        ("rest_flexion", 0.8),
        ("beta2", 1.0),
        ("theta2_start", -0.8),
    ] {
        i.set_real(&[vr(name)], &[value]).unwrap();
    }
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn inputs_at(t: f64, values: &mut [f64; 10]) {
    values[0] = 0.3 * (6.0 * t).sin();
    values[1] = 1.8 * (6.0 * t).cos();
    values[2] = -10.8 * (6.0 * t).sin();
    values[9] = 2.0 * t.sin();
}

#[test]
fn the_right_hand_side_and_the_step_do_not_allocate() {
    // control: the counter does see an allocation
    count(true);
    let probe = std::hint::black_box(vec![1u8; 16]);
    count(false);
    drop(probe);
    assert!(allocations() > 0);

    let inputs: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let outputs = [vr("theta2"), vr("omega2"), vr("knee_angle"), vr("alpha2")];
    let mut values = [0.0; 10];
    let mut out = [0.0; 4];

    let mut me = leg(InterfaceType::ModelExchange);
    me.new_discrete_states().unwrap();
    me.enter_continuous_time_mode().unwrap();
    let (mut x, mut dx, mut z) = ([-0.8, 0.0], [0.0; 2], [0.0; 2]);
    reset();
    count(true);
    for k in 0..10_000 {
        let t = k as f64 * 1e-4;
        inputs_at(t, &mut values);
        me.set_real(&inputs, &values).unwrap();
        me.set_time(t).unwrap();
        me.set_continuous_states(&x).unwrap();
        me.get_derivatives(&mut dx).unwrap();
        me.get_event_indicators(&mut z).unwrap();
        me.completed_integrator_step().unwrap();
        x = [x[0] + 1e-4 * dx[0], x[1] + 1e-4 * dx[1]];
    }
    count(false);
    assert_eq!(
        allocations(),
        0,
        "allocations in Model Exchange's right-hand side"
    );
    assert!(z.iter().all(|&v| v > 0.0), "the knee stayed free: {z:?}");

    let mut cs = leg(InterfaceType::CoSimulation);
    reset();
    count(true);
    for k in 0..10_000 {
        let t = k as f64 * 1e-2;
        inputs_at(t, &mut values);
        cs.set_real(&inputs, &values).unwrap();
        cs.do_step(t, 1e-2).unwrap();
        cs.get_real(&outputs, &mut out).unwrap();
    }
    count(false);
    assert_eq!(allocations(), 0, "allocations in the Co-Simulation step");
    assert!(out.iter().all(|v| v.is_finite()));
    assert!(
        out[2] > 0.0 && out[2] < 2.4,
        "the knee stayed free: {out:?}"
    );
}
