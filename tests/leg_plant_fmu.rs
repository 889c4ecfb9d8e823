//! TransfemoralLeg through the FMI layer (the instance the C functions
//! drive): the shank as a pendulum under the thigh, whose swing, impact
//! and rebound are known in closed form (the complete elliptic integral of
//! the first kind by the arithmetic-geometric mean: an independent
//! reference), in Co-Simulation at several communication steps and in a
//! Model Exchange loop.

use transfemoral_knee::fmi::instance::{Instance, InterfaceType, ModelState, Status};
use transfemoral_knee::leg_fmu::Leg;
use transfemoral_knee::leg_fmu::variables::{TABLE, vr};
use transfemoral_knee::model::Params;

fn vr_of(name: &str) -> u32 {
    TABLE.value_reference(TABLE.by_name(name).expect("a variable"))
}

/// The shank as a compound pendulum about a fixed knee: J = I2 + m2 r2²
/// and ω0² = m2 g r2 / J (docs/model.md's second row with the thigh still).
fn pendulum() -> (f64, f64) {
    let p = Params::default();
    let j = p.i2 + p.m2 * p.r2 * p.r2;
    (j, (p.m2 * p.g * p.r2 / j).sqrt())
}

/// K(k) = π / (2 AGM(1, √(1 − k²))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        (a, b) = ((a + b) / 2.0, (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// The time from rest at amplitude A to the bottom: K(sin(A/2)) / ω0.
fn quarter_period(amplitude: f64) -> f64 {
    elliptic_k((amplitude / 2.0).sin()) / pendulum().1
}

