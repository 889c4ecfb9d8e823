//! Shrinking rebounds in Co-Simulation: after an impact with restitution
//! the knee leaves its stop at the stop exactly (its indicator 0) and may
//! come back to it inside one substep. The step must see that return as a
//! contact: a free knee is never past its stop at a communication point,
//! and the knee locks when the rebounds die out, as the located events of
//! Model Exchange do.

use transfemoral_knee::fmi::instance::{Instance, InterfaceType};
use transfemoral_knee::free_leg_fmu::FreeLegInstance;
use transfemoral_knee::leg_fmu::Leg;

fn vr<M: transfemoral_knee::fmi::model::Model>(name: &str) -> u32 {
    let table = M::VARIABLES;
    table.value_reference(table.by_name(name).expect("a variable"))
}

/// (steps past the stop while free, the first time the knee is locked) of
/// a 1 ms Co-Simulation run of `seconds` with the FMU's default substep.
fn run<M: transfemoral_knee::fmi::model::Model>(
    start: &[(&str, f64)],
    seconds: f64,
) -> (usize, Option<f64>) {
    let mut i: Instance<M> = Instance::new(
        "contacts",
        InterfaceType::CoSimulation,
        false,
        Box::new(|_, _, _| {}),
    );
    for &(name, value) in start {
        i.set_real(&[vr::<M>(name)], &[value]).unwrap();
    }
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    let (angle, mode) = (vr::<M>("knee_angle"), vr::<M>("knee_mode"));
    let h = 1e-3;
    let (mut past, mut locked) = (0, None);
    for k in 0..(seconds / h).round() as usize {
        let t = k as f64 * h;
        i.do_step(t, h).unwrap();
        let mut phi = [0.0];
        i.get_real(&[angle], &mut phi).unwrap();
        let mut m = [0];
        i.get_integer(&[mode], &mut m).unwrap();
        if m[0] == 1 && phi[0] < -1e-9 {
            past += 1;
        }
        if m[0] == 2 && locked.is_none() {
            locked = Some(t + h);
        }
    }
    (past, locked)
}

/// The rebounds seen by the default substep (0.5 ms) and by one fifty
/// times shorter, which resolves each return within its own substep: the
/// same lock, to a communication step.
fn assert_contacts_kept<M: transfemoral_knee::fmi::model::Model>(
    start: &[(&str, f64)],
    seconds: f64,
) {
    let (past, locked) = run::<M>(start, seconds);
    let fine: Vec<(&str, f64)> = start
        .iter()
        .copied()
        .chain([("max_substep", 1e-5)])
        .collect();
    let (fine_past, fine_locked) = run::<M>(&fine, seconds);
    assert_eq!(
        (past, fine_past),
        (0, 0),
        "communication points with the free knee past its stop"
    );
    let (locked, fine_locked) = (
        locked.expect("the rebounds die out"),
        fine_locked.expect("locks"),
    );
    assert!(
        (locked - fine_locked).abs() <= 1.5e-3,
        "locked at {locked} s, finely at {fine_locked} s"
    );
}

#[test]
fn the_free_leg_never_rests_past_its_stop_between_rebounds() {
    // Before the fix, from (0, -0.7): 273 of 3000 points past the stop over
    // 3 s, locked at 1.061 s instead of 0.788 s.
    for start in [(0.0, -0.7), (0.5, -0.5), (0.3, -0.7)] {
        assert_contacts_kept::<FreeLegInstance>(
            &[
                ("theta1_start", start.0),
                ("theta2_start", start.1),
                ("restitution", 0.3),
            ],
            2.0,
        );
    }
}

#[test]
fn the_prescribed_thigh_leg_keeps_its_contacts() {
    assert_contacts_kept::<Leg>(&[("theta2_start", -0.7), ("restitution", 0.1)], 2.5);
}
