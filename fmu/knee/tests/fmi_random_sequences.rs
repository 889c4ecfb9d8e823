//! Random FMI call sequences with random arguments (NULL pointers, NaN, ±∞,
//! huge values, bad step sizes, unknown and duplicate value references,
//! nvr = 0) through the C ABI. Invariants: nothing panics or aborts; the
//! status is never Warning or Fatal; an illegal call returns Error and does
//! not change the state; OK outputs are finite; the state machine follows
//! the FMI 2.0 tables (restated here, independently of `src/instance.rs`).
//!
//! A second property: every state such a sequence reaches serializes and
//! reads back to the same bytes (30 000 sequences).
//!
//! `PROPTEST_CASES` sets the number of sequences (default 100 000 here);
//! the seed is fixed unless `PROPTEST_RNG_SEED` is given (`random`: soak).

mod common;
#[path = "../../../tests/support/fmu_state.rs"]
mod fmu_state;

use proptest::prelude::*;
use std::ptr::{null, null_mut};
use transfemoral_knee::Inputs;
use transfemoral_knee::fmi::*;
use transfemoral_knee_fmu::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    Event,
    Continuous,
    StepComplete,
    StepFailed,
    Terminated,
}

#[derive(Debug, Clone)]
enum Op {
    Setup(f64),
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetReal(Vec<u32>, Vec<f64>),
    SetRealNull(usize),
    GetReal(Vec<u32>),
    SetInteger(u32, i32),
    DoStep(f64, f64),
    SetTime(f64),
    EnterEventMode,
    EnterContinuousTimeMode,
    NewDiscreteStates,
    SaveState,
    RestoreState,
    SerializeRoundTrip,
    Derivative(Vec<u32>, Vec<u32>, f64),
    InputDerivative(u32, i32, f64),
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0..3.0f64,
        1 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

fn any_vr() -> impl Strategy<Value = u32> {
    prop_oneof![8 => 0u32..34, 1 => Just(34u32), 1 => Just(u32::MAX)]
}

fn any_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        any_f64().prop_map(Op::Setup),
        Just(Op::EnterInit),
        Just(Op::ExitInit),
        Just(Op::Terminate),
        Just(Op::Reset),
        (0usize..6).prop_flat_map(|n| (
            prop::collection::vec(any_vr(), n),
            prop::collection::vec(any_f64(), n)
        ))
        .prop_map(|(v, x)| Op::SetReal(v, x)),
        (0usize..3).prop_map(Op::SetRealNull),
        prop::collection::vec(any_vr(), 0..6).prop_map(Op::GetReal),
        (any_vr(), -1i32..5).prop_map(|(v, x)| Op::SetInteger(v, x)),
        (prop_oneof![Just(0.0), -1.0..1.0f64, Just(f64::NAN)], prop_oneof![4 => 0.001..0.1f64, 1 => Just(0.0), 1 => Just(-0.01), 1 => Just(f64::NAN), 1 => Just(1e308)])
            .prop_map(|(dt, h)| Op::DoStep(dt, h)),
        any_f64().prop_map(Op::SetTime),
        Just(Op::EnterEventMode),
        Just(Op::EnterContinuousTimeMode),
        Just(Op::NewDiscreteStates),
        Just(Op::SaveState),
        Just(Op::RestoreState),
        Just(Op::SerializeRoundTrip),
        (prop::collection::vec(any_vr(), 0..4), prop::collection::vec(any_vr(), 0..4), any_f64())
            .prop_map(|(u, k, s)| Op::Derivative(u, k, s)),
        (any_vr(), 0i32..4, any_f64()).prop_map(|(v, o, x)| Op::InputDerivative(v, o, x)),
    ]
}