fn leg(interface: InterfaceType, settings: &[(&str, f64)]) -> Instance<Leg> {
    let mut i: Instance<Leg> = Instance::new("leg", interface, false, Box::new(|_, _, _| {}));
    for &(name, value) in settings {
        i.set_real(&[vr_of(name)], &[value]).unwrap();
    }
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn read(i: &mut Instance<Leg>, names: &[&str]) -> Vec<f64> {
    let vrs: Vec<u32> = names.iter().map(|n| vr_of(n)).collect();
    let mut values = vec![0.0; vrs.len()];
    i.get_real(&vrs, &mut values).unwrap();
    values
}

const AMPLITUDE: f64 = 0.3;

/// The shank let go at 0.3 rad of knee flexion under a still, vertical
/// thigh, without friction: it swings forward onto the extension stop,
/// rebounds with half its speed and rises to the amplitude energy gives.
fn rebound_settings() -> Vec<(&'static str, f64)> {
    vec![
        ("theta2_start", -AMPLITUDE),
        ("beta2", 0.0),
        ("restitution", 0.5),
    ]
}

#[test]
fn co_simulation_finds_the_impact_inside_any_communication_step() {
    let (_, omega0) = pendulum();
    // Energy: the rebound at half the impact speed rises to 1 − cos Aa = ¼ (1 − cos A).
    let rebound = (1.0 - 0.25 * (1.0 - AMPLITUDE.cos())).acos();
    let impact = quarter_period(AMPLITUDE);
    let top = impact + quarter_period(rebound);
    let speed = (2.0 * omega0 * omega0 * (1.0 - AMPLITUDE.cos())).sqrt();
    for h in [1e-3, 7e-3, 0.01, 0.05, 0.1] {
        let mut i = leg(InterfaceType::CoSimulation, &rebound_settings());
        let mut t = 0.0;
        while t + h < top {
            i.do_step(t, h).unwrap();
            t += h;
        }
        i.do_step(t, top - t).unwrap();
        let [theta2, omega2] = read(&mut i, &["theta2", "omega2"])[..] else {
            unreachable!()
        };
        assert_eq!(i.model().events, 1, "h = {h}: one impact");
        // A late or early impact by δt leaves the shank δt·(speed/2) off
        // its top's velocity; 1e-9 rad/s is an event within about 1e-9 s.
        assert!(
            (theta2 + rebound).abs() < 1e-9,
            "h = {h}: theta2 {theta2} against {}",
            -rebound
        );
        assert!(
            omega2.abs() < 1e-9 * speed,
            "h = {h}: omega2 {omega2} at the top"
        );
    }
}

#[test]
fn a_plastic_impact_locks_the_knee_and_a_flexing_torque_frees_it() {
    let settings = [("theta2_start", -AMPLITUDE), ("beta2", 0.0)];
    let mut i = leg(InterfaceType::CoSimulation, &settings);
    let impact = quarter_period(AMPLITUDE);
    i.do_step(0.0, impact + 0.01).unwrap();
    let mut mode = [0];
    i.get_integer(&[vr::KNEE_MODE], &mut mode).unwrap();
    assert_eq!(mode, [2], "locked at the extension stop");
    assert_eq!(
        read(&mut i, &["theta2", "omega2", "knee_angle"]),
        [0.0, 0.0, 0.0]
    );
    // The thigh's input jumps back (as a master's first exchange does):
    // the locked shank moves with it, gravity keeping it on the stop.
    i.set_real(&[vr_of("theta1")], &[-0.05]).unwrap();
    i.do_step(impact + 0.01, 1e-3).unwrap();
    i.get_integer(&[vr::KNEE_MODE], &mut mode).unwrap();
    assert_eq!(mode, [2]);
    assert_eq!(read(&mut i, &["theta2", "knee_angle"]), [-0.05, 0.0]);
    let impact = impact + 1e-3;
    // A torque that flexes the knee (negative: extension is positive) frees it.
    i.set_real(&[vr_of("knee_torque")], &[-5.0]).unwrap();
    i.do_step(impact + 0.01, 0.01).unwrap();
    i.get_integer(&[vr::KNEE_MODE], &mut mode).unwrap();
    assert_eq!(mode, [1]);
    assert!(read(&mut i, &["knee_angle"])[0] > 0.0);
}

#[test]
fn a_knee_started_beyond_its_extension_stop_is_refused_and_the_instance_stays_usable() {
    let mut i: Instance<Leg> = Instance::new(
        "leg",
        InterfaceType::CoSimulation,
        false,
        Box::new(|_, _, _| {}),
    );
    i.set_real(&[vr_of("theta2_start")], &[0.2]).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    let failure = i.exit_initialization_mode().unwrap_err();
    assert_eq!(failure.status, Status::Error);
    assert!(
        failure.message.contains("theta2_start = 0.2 rad"),
        "{}",
        failure.message
    );
    assert!(
        failure.message.contains("set theta2_start"),
        "{}",
        failure.message
    );
    assert_eq!(i.state(), ModelState::InitializationMode);
    i.set_real(&[vr_of("theta2_start")], &[-0.2]).unwrap();
    i.exit_initialization_mode().unwrap();
}

#[test]
fn a_step_that_cannot_be_taken_is_discarded_and_changes_nothing() {
    let mut i = leg(InterfaceType::CoSimulation, &[("theta2_start", -0.3)]);
    i.do_step(0.0, 0.01).unwrap();
    let before = read(&mut i, &["theta2", "omega2"]);
    i.set_real(&[vr_of("F2")], &[f64::MAX]).unwrap();
    let failure = i.do_step(0.01, 0.01).unwrap_err();
    assert_eq!(failure.status, Status::Discard, "{}", failure.message);
    assert!(failure.message.contains("not taken"), "{}", failure.message);
    assert_eq!(read(&mut i, &["theta2", "omega2"]), before);
}

/// A master's Model Exchange loop (RK4 on the derivatives, the event
/// located by bisection on the indicators, handled in event mode).
#[test]
fn model_exchange_gives_the_states_derivatives_and_the_impact() {
    let mut i = leg(InterfaceType::ModelExchange, &rebound_settings());
    i.enter_continuous_time_mode().unwrap();
    let (mut x, mut z) = ([0.0; 2], [0.0; 2]);
    i.get_continuous_states(&mut x).unwrap();
    assert_eq!(x, [-AMPLITUDE, 0.0]);
    let deriv = |i: &mut Instance<Leg>, x: [f64; 2]| {
        i.set_continuous_states(&x).unwrap();
        let mut dx = [0.0; 2];
        i.get_derivatives(&mut dx).unwrap();
        dx
    };
    let rk4 = |i: &mut Instance<Leg>, x: [f64; 2], dt: f64| {
        let k1 = deriv(i, x);
        let k2 = deriv(i, [x[0] + dt / 2.0 * k1[0], x[1] + dt / 2.0 * k1[1]]);
        let k3 = deriv(i, [x[0] + dt / 2.0 * k2[0], x[1] + dt / 2.0 * k2[1]]);
        let k4 = deriv(i, [x[0] + dt * k3[0], x[1] + dt * k3[1]]);
        [
            x[0] + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]
    };
    let (mut t, dt) = (0.0, 1e-3);
    loop {
        let next = rk4(&mut i, x, dt);
        i.set_continuous_states(&next).unwrap();
        i.get_event_indicators(&mut z).unwrap();
        if z[0] <= 0.0 {
            // Bisect the crossing inside [t, t + dt].
            let (mut a, mut b) = (0.0, dt);
            while b - a > 1e-13 {
                let m = (a + b) / 2.0;
                let xm = rk4(&mut i, x, m);
                i.set_continuous_states(&xm).unwrap();
                i.get_event_indicators(&mut z).unwrap();
                if z[0] <= 0.0 { b = m } else { a = m }
            }
            x = rk4(&mut i, x, b);
            t += b;
            break;
        }
        x = next;
        t += dt;
    }
    assert!(
        (t - quarter_period(AMPLITUDE)).abs() < 1e-9,
        "impact at {t}"
    );
    i.set_continuous_states(&x).unwrap();
    i.enter_event_mode().unwrap();
    let update = i.new_discrete_states().unwrap();
    assert!(update.states_changed);
    i.get_continuous_states(&mut x).unwrap();
    assert_eq!(x[0], 0.0, "on the stop");
    let (_, omega0) = pendulum();
    let speed = (2.0 * omega0 * omega0 * (1.0 - AMPLITUDE.cos())).sqrt();
    assert!(
        (x[1] + 0.5 * speed).abs() < 1e-8,
        "rebound {} against {}",
        x[1],
        -0.5 * speed
    );
}

/// The choice parameters the leg takes from the knee FMU (friction_model,
/// grf_point) keep the knee's code lists: a row copied with the knee's own
/// index into its code lists named the leg's knee_mode codes for grf_point
/// (found by the leg's random call sequences: grf_point = 3 was accepted).
#[test]
fn the_choices_taken_from_the_knee_keep_their_codes() {
    use transfemoral_knee::knee_fmu::variables::TABLE as KNEE;
    for name in ["friction_model", "grf_point"] {
        let leg = TABLE.choice_type(TABLE.by_name(name).unwrap()).unwrap();
        let knee = KNEE.choice_type(KNEE.by_name(name).unwrap()).unwrap();
        assert_eq!(leg.name, knee.name, "{name}");
        assert_eq!(leg.items, knee.items, "{name}");
    }
}

/// fmi2GetDirectionalDerivative in Model Exchange against central
/// differences through the FMU itself (fmi2SetContinuousStates or
/// fmi2SetReal of each known, fmi2GetDerivatives and fmi2GetReal of the
/// unknowns): every state derivative and Real output with respect to each
/// state and input, a damped, sprung knee under a moving thigh with a
/// force at the foot point (both points and both friction models:
/// `tests/forward_dynamics.rs`), within 1e-6 of each column's scale.
#[test]
fn directional_derivatives_are_the_fmus_own_derivatives() {
    let mut i = leg(
        InterfaceType::ModelExchange,
        &[("beta2", 0.8), ("stiffness", 30.0), ("theta2_start", -0.2)],
    );
    i.new_discrete_states().unwrap();
    i.enter_continuous_time_mode().unwrap();
    let inputs = [
        ("theta1", 0.4),
        ("omega1", 1.5),
        ("alpha1", -6.0),
        ("hip_ax", 0.7),
        ("hip_ay", -1.2),
        ("F1", 80.0),
        ("F2", 500.0),
        ("cop_dx", 0.05),
        ("cop_dy", -0.4),
        ("knee_torque", 12.0),
    ];
    for (name, value) in inputs {
        i.set_real(&[vr_of(name)], &[value]).unwrap();
    }
    let x0 = [-0.2, 0.9];
    i.set_continuous_states(&x0).unwrap();
    let unknowns = [
        "omega2",
        "alpha2",
        "knee_angle",
        "knee_velocity",
        "knee_power",
    ];
    let unknown_vrs: Vec<u32> = unknowns.iter().map(|n| vr_of(n)).collect();
    let values = |i: &mut Instance<Leg>| -> Vec<f64> {
        let mut dx = [0.0; 2];
        i.get_derivatives(&mut dx).unwrap();
        let mut out = vec![0.0; 3];
        i.get_real(
            &[
                vr_of("knee_angle"),
                vr_of("knee_velocity"),
                vr_of("knee_power"),
            ],
            &mut out,
        )
        .unwrap();
        vec![dx[0], dx[1], out[0], out[1], out[2]]
    };
    let knowns: Vec<(&str, f64)> = [("theta2", -0.2), ("omega2", 0.9)]
        .into_iter()
        .chain(inputs)
        .collect();
    for (name, value) in knowns {
        let mut analytic = vec![0.0; unknowns.len()];
        i.get_directional_derivative(&unknown_vrs, &[vr_of(name)], &[1.0], &mut analytic)
            .unwrap();
        let h = 1e-6 * value.abs().max(1.0);
        let mut at = |delta: f64| {
            match name {
                "theta2" => i.set_continuous_states(&[x0[0] + delta, x0[1]]).map(|_| ()),
                "omega2" => i.set_continuous_states(&[x0[0], x0[1] + delta]).map(|_| ()),
                _ => i.set_real(&[vr_of(name)], &[value + delta]).map(|_| ()),
            }
            .unwrap();
            let v = values(&mut i);
            match name {
                "theta2" | "omega2" => i.set_continuous_states(&x0).map(|_| ()),
                _ => i.set_real(&[vr_of(name)], &[value]).map(|_| ()),
            }
            .unwrap();
            v
        };
        let (plus, minus) = (at(h), at(-h));
        for (k, unknown) in unknowns.iter().enumerate() {
            let numeric = (plus[k] - minus[k]) / (2.0 * h);
            assert!(
                (analytic[k] - numeric).abs() <= 1e-6 * (1.0 + numeric.abs()),
                "d{unknown}/d{name}: {} vs {numeric}",
                analytic[k]
            );
        }
    }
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
    i.get_directional_derivative(&[vr_of("alpha2")], &[vr_of("alpha1")], &[1.0], &mut out)
        .unwrap();
}
