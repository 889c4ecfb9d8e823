//! TransfemoralFreeLeg through its C ABI: the random FMI call sequences of
//! TransfemoralLeg's test (`tests/support/leg_random_sequences.rs`: the
//! states-and-events functions with array sizes that are right and wrong,
//! NULL arrays, NaN and ±∞ states; the state machine of FMI 2.0's tables,
//! restated independently of `crates/fmi-layer/src/state_machine.rs`) with four states.
//! Invariants: nothing panics or hangs; the status is never Warning or
//! Fatal; an illegal call returns Error and does not change the state; a
//! wrong size or NULL array is an Error; OK values are finite; a
//! directional derivative of what is not a state or a Real output, or with
//! respect to what is not a state or an input, is an Error.
//!
//! A second property: every state such a sequence reaches serializes, reads
//! back into a fresh instance and serializes to the same bytes.
//!
//! `PROPTEST_CASES` sets the number of sequences; the seed is fixed unless
//! `PROPTEST_RNG_SEED` is given (`random`: soak).

use proptest::prelude::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use transfemoral_free_leg_fmu::*;
use transfemoral_knee::fmi::*;
use transfemoral_knee::free_leg_fmu::variables::{TABLE, guid};

#[path = "../../../tests/support/fmu_state.rs"]
mod fmu_state;
#[path = "../../../tests/support/proptest_config.rs"]
mod proptest_settings;
use proptest_settings::proptest_config;

/// The leg's continuous states and event indicators: the sizes a master
/// must pass.
const STATES: usize = 4;
const INDICATORS: usize = 2;

/// A directional derivative of what is not a state or a Real output (value
/// references 8 to 17) or with respect to what is not a state or an input
/// (0 to 11) must be an Error.
fn derivative_refused(unknowns: &[u32], knowns: &[u32]) -> bool {
    !(unknowns.iter().all(|r| (8..=17).contains(r)) && knowns.iter().all(|r| *r <= 11))
}

include!("../../../tests/support/leg_random_sequences.rs");

/// Operations that reach the states that are hard to serialize: a knee
/// on a stop (the leg started on one, a restitution, a flexion stop near),
/// torques and their derivatives, start times moved, steps with events.
fn state_making_op() -> impl Strategy<Value = Op> {
    let (theta1_start, theta2_start) = (vr("theta1_start"), vr("theta2_start"));
    let (restitution, flexion_stop) = (vr("restitution"), vr("flexion_stop"));
    let (hip_torque, knee_torque) = (vr("hip_torque"), vr("knee_torque"));
    prop_oneof![
        6 => any_op(),
        2 => (-1.0..1.0f64).prop_map(move |x| Op::SetReal(vec![theta2_start], vec![x])),
        2 => (-1.0..1.0f64).prop_map(move |x| Op::SetReal(vec![theta1_start], vec![x])),
        1 => (0.0..1.0f64).prop_map(move |x| Op::SetReal(vec![restitution], vec![x])),
        1 => (0.1..0.8f64).prop_map(move |x| Op::SetReal(vec![flexion_stop], vec![x])),
        2 => (-200.0..200.0f64).prop_map(move |x| Op::SetReal(vec![knee_torque], vec![x])),
        2 => (-200.0..200.0f64).prop_map(move |x| Op::SetReal(vec![hip_torque], vec![x])),
        1 => (1i32..2, -50.0..50.0f64).prop_map(move |(order, x)| Op::InputDerivative(hip_torque, order, x)),
        3 => (Just(0.0), prop_oneof![0.001..0.05f64, 0.05..0.3f64]).prop_map(|(dt, h)| Op::DoStep(dt, h)),
        2 => (-1.0..1.0f64, -1.0..1.0f64, -5.0..5.0f64, -5.0..5.0f64)
            .prop_map(|(a, b, c, d)| Op::SetStates(vec![a, b, c, d])),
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