/// Is `op` allowed in `st` for the interface (FMI 2.0 state tables)?
fn allowed(op: &Op, st: St, cs: bool) -> bool {
    use St::*;
    let after_init = matches!(
        st,
        Init | Event | Continuous | StepComplete | StepFailed | Terminated
    );
    match op {
        Op::Setup(_) | Op::EnterInit => st == Instantiated,
        Op::ExitInit => st == Init,
        Op::Terminate => matches!(st, Event | Continuous | StepComplete | StepFailed),
        Op::Reset | Op::SaveState | Op::RestoreState | Op::SerializeRoundTrip => true,
        Op::SetReal(..) | Op::SetRealNull(_) => {
            matches!(st, Instantiated | Init | Event | Continuous | StepComplete)
        }
        Op::SetInteger(..) => matches!(st, Instantiated | Init | Event | StepComplete),
        Op::GetReal(_) | Op::Derivative(..) => after_init,
        Op::DoStep(..) => cs && st == StepComplete,
        Op::InputDerivative(..) => cs && matches!(st, Instantiated | Init | StepComplete),
        Op::SetTime(_) | Op::EnterEventMode => !cs && matches!(st, Event | Continuous),
        Op::EnterContinuousTimeMode | Op::NewDiscreteStates => !cs && st == Event,
    }
}

struct Harness {
    c: fmi2Component,
    cs: bool,
    st: St,
    time: f64,
    saved: Option<(fmi2FMUstate, St, f64)>,
}

impl Harness {
    fn new(cs: bool) -> Self {
        let c = common::instantiate("random", cs as i32);
        Harness {
            c,
            cs,
            st: St::Instantiated,
            time: 0.0,
            saved: None,
        }
    }

    /// Runs one operation, checks the invariants, updates the model state.
    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let legal = allowed(op, self.st, self.cs);
        let c = self.c;
        // SAFETY: every pointer passed is valid for its length, or NULL where the test wants NULL.
        let status = unsafe {
            match op {
                Op::Setup(t) => fmi2SetupExperiment(c, 0, 0.0, *t, 0, 0.0),
                Op::EnterInit => fmi2EnterInitializationMode(c),
                Op::ExitInit => fmi2ExitInitializationMode(c),
                Op::Terminate => fmi2Terminate(c),
                Op::Reset => fmi2Reset(c),
                Op::SetReal(v, x) => fmi2SetReal(c, v.as_ptr(), v.len(), x.as_ptr()),
                Op::SetRealNull(n) => fmi2SetReal(c, null(), *n, null()),
                Op::GetReal(v) => {
                    let mut out = vec![0.0; v.len()];
                    let s = fmi2GetReal(c, v.as_ptr(), v.len(), out.as_mut_ptr());
                    if s == 0 {
                        prop_assert!(
                            out.iter().all(|x| x.is_finite()),
                            "OK with non-finite values {out:?}"
                        );
                    }
                    s
                }
                Op::SetInteger(v, x) => fmi2SetInteger(c, v, 1, x),
                Op::DoStep(dt, h) => fmi2DoStep(c, self.time + dt, *h, 1),
                Op::SetTime(t) => fmi2SetTime(c, *t),
                Op::EnterEventMode => fmi2EnterEventMode(c),
                Op::EnterContinuousTimeMode => fmi2EnterContinuousTimeMode(c),
                Op::NewDiscreteStates => {
                    let mut info = std::mem::zeroed::<fmi2EventInfo>();
                    fmi2NewDiscreteStates(c, &mut info)
                }
                Op::SaveState => {
                    let mut s = self.saved.map_or(null_mut(), |(p, _, _)| p);
                    let status = fmi2GetFMUstate(c, &mut s);
                    if status == 0 {
                        self.saved = Some((s, self.st, self.time));
                    }
                    status
                }
                Op::RestoreState => match self.saved {
                    Some((s, st, time)) => {
                        let status = fmi2SetFMUstate(c, s);
                        if status == 0 {
                            self.st = st;
                            self.time = time;
                        }
                        status
                    }
                    None => fmi2SetFMUstate(c, null_mut()),
                },
                Op::SerializeRoundTrip => {
                    let mut s = null_mut();
                    let mut status = fmi2GetFMUstate(c, &mut s);
                    if status == 0 {
                        let mut size = 0usize;
                        prop_assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), 0);
                        let mut bytes = vec![0 as fmi2Byte; size];
                        prop_assert_eq!(fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size), 0);
                        let mut back = null_mut();
                        prop_assert_eq!(
                            fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut back),
                            0
                        );
                        status = fmi2SetFMUstate(c, back);
                        fmi2FreeFMUstate(c, &mut back);
                        fmi2FreeFMUstate(c, &mut s);
                    }
                    status
                }
                Op::Derivative(u, k, seed) => {
                    let seeds = vec![*seed; k.len()];
                    let mut out = vec![0.0; u.len()];
                    fmi2GetDirectionalDerivative(
                        c,
                        u.as_ptr(),
                        u.len(),
                        k.as_ptr(),
                        k.len(),
                        seeds.as_ptr(),
                        out.as_mut_ptr(),
                    )
                }
                Op::InputDerivative(v, o, x) => fmi2SetRealInputDerivatives(c, v, 1, o, x),
            }
        };
        prop_assert!(
            matches!(status, 0..=3),
            "{op:?} in {:?} returned {status}",
            self.st
        );
        if status == 1 {
            // a read of a non-finite output in Co-Simulation (where the
            // standard leaves fmi2Discard to fmi2DoStep), or a non-finite
            // directional derivative in either interface (FMI 2.0.4 section
            // 2.1.3 allows it no fmi2Discard): values written, a warning
            prop_assert!(
                (self.cs && matches!(op, Op::GetReal(_))) || matches!(op, Op::Derivative(..)),
                "{op:?} warned"
            );
            return Ok(());
        }
        if !legal {
            prop_assert_eq!(
                status,
                3,
                "illegal {:?} in {:?} was not refused",
                op,
                self.st
            );
            return Ok(());
        }
        if status == 2 {
            // only a step, or in Model Exchange an output evaluation, may be discarded
            prop_assert!(
                matches!(op, Op::DoStep(..)) || (!self.cs && matches!(op, Op::GetReal(_))),
                "{op:?} discarded"
            );
            if matches!(op, Op::DoStep(..)) {
                self.st = St::StepFailed;
            }
            return Ok(());
        }
        if status == 0 {
            match op {
                Op::EnterInit => self.st = St::Init,
                Op::ExitInit => self.st = if self.cs { St::StepComplete } else { St::Event },
                Op::Terminate => self.st = St::Terminated,
                Op::Reset => {
                    self.st = St::Instantiated;
                    self.time = 0.0;
                }
                Op::Setup(t) => self.time = *t,
                Op::DoStep(dt, h) => self.time = self.time + dt + h,
                Op::EnterEventMode => self.st = St::Event,
                Op::EnterContinuousTimeMode => self.st = St::Continuous,
                _ => {}
            }
        }
        Ok(())
    }
}

