// The random FMI call sequences of the leg FMUs (TransfemoralLeg and
// TransfemoralFreeLeg), included by each crate's test (`include!`), which
// defines before it: `TABLE` and `guid` of its model, its C functions in
// scope, `STATES` and `INDICATORS` (the array sizes a master must pass)
// and `derivative_refused` (which directional derivatives must be an
// Error). The invariants are in the including files' docs.

fn vr(name: &str) -> u32 {
    TABLE.value_reference(TABLE.by_name(name).expect("a variable"))
}

fn instantiate(kind: fmi2Type) -> fmi2Component {
    let name = CString::new("random").unwrap();
    let guid = CString::new(guid()).unwrap();
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    // SAFETY: valid strings and callbacks; the FMU copies what it keeps.
    let c =
        unsafe { fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), null(), &callbacks, 0, 0) };
    assert!(!c.is_null(), "fmi2Instantiate refused");
    c
}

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

/// The arrays of the states-and-events functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Array {
    GetStates,
    Derivatives,
    Indicators,
    Nominals,
}

#[derive(Debug, Clone)]
enum Op {
    Setup(f64),
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    SetReal(Vec<u32>, Vec<f64>),
    GetReal(Vec<u32>),
    SetInteger(u32, i32),
    DoStep(f64, f64),
    SetTime(f64),
    EnterEventMode,
    EnterContinuousTimeMode,
    NewDiscreteStates,
    CompletedIntegratorStep,
    /// fmi2SetContinuousStates with these values (their count is nx), or
    /// a NULL array of size n.
    SetStates(Vec<f64>),
    SetStatesNull(usize),
    /// One of the array getters with an array of size n (NULL: `None`).
    Get(Array, Option<usize>),
    SaveState,
    RestoreState,
    SerializeRoundTrip,
    Derivative(Vec<u32>, Vec<u32>),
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
        1 => Just(0.0),
    ]
}

fn any_vr() -> impl Strategy<Value = u32> {
    let n = TABLE.variables.len() as u32;
    prop_oneof![8 => 0u32..n, 1 => Just(n), 1 => Just(u32::MAX)]
}

fn any_size() -> impl Strategy<Value = usize> {
    prop_oneof![6 => Just(STATES), 1 => Just(0usize), 1 => Just(1usize), 1 => Just(STATES + 1)]
}

fn any_array() -> impl Strategy<Value = Array> {
    prop_oneof![
        Just(Array::GetStates),
        Just(Array::Derivatives),
        Just(Array::Indicators),
        Just(Array::Nominals)
    ]
}

fn any_op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => any_f64().prop_map(Op::Setup),
        2 => Just(Op::EnterInit),
        2 => Just(Op::ExitInit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        1 => (0usize..5).prop_flat_map(|n| (
            prop::collection::vec(any_vr(), n),
            prop::collection::vec(any_f64(), n)
        ))
        .prop_map(|(v, x)| Op::SetReal(v, x)),
        1 => prop::collection::vec(any_vr(), 0..5).prop_map(Op::GetReal),
        1 => (any_vr(), -1i32..5).prop_map(|(v, x)| Op::SetInteger(v, x)),
        2 => (prop_oneof![Just(0.0), Just(f64::NAN)], prop_oneof![4 => 0.001..0.05f64, 1 => Just(0.0), 1 => Just(-0.01), 1 => Just(f64::NAN), 1 => Just(1e308), 1 => Just(1e9)])
            .prop_map(|(dt, h)| Op::DoStep(dt, h)),
        1 => any_f64().prop_map(Op::SetTime),
        1 => Just(Op::EnterEventMode),
        2 => Just(Op::EnterContinuousTimeMode),
        2 => Just(Op::NewDiscreteStates),
        2 => Just(Op::CompletedIntegratorStep),
        3 => any_size().prop_flat_map(|n| prop::collection::vec(any_f64(), n)).prop_map(Op::SetStates),
        1 => (0usize..3).prop_map(Op::SetStatesNull),
        4 => (any_array(), prop_oneof![6 => any_size().prop_map(Some), 1 => Just(None)])
            .prop_map(|(a, n)| Op::Get(a, n)),
        1 => Just(Op::SaveState),
        1 => Just(Op::RestoreState),
        1 => Just(Op::SerializeRoundTrip),
        1 => (prop::collection::vec(any_vr(), 0..3), prop::collection::vec(any_vr(), 0..3))
            .prop_map(|(u, k)| Op::Derivative(u, k)),
        1 => (any_vr(), 0i32..3, any_f64()).prop_map(|(v, o, x)| Op::InputDerivative(v, o, x)),
    ]
}

