//! TransfemoralFreeLeg's directional derivatives through the FMI layer (the
//! instance the C functions drive), against central differences through
//! the FMU itself: fmi2SetContinuousStates or fmi2SetReal of each known,
//! fmi2GetDerivatives and fmi2GetReal of the unknowns. Every state
//! derivative and Real output with respect to each state and input, with
//! the knee free and locked on its extension stop (the partials of both
//! friction models and both force points: `tests/forward_dynamics.rs`).

use transfemoral_knee::fmi::instance::{Instance, InterfaceType};
use transfemoral_knee::free_leg_fmu::FreeLegInstance;
use transfemoral_knee::free_leg_fmu::variables::TABLE;
use transfemoral_knee::model::KneeMode;

fn vr_of(name: &str) -> u32 {
    TABLE.value_reference(TABLE.by_name(name).expect("a variable"))
}

const STATES: [&str; 4] = ["theta1", "theta2", "omega1", "omega2"];
const UNKNOWNS: [&str; 10] = [
    "omega1",
    "omega2",
    "alpha1",
    "alpha2",
    "theta1",
    "knee_angle",
    "knee_velocity",
    "knee_power",
    "hip_power",
    "theta2",
];

fn started(x0: [f64; 4], parameters: &[(&str, f64)]) -> Instance<FreeLegInstance> {
    let mut i: Instance<FreeLegInstance> = Instance::new(
        "free leg",
        InterfaceType::ModelExchange,
        false,
        Box::new(|_, _, _| {}),
    );
    for (name, value) in STATES.iter().zip(x0) {
        i.set_real(&[vr_of(&format!("{name}_start"))], &[value])
            .unwrap();
    }
    for &(name, value) in parameters {
        i.set_real(&[vr_of(name)], &[value]).unwrap();
    }
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.new_discrete_states().unwrap();
    i.enter_continuous_time_mode().unwrap();
    i
}

/// The state derivatives and the Real outputs named in `UNKNOWNS`.
fn values(i: &mut Instance<FreeLegInstance>) -> Vec<f64> {
    let mut dx = [0.0; 4];
    i.get_derivatives(&mut dx).unwrap();
    let outputs = &UNKNOWNS[4..];
    let vrs: Vec<u32> = outputs.iter().map(|n| vr_of(n)).collect();
    let mut out = vec![0.0; vrs.len()];
    i.get_real(&vrs, &mut out).unwrap();
    dx.into_iter().chain(out).collect()
}

fn check_against_differences(
    i: &mut Instance<FreeLegInstance>,
    x0: [f64; 4],
    inputs: &[(&str, f64)],
) {
    for &(name, value) in inputs {
        i.set_real(&[vr_of(name)], &[value]).unwrap();
    }
    i.set_continuous_states(&x0).unwrap();
    let unknown_vrs: Vec<u32> = UNKNOWNS.iter().map(|n| vr_of(n)).collect();
    let knowns: Vec<(&str, f64)> = STATES
        .iter()
        .zip(x0)
        .map(|(&n, v)| (n, v))
        .chain(inputs.iter().copied())
        .collect();
    for (k, &(name, value)) in knowns.iter().enumerate() {
        let mut analytic = vec![0.0; UNKNOWNS.len()];
        i.get_directional_derivative(&unknown_vrs, &[vr_of(name)], &[1.0], &mut analytic)
            .unwrap();
        let h = 1e-6 * value.abs().max(1.0);
        let mut at = |delta: f64| {
            if k < 4 {
                let mut x = x0;
                x[k] += delta;
                i.set_continuous_states(&x).unwrap();
            } else {
                i.set_real(&[vr_of(name)], &[value + delta]).unwrap();
            }
            let v = values(i);
            i.set_continuous_states(&x0).unwrap();
            if k >= 4 {
                i.set_real(&[vr_of(name)], &[value]).unwrap();
            }
            v
        };
        let (plus, minus) = (at(h), at(-h));
        for (j, unknown) in UNKNOWNS.iter().enumerate() {
            // The outputs that are states are read as values: the state itself.
            let numeric = if j == 4 || j == 9 {
                f64::from(u8::from(*unknown == name))
            } else {
                (plus[j] - minus[j]) / (2.0 * h)
            };
            assert!(
                (analytic[j] - numeric).abs() <= 1e-6 * (1.0 + numeric.abs()),
                "d{unknown}/d{name}: {} vs {numeric}",
                analytic[j]
            );
        }
    }
}

#[test]
fn directional_derivatives_are_the_fmus_own_derivatives_free_and_locked() {
    let inputs = [
        ("hip_ax", 0.7),
        ("hip_ay", -1.2),
        ("F1", 80.0),
        ("F2", 500.0),
        ("cop_dx", 0.05),
        ("cop_dy", -0.4),
        ("knee_torque", 12.0),
        ("hip_torque", -25.0),
    ];
    let damped = [("beta1", 0.3), ("beta2", 0.8), ("stiffness", 30.0)];
    let free = [0.4, -0.2, 1.5, 0.9];
    let mut i = started(free, &damped);
    assert_eq!(i.model().mode(), KneeMode::Free);
    check_against_differences(&mut i, free, &inputs);
    // Hanging straight and still: the knee starts locked on its stop (the
    // stop's reaction holds it), and stays so under small nudges.
    let hanging = [0.0, 0.0, 0.0, 0.0];
    let mut i = started(hanging, &[("beta1", 0.3)]);
    assert_eq!(i.model().mode(), KneeMode::AtExtensionStop);
    check_against_differences(&mut i, [0.05, 0.05, 0.2, 0.2], &[("hip_torque", 3.0)]);
    // Refusals name the variable and leave the instance usable.
    let mut out = [0.0];
    let refused = i
        .get_directional_derivative(&[vr_of("knee_mode")], &[vr_of("theta1")], &[1.0], &mut out)
        .unwrap_err();
    assert!(refused.message.contains("knee_mode"), "{}", refused.message);
    let refused = i
        .get_directional_derivative(&[vr_of("alpha2")], &[vr_of("beta2")], &[1.0], &mut out)
        .unwrap_err();
    assert!(refused.message.contains("beta2"), "{}", refused.message);
    i.get_directional_derivative(&[vr_of("alpha2")], &[vr_of("hip_torque")], &[1.0], &mut out)
        .unwrap();
}
