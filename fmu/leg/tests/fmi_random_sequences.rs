//! TransfemoralLeg through its C ABI: random FMI call sequences with random
//! arguments, the continuous states and event indicators among them
//! (fmi2SetContinuousStates, fmi2GetContinuousStates, fmi2GetDerivatives,
//! fmi2GetEventIndicators, fmi2GetNominalsOfContinuousStates,
//! fmi2CompletedIntegratorStep, fmi2NewDiscreteStates, with array sizes
//! that are right and wrong, NULL arrays, NaN and ±∞ states) and
//! fmi2GetDirectionalDerivative. Invariants:
//! nothing panics or hangs; the status is never Warning or Fatal; an
//! illegal call returns Error and does not change the state; a wrong size
//! or NULL array is an Error; OK values are finite; the state machine
//! follows FMI 2.0's tables, restated here independently of
//! `crates/fmi-layer/src/state_machine.rs` (section 3.2.3 for Model Exchange, 4.2.4 for
//! Co-Simulation).
//!
//! A second property: every state such a sequence reaches serializes, reads
//! back into a fresh instance and serializes to the same bytes.
//!
//! `PROPTEST_CASES` sets the number of sequences; the seed is fixed unless
//! `PROPTEST_RNG_SEED` is given (`random`: soak).

use proptest::prelude::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::leg_fmu::variables::{TABLE, guid};
use transfemoral_leg_fmu::*;

#[path = "../../../tests/support/fmu_state.rs"]
mod fmu_state;
#[path = "../../../tests/support/proptest_config.rs"]
mod proptest_settings;
use proptest_settings::proptest_config;

/// The leg's continuous states and event indicators: the sizes a master
/// must pass.
const STATES: usize = 2;
const INDICATORS: usize = 2;

/// A directional derivative of what is not a state or a Real output (value
/// references 10 to 15) or with respect to what is not a state or an input
/// (0 to 11) must be an Error.
fn derivative_refused(unknowns: &[u32], knowns: &[u32]) -> bool {
    !(unknowns.iter().all(|r| (10..=15).contains(r)) && knowns.iter().all(|r| *r <= 11))
}

include!("../../../tests/support/leg_random_sequences.rs");

/// Operations that reach the states that are hard to serialize: a knee
/// on a stop (the shank started on one, a restitution, a flexion stop
/// near), input derivatives, start times moved, steps with events.
fn state_making_op() -> impl Strategy<Value = Op> {
    let (theta1, theta2_start, restitution) = (vr("theta1"), vr("theta2_start"), vr("restitution"));
    let (flexion_stop, alpha1, torque) = (vr("flexion_stop"), vr("alpha1"), vr("knee_torque"));
    prop_oneof![
        6 => any_op(),
        2 => (-1.0..1.0f64).prop_map(move |x| Op::SetReal(vec![theta2_start], vec![x])),
        2 => (-1.0..1.0f64).prop_map(move |x| Op::SetReal(vec![theta1], vec![x])),
        1 => (0.0..1.0f64).prop_map(move |x| Op::SetReal(vec![restitution], vec![x])),
        1 => (0.1..0.8f64).prop_map(move |x| Op::SetReal(vec![flexion_stop], vec![x])),
        2 => (-200.0..200.0f64).prop_map(move |x| Op::SetReal(vec![torque], vec![x])),
        1 => (1i32..2, -50.0..50.0f64).prop_map(move |(order, x)| Op::InputDerivative(alpha1, order, x)),
        3 => (Just(0.0), prop_oneof![0.001..0.05f64, 0.05..0.3f64]).prop_map(|(dt, h)| Op::DoStep(dt, h)),
        2 => (-1.0..1.0f64, -5.0..5.0f64).prop_map(|(a, b)| Op::SetStates(vec![a, b])),
    ]
}

proptest! {
    #![proptest_config(proptest_config(5_000))]

    /// Every state a legal or illegal call sequence reaches serializes, reads
    /// back into a fresh instance and serializes to the same bytes.
    #[test]
    fn every_reachable_state_reads_back_to_the_same_bytes(cs in any::<bool>(), ops in prop::collection::vec(state_making_op(), 1..16)) {
        let h = Harness::new(cs);
        h.state_round_trips_exactly()?;
        let mut h = h;
        for op in &ops {
            h.apply(op)?;
            h.state_round_trips_exactly()?;
        }
    }
}
