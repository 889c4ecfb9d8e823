//! The FMI 2.0 state machines of Model Exchange and Co-Simulation: the
//! states, and one table that declares every function once (its C name, its
//! interface, the states in which the standard allows it).

use std::fmt;

/// fmi2Type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceType {
    ModelExchange = 0,
    CoSimulation = 1,
}

impl InterfaceType {
    pub fn name(self) -> &'static str {
        match self {
            InterfaceType::ModelExchange => "Model Exchange",
            InterfaceType::CoSimulation => "Co-Simulation",
        }
    }
}

/// The states of the FMI 2.0 state machines (Model Exchange and Co-Simulation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    EventMode = 1 << 2,
    ContinuousTimeMode = 1 << 3,
    StepComplete = 1 << 4,
    StepFailed = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
}

impl ModelState {
    const ALL: [ModelState; 9] = [
        ModelState::Instantiated,
        ModelState::InitializationMode,
        ModelState::EventMode,
        ModelState::ContinuousTimeMode,
        ModelState::StepComplete,
        ModelState::StepFailed,
        ModelState::Terminated,
        ModelState::Error,
        ModelState::Fatal,
    ];

    pub fn from_bits(bits: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u32 == bits)
    }

    /// Whether an instance of `interface` can be in this state (the states
    /// of its state machine).
    pub fn belongs_to(self, interface: InterfaceType) -> bool {
        use ModelState::*;
        match self {
            Instantiated | InitializationMode | Terminated | Error | Fatal => true,
            EventMode | ContinuousTimeMode => interface == InterfaceType::ModelExchange,
            StepComplete | StepFailed => interface == InterfaceType::CoSimulation,
        }
    }

    /// Before fmi2ExitInitializationMode: parameters can still be set.
    pub fn before_initialized(self) -> bool {
        matches!(
            self,
            ModelState::Instantiated | ModelState::InitializationMode
        )
    }
}

impl fmt::Display for ModelState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// Where the instance is in its life, in words every FMI version shares:
/// the layer maps its state machine's states onto these, so that a model
/// never names a state of one version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated, before initialization.
    Instantiated,
    /// Initialization Mode: parameters and inputs may be set, outputs read.
    Initialization,
    /// After initialization: steps (Co-Simulation), event and
    /// continuous-time modes (Model Exchange).
    Running,
    /// Terminated, or failed.
    Terminated,
}

impl Phase {
    /// The phase of a state of the FMI 2.0 state machines.
    #[inline]
    pub const fn of(state: ModelState) -> Phase {
        match state {
            ModelState::Instantiated => Phase::Instantiated,
            ModelState::InitializationMode => Phase::Initialization,
            ModelState::EventMode
            | ModelState::ContinuousTimeMode
            | ModelState::StepComplete
            | ModelState::StepFailed => Phase::Running,
            ModelState::Terminated | ModelState::Error | ModelState::Fatal => Phase::Terminated,
        }
    }

    /// Before the end of initialization: parameters can still be set.
    #[inline]
    pub const fn parameters_settable(self) -> bool {
        matches!(self, Phase::Instantiated | Phase::Initialization)
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Phase::Instantiated => "instantiated",
            Phase::Initialization => "in initialization",
            Phase::Running => "initialized",
            Phase::Terminated => "terminated",
        })
    }
}

/// A set of states, one bit each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateSet(u32);

impl StateSet {
    pub const NONE: StateSet = StateSet(0);

    pub const fn of(states: &[ModelState]) -> StateSet {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u32;
            i += 1;
        }
        StateSet(bits)
    }

    pub const fn with(self, other: StateSet) -> StateSet {
        StateSet(self.0 | other.0)
    }

    #[inline]
    pub const fn contains(self, state: ModelState) -> bool {
        self.0 & state as u32 != 0
    }
}

/// What the standard says of one function.
#[derive(Debug, Clone, Copy)]
pub struct FunctionFacts {
    pub function: Function,
    /// The C name.
    pub name: &'static str,
    /// The interface it belongs to (None: both).
    pub interface: Option<InterfaceType>,
    /// The states in which it may be called.
    pub allowed: StateSet,
}

use InterfaceType::{CoSimulation as CS, ModelExchange as ME};
use ModelState::*;

const ANY_LIVE: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
const AFTER_INSTANTIATED: StateSet = StateSet::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
const STEPPING_OR_FAILED: StateSet =
    StateSet::of(&[EventMode, ContinuousTimeMode, StepComplete, StepFailed]);
const SET_REAL: StateSet = StateSet::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
]);
const SET_DISCRETE: StateSet =
    StateSet::of(&[Instantiated, InitializationMode, EventMode, StepComplete]);
const ME_EVALUATION: StateSet = StateSet::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const CS_RESULTS: StateSet = StateSet::of(&[StepComplete, StepFailed, Terminated]);
const ONLY_INSTANTIATED: StateSet = StateSet::of(&[Instantiated]);
const EVENT_OR_CONTINUOUS: StateSet = StateSet::of(&[EventMode, ContinuousTimeMode]);
const EVENT: StateSet = StateSet::of(&[EventMode]);
const CONTINUOUS: StateSet = StateSet::of(&[ContinuousTimeMode]);

/// One line per function: the variant of [`Function`], its C name, its
/// interface and the states in which the standard allows it, emitted
/// together as the enum and the [`FUNCTIONS`] table in the same order.
macro_rules! functions {
    ($($variant:ident $name:literal $interface:expr, $allowed:expr;)*) => {
        /// The FMI 2.0 functions that take an instance, in the order of [`FUNCTIONS`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Function {
            $($variant,)*
        }

        /// Every function, once: the FMI 2.0 state tables of Model Exchange
        /// and Co-Simulation, merged (a state belongs to one interface
        /// only). `FreeInstance` is also accepted in `Fatal`, so that an
        /// importer can always release the memory; `CancelStep` in no state,
        /// since steps are never asynchronous here.
        pub const FUNCTIONS: [FunctionFacts; [$(stringify!($variant)),*].len()] = [
            $(FunctionFacts {
                function: Function::$variant,
                name: $name,
                interface: $interface,
                allowed: $allowed,
            },)*
        ];
    };
}