impl Harness {
    fn state_round_trips_exactly(&self) -> Result<(), TestCaseError> {
        let fresh = common::instantiate("fresh", self.cs as i32);
        fmu_state::round_trips_exactly(self.c, fresh, &self.st)
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        // SAFETY: the state and the instance are freed once.
        unsafe {
            if let Some((mut s, _, _)) = self.saved.take() {
                fmi2FreeFMUstate(self.c, &mut s);
            }
            fmi2FreeInstance(self.c);
        }
    }
}

proptest! {
    #![proptest_config(common::proptest_config(100_000))]

    #[test]
    fn random_call_sequences_keep_the_invariants(cs in any::<bool>(), ops in prop::collection::vec(any_op(), 1..24)) {
        let mut h = Harness::new(cs);
        for op in &ops {
            h.apply(op)?;
        }
    }
}

/// Operations that lead to the states that are hard to serialize: the
/// `differentiate` mode (θ samples with their times), input derivatives of
/// β2 that a step would extrapolate below 0, start times moved back and
/// forth, Model Exchange's time past the stop time.
fn state_making_op() -> impl Strategy<Value = Op> {
    let derivative_source = common::vr("derivative_source");
    let theta = common::vr("theta1");
    let beta2 = common::vr("beta2");
    prop_oneof![
        6 => any_op(),
        2 => (1i32..4).prop_map(move |code| Op::SetInteger(derivative_source, code)),
        2 => (-3.0..3.0f64).prop_map(move |x| Op::SetReal(vec![theta], vec![x])),
        1 => (0.0..1.0f64).prop_map(move |x| Op::SetReal(vec![beta2], vec![x])),
        2 => (prop_oneof![Just(-1.0), Just(5.0), Just(1.0), -2.0..2.0f64]).prop_map(Op::Setup),
        1 => (1i32..3, -5.0..5.0f64).prop_map(move |(order, x)| Op::InputDerivative(beta2, order, x)),
        1 => (1i32..3, -5.0..5.0f64).prop_map(move |(order, x)| Op::InputDerivative(theta, order, x)),
        2 => (Just(0.0), prop_oneof![0.001..0.5f64, 0.5..2.0f64]).prop_map(|(dt, h)| Op::DoStep(dt, h)),
        1 => (0.0..3.0f64).prop_map(Op::SetTime),
    ]
}