/// Is `op` allowed in `st` for the interface (FMI 2.0's state tables)?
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
        Op::SetReal(..) => matches!(st, Instantiated | Init | Event | Continuous | StepComplete),
        Op::SetInteger(..) => matches!(st, Instantiated | Init | Event | StepComplete),
        Op::GetReal(_) | Op::Derivative(..) => after_init,
        Op::DoStep(..) => cs && st == StepComplete,
        Op::InputDerivative(..) => cs && matches!(st, Instantiated | Init | StepComplete),
        Op::SetTime(_) | Op::EnterEventMode => !cs && matches!(st, Event | Continuous),
        Op::EnterContinuousTimeMode | Op::NewDiscreteStates => !cs && st == Event,
        Op::CompletedIntegratorStep | Op::SetStates(_) | Op::SetStatesNull(_) => {
            !cs && st == Continuous
        }
        // Section 3.2.3: the evaluations from initialization on, the
        // nominals also before it.
        Op::Get(Array::Nominals, _) => {
            !cs && matches!(st, Instantiated | Init | Event | Continuous | Terminated)
        }
        Op::Get(..) => !cs && matches!(st, Init | Event | Continuous | Terminated),
    }
}

/// Whether a legal call's arguments are wrong in a way that must be an
/// Error: an array of the wrong size, a NULL array, a state that is not
/// finite, a directional derivative the model refuses
/// (`derivative_refused`).
fn refused_arguments(op: &Op) -> bool {
    match op {
        Op::SetStates(x) => x.len() != STATES || !x.iter().all(|v| v.is_finite()),
        Op::SetStatesNull(_) => true,
        Op::Get(array, n) => {
            let size = if *array == Array::Indicators {
                INDICATORS
            } else {
                STATES
            };
            *n != Some(size)
        }
        Op::Derivative(u, k) => derivative_refused(u, k),
        _ => false,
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
        Harness {
            c: instantiate(cs as fmi2Type),
            cs,
            st: St::Instantiated,
            time: 0.0,
            saved: None,
        }
    }

    /// One of the array getters; its values must be finite when it says OK.
    unsafe fn get(&self, array: Array, n: Option<usize>) -> Result<fmi2Status, TestCaseError> {
        let mut out = vec![0.0; n.unwrap_or(0)];
        let p = if n.is_some() {
            out.as_mut_ptr()
        } else {
            null_mut()
        };
        let len = n.unwrap_or(STATES);
        let c = self.c;
        // SAFETY: `p` is NULL or valid for `len` values.
        let status = unsafe {
            match array {
                Array::GetStates => fmi2GetContinuousStates(c, p, len),
                Array::Derivatives => fmi2GetDerivatives(c, p, len),
                Array::Indicators => fmi2GetEventIndicators(c, p, len),
                Array::Nominals => fmi2GetNominalsOfContinuousStates(c, p, len),
            }
        };
        if status == 0 {
            prop_assert!(
                out.iter().all(|v| v.is_finite()),
                "{array:?} OK with {out:?}"
            );
        }
        Ok(status)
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
                Op::GetReal(v) => {
                    let mut out = vec![0.0; v.len()];
                    let s = fmi2GetReal(c, v.as_ptr(), v.len(), out.as_mut_ptr());
                    if s == 0 {
                        prop_assert!(out.iter().all(|x| x.is_finite()), "OK with {out:?}");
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
                Op::CompletedIntegratorStep => {
                    let (mut enter, mut terminate) = (0, 0);
                    fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut terminate)
                }
                Op::SetStates(x) => fmi2SetContinuousStates(c, x.as_ptr(), x.len()),
                Op::SetStatesNull(n) => fmi2SetContinuousStates(c, null(), *n),
                Op::Get(array, n) => self.get(*array, *n)?,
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
                    self.state_round_trips_exactly()?;
                    0
                }
                Op::Derivative(u, k) => {
                    let seeds = vec![1.0; k.len()];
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
        // A warning only from a directional derivative that is not finite
        // (written, with the warning: FMI 2.0.4 §2.1.3 allows it no Discard).
        prop_assert!(
            matches!(status, 0 | 2 | 3) || (status == 1 && matches!(op, Op::Derivative(..))),
            "{op:?} in {:?} returned {status}",
            self.st
        );
        if status == 1 {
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
        if refused_arguments(op) {
            prop_assert_eq!(status, 3, "{:?} in {:?} was not refused", op, self.st);
            return Ok(());
        }
        if status == 2 {
            // A step that cannot be taken, or a derivative that is not finite.
            prop_assert!(
                matches!(op, Op::DoStep(..) | Op::Get(Array::Derivatives, _)),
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

    fn state_round_trips_exactly(&self) -> Result<(), TestCaseError> {
        let fresh = instantiate(self.cs as fmi2Type);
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
    #![proptest_config(proptest_config(20_000))]

    #[test]
    fn random_call_sequences_keep_the_invariants(cs in any::<bool>(), ops in prop::collection::vec(any_op(), 1..24)) {
        let mut h = Harness::new(cs);
        for op in &ops {
            h.apply(op)?;
        }
    }
}