functions! {
    SetDebugLogging "fmi2SetDebugLogging" None, ANY_LIVE;
    FreeInstance "fmi2FreeInstance" None, ANY_LIVE.with(StateSet::of(&[Fatal]));
    SetupExperiment "fmi2SetupExperiment" None, ONLY_INSTANTIATED;
    EnterInitializationMode "fmi2EnterInitializationMode" None, ONLY_INSTANTIATED;
    ExitInitializationMode "fmi2ExitInitializationMode" None, StateSet::of(&[InitializationMode]);
    Terminate "fmi2Terminate" None, STEPPING_OR_FAILED;
    Reset "fmi2Reset" None, ANY_LIVE;
    GetReal "fmi2GetReal" None, AFTER_INSTANTIATED;
    GetInteger "fmi2GetInteger" None, AFTER_INSTANTIATED;
    GetBoolean "fmi2GetBoolean" None, AFTER_INSTANTIATED;
    GetString "fmi2GetString" None, AFTER_INSTANTIATED;
    SetReal "fmi2SetReal" None, SET_REAL;
    SetInteger "fmi2SetInteger" None, SET_DISCRETE;
    SetBoolean "fmi2SetBoolean" None, SET_DISCRETE;
    SetString "fmi2SetString" None, SET_DISCRETE;
    GetFMUstate "fmi2GetFMUstate" None, ANY_LIVE;
    SetFMUstate "fmi2SetFMUstate" None, ANY_LIVE;
    FreeFMUstate "fmi2FreeFMUstate" None, ANY_LIVE;
    SerializedFMUstateSize "fmi2SerializedFMUstateSize" None, ANY_LIVE;
    SerializeFMUstate "fmi2SerializeFMUstate" None, ANY_LIVE;
    DeSerializeFMUstate "fmi2DeSerializeFMUstate" None, ANY_LIVE;
    GetDirectionalDerivative "fmi2GetDirectionalDerivative" None, AFTER_INSTANTIATED;
    EnterEventMode "fmi2EnterEventMode" Some(ME), EVENT_OR_CONTINUOUS;
    NewDiscreteStates "fmi2NewDiscreteStates" Some(ME), EVENT;
    EnterContinuousTimeMode "fmi2EnterContinuousTimeMode" Some(ME), EVENT;
    CompletedIntegratorStep "fmi2CompletedIntegratorStep" Some(ME), CONTINUOUS;
    SetTime "fmi2SetTime" Some(ME), EVENT_OR_CONTINUOUS;
    SetContinuousStates "fmi2SetContinuousStates" Some(ME), CONTINUOUS;
    GetEventIndicators "fmi2GetEventIndicators" Some(ME), ME_EVALUATION;
    GetContinuousStates "fmi2GetContinuousStates" Some(ME), ME_EVALUATION;
    GetDerivatives "fmi2GetDerivatives" Some(ME), ME_EVALUATION;
    GetNominalsOfContinuousStates "fmi2GetNominalsOfContinuousStates" Some(ME), ME_EVALUATION.with(ONLY_INSTANTIATED);
    SetRealInputDerivatives "fmi2SetRealInputDerivatives" Some(CS), StateSet::of(&[Instantiated, InitializationMode, StepComplete]);
    GetRealOutputDerivatives "fmi2GetRealOutputDerivatives" Some(CS), StateSet::of(&[StepComplete, StepFailed, Terminated, Error]);
    DoStep "fmi2DoStep" Some(CS), StateSet::of(&[StepComplete]);
    CancelStep "fmi2CancelStep" Some(CS), StateSet::NONE;
    GetStatus "fmi2GetStatus" Some(CS), CS_RESULTS;
    GetRealStatus "fmi2GetRealStatus" Some(CS), CS_RESULTS;
    GetIntegerStatus "fmi2GetIntegerStatus" Some(CS), CS_RESULTS;
    GetBooleanStatus "fmi2GetBooleanStatus" Some(CS), CS_RESULTS;
    GetStringStatus "fmi2GetStringStatus" Some(CS), CS_RESULTS;
}

impl Function {
    /// The standard's facts of this function.
    #[inline]
    pub const fn facts(self) -> &'static FunctionFacts {
        &FUNCTIONS[self as usize]
    }

    /// The C name.
    #[inline]
    pub const fn name(self) -> &'static str {
        self.facts().name
    }

    /// The interface it belongs to (None: both).
    #[inline]
    pub const fn interface(self) -> Option<InterfaceType> {
        self.facts().interface
    }

    /// The states in which the standard allows the call.
    #[inline]
    pub const fn allowed_states(self) -> StateSet {
        self.facts().allowed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_the_order_of_the_enum() {
        for (i, facts) in FUNCTIONS.iter().enumerate() {
            assert_eq!(facts.function as usize, i, "{}", facts.name);
            assert_eq!(
                format!("fmi2{:?}", facts.function),
                facts.name,
                "the C name is fmi2 and the variant's name"
            );
        }
    }

    #[test]
    fn interface_functions_are_allowed_only_in_states_of_their_interface() {
        for facts in &FUNCTIONS {
            if let Some(interface) = facts.interface {
                for state in ModelState::ALL {
                    if facts.allowed.contains(state) {
                        assert!(state.belongs_to(interface), "{} in {state}", facts.name);
                    }
                }
            }
        }
    }
}