proptest! {
    #![proptest_config(common::proptest_config(30_000))]

    /// Every state a legal or illegal call sequence reaches serializes, reads
    /// back into a fresh instance and serializes to the same bytes.
    #[test]
    fn every_reachable_state_reads_back_to_the_same_bytes(cs in any::<bool>(), ops in prop::collection::vec(state_making_op(), 1..16)) {
        let mut h = Harness::new(cs);
        h.state_round_trips_exactly()?;
        for op in &ops {
            h.apply(op)?;
            h.state_round_trips_exactly()?;
        }
    }
}

/// One co-simulation step with the given inputs; returns tau2's bits, or the
/// status of the first call that failed.
fn step(c: fmi2Component, t: f64, dt: f64, x: &[f64; Inputs::COUNT]) -> Result<u64, i32> {
    let inputs = common::input_vrs();
    let tau2 = common::vr("tau2");
    let mut y = 0.0;
    // SAFETY: a live instance and arrays of the stated lengths.
    unsafe {
        let s = fmi2SetReal(c, inputs.as_ptr(), inputs.len(), x.as_ptr());
        if s != 0 {
            return Err(s);
        }
        let s = fmi2DoStep(c, t, dt, 1);
        if s != 0 {
            return Err(s);
        }
        let s = fmi2GetReal(c, &tau2, 1, &mut y);
        if s != 0 {
            return Err(s);
        }
    }
    Ok(y.to_bits())
}

fn inputs_strategy() -> impl Strategy<Value = Vec<[f64; Inputs::COUNT]>> {
    prop::collection::vec(prop::array::uniform13(-2.0..2.0f64), 8..30).prop_map(|mut v| {
        for x in v.iter_mut() {
            x[8] = x[8].abs();
        }
        v
    })
}

proptest! {
    #![proptest_config(common::proptest_config(2_000))]

    /// A state saved before a failure restores a run that continues exactly
    /// as the uninterrupted one (also in the `differentiate` mode).
    #[test]
    fn a_saved_state_restores_after_a_failure(xs in inputs_strategy(), at in 1usize..7, failure in 0u8..3, source in 1i32..4) {
        let dt = 0.01;
        let start = |h: &Harness| common::initialize(h.c, &[(common::vr("derivative_source"), source)]);
        let reference = Harness::new(true);
        start(&reference);
        let expected: Vec<u64> = xs.iter().enumerate().map(|(k, x)| step(reference.c, k as f64 * dt, dt, x).unwrap()).collect();

        let h = Harness::new(true);
        start(&h);
        let mut got: Vec<u64> = xs[..at].iter().enumerate().map(|(k, x)| step(h.c, k as f64 * dt, dt, x).unwrap()).collect();
        let mut saved = null_mut();
        // SAFETY: live instance, state pointer owned here.
        unsafe {
            prop_assert_eq!(fmi2GetFMUstate(h.c, &mut saved), 0);
            let t = at as f64 * dt;
            match failure {
                0 => {
                    // a rejected value
                    let mut bad = xs[at];
                    bad[0] = f64::NAN;
                    prop_assert_eq!(step(h.c, t, dt, &bad), Err(3));
                }
                1 => {
                    // an overflow: the step is discarded
                    // (hip accelerations enter in every derivative-source mode)
                    let mut huge = xs[at];
                    huge[0] = 0.7;
                    huge[1] = 0.7;
                    huge[6] = 1e308;
                    huge[7] = 1e308;
                    prop_assert_eq!(step(h.c, t, dt, &huge), Err(2));
                }
                _ => {
                    // a step that runs ahead of the FMU's time
                    prop_assert_eq!(fmi2DoStep(h.c, t + 1.0, dt, 1), 3);
                    prop_assert_eq!(step(h.c, t, dt, &xs[at]).is_ok(), true);
                }
            }
            prop_assert_eq!(fmi2SetFMUstate(h.c, saved), 0);
            fmi2FreeFMUstate(h.c, &mut saved);
        }
        for (k, x) in xs.iter().enumerate().skip(at) {
            got.push(step(h.c, k as f64 * dt, dt, x).unwrap());
        }
        prop_assert_eq!(got, expected);
    }
}
