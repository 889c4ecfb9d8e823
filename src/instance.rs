//! The FMU instance in safe Rust: the FMI 2.0 state machine, variable access
//! through the table of [`crate::variables`], Co-Simulation stepping, Model
//! Exchange, directional derivatives and FMU states. The C ABI in
//! [`crate::fmi`] only converts pointers and calls into this module.
//!
//! Status policy: a rejected call (illegal call sequence, bad argument, bad
//! value) returns `Error` and leaves the instance exactly as it was; a
//! result outside the model's domain (a non-finite torque from huge inputs)
//! returns `Discard`; only an internal fault (a caught panic) is `Fatal`.

use crate::model::input_index::{ALPHA1, ALPHA2, OMEGA1, OMEGA2, THETA1, THETA2};
use crate::model::{Inputs, Outputs, Params};
use crate::variables::{
    self, Causality, DERIVATIVE_SOURCE, DerivativeSource, ENUMERATIONS, FRICTION_MODEL, Kind,
    PARAMETER_NAMES, REAL_ACCESS, REAL_SETTERS, RealAccess, SETTABLE_REALS, Storage, VARIABLES,
    Variability, Variable,
};
use std::fmt;

/// fmi2Status values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// fmi2Type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceType {
    ModelExchange = 0,
    CoSimulation = 1,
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

    fn from_bits(bits: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u32 == bits)
    }
}

impl fmt::Display for ModelState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The FMI 2.0 functions that take an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetEventIndicators,
    GetContinuousStates,
    GetDerivatives,
    GetNominalsOfContinuousStates,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    /// The C name.
    #[inline]
    pub fn name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFMUstate => "fmi2GetFMUstate",
            SetFMUstate => "fmi2SetFMUstate",
            FreeFMUstate => "fmi2FreeFMUstate",
            SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            SerializeFMUstate => "fmi2SerializeFMUstate",
            DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            EnterEventMode => "fmi2EnterEventMode",
            NewDiscreteStates => "fmi2NewDiscreteStates",
            EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            SetTime => "fmi2SetTime",
            SetContinuousStates => "fmi2SetContinuousStates",
            GetEventIndicators => "fmi2GetEventIndicators",
            GetContinuousStates => "fmi2GetContinuousStates",
            GetDerivatives => "fmi2GetDerivatives",
            GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The interface a function belongs to (None: both).
    #[inline]
    pub fn interface(self) -> Option<InterfaceType> {
        use Function::*;
        match self {
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetEventIndicators
            | GetContinuousStates
            | GetDerivatives
            | GetNominalsOfContinuousStates => Some(InterfaceType::ModelExchange),
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => Some(InterfaceType::CoSimulation),
            _ => None,
        }
    }

    /// The states in which the FMI 2.0 standard allows the call (its state
    /// tables for Model Exchange and Co-Simulation, merged: a state belongs to
    /// one interface only). `FreeInstance` is also accepted in `Fatal`, so
    /// that an importer can always release the memory.
    #[inline]
    pub fn allowed_states(self) -> u32 {
        use Function::*;
        use ModelState as S;
        let any_live = S::Instantiated as u32
            | S::InitializationMode as u32
            | S::EventMode as u32
            | S::ContinuousTimeMode as u32
            | S::StepComplete as u32
            | S::StepFailed as u32
            | S::Terminated as u32
            | S::Error as u32;
        let after_init = S::InitializationMode as u32
            | S::EventMode as u32
            | S::ContinuousTimeMode as u32
            | S::StepComplete as u32
            | S::StepFailed as u32
            | S::Terminated as u32
            | S::Error as u32;
        match self {
            SetDebugLogging | Reset => any_live,
            FreeInstance => any_live | S::Fatal as u32,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => any_live,
            SetupExperiment | EnterInitializationMode => S::Instantiated as u32,
            ExitInitializationMode => S::InitializationMode as u32,
            Terminate => {
                S::EventMode as u32
                    | S::ContinuousTimeMode as u32
                    | S::StepComplete as u32
                    | S::StepFailed as u32
            }
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => after_init,
            SetReal => {
                S::Instantiated as u32
                    | S::InitializationMode as u32
                    | S::EventMode as u32
                    | S::ContinuousTimeMode as u32
                    | S::StepComplete as u32
            }
            SetInteger | SetBoolean | SetString => {
                S::Instantiated as u32
                    | S::InitializationMode as u32
                    | S::EventMode as u32
                    | S::StepComplete as u32
            }
            EnterEventMode | SetTime => S::EventMode as u32 | S::ContinuousTimeMode as u32,
            NewDiscreteStates | EnterContinuousTimeMode => S::EventMode as u32,
            CompletedIntegratorStep | SetContinuousStates => S::ContinuousTimeMode as u32,
            GetEventIndicators | GetContinuousStates => {
                S::InitializationMode as u32
                    | S::EventMode as u32
                    | S::ContinuousTimeMode as u32
                    | S::Terminated as u32
                    | S::Error as u32
            }
            GetDerivatives => {
                S::EventMode as u32
                    | S::ContinuousTimeMode as u32
                    | S::Terminated as u32
                    | S::Error as u32
            }
            GetNominalsOfContinuousStates => {
                S::Instantiated as u32
                    | S::EventMode as u32
                    | S::ContinuousTimeMode as u32
                    | S::Terminated as u32
                    | S::Error as u32
            }
            SetRealInputDerivatives => {
                S::Instantiated as u32 | S::InitializationMode as u32 | S::StepComplete as u32
            }
            GetRealOutputDerivatives => {
                S::StepComplete as u32
                    | S::StepFailed as u32
                    | S::Terminated as u32
                    | S::Error as u32
            }
            DoStep => S::StepComplete as u32,
            // Steps are never asynchronous here: there is no step in progress to cancel.
            CancelStep => 0,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                S::StepComplete as u32 | S::StepFailed as u32 | S::Terminated as u32
            }
        }
    }
}

/// The log categories this FMU emits (standard FMI 2.0 names).
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusWarning", "Calls that return fmi2Warning"),
    (
        "logStatusDiscard",
        "Calls that return fmi2Discard (a result outside the model's domain)",
    ),
    (
        "logStatusError",
        "Calls that return fmi2Error (illegal call sequence, bad argument or value)",
    ),
    (
        "logStatusFatal",
        "Calls that return fmi2Fatal (an internal fault)",
    ),
    ("logAll", "Every FMI call, with its arguments"),
];
const LOG_ALL: usize = 4;

fn category_of(status: Status) -> usize {
    match status {
        Status::Warning => 0,
        Status::Discard => 1,
        Status::Error => 2,
        Status::Fatal => 3,
        _ => LOG_ALL,
    }
}

/// A failed call: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Error,
            message: message.into(),
        }
    }
    pub fn discard(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Discard,
            message: message.into(),
        }
    }
}

/// The result of a call: `Ok(Status::Ok | Status::Warning)` or a failure.
pub type CallResult<T = Status> = Result<T, Failure>;

/// The receiver of log messages: (status, category, message).
pub type Logger = Box<dyn FnMut(Status, &str, &str) + Send>;

/// θ samples of past communication points for the `differentiate` mode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct History {
    /// Number of valid samples (0, 1 or 2), the newest last.
    pub len: usize,
    pub time: [f64; 2],
    pub theta: [[f64; 2]; 2],
}

impl History {
    fn push(&mut self, time: f64, theta: [f64; 2]) {
        if self.len == 2 {
            self.time[0] = self.time[1];
            self.theta[0] = self.theta[1];
            self.len = 1;
        }
        self.time[self.len] = time;
        self.theta[self.len] = theta;
        self.len += 1;
    }

    /// Weights (w_current, w_previous, w_before) of the backward-difference
    /// first and second derivatives at `now`, exact for quadratics on any grid.
    fn weights(&self, now: f64) -> ([f64; 3], [f64; 3]) {
        match self.len {
            0 => ([0.0; 3], [0.0; 3]),
            1 => {
                let h = now - self.time[0];
                ([1.0 / h, -1.0 / h, 0.0], [0.0; 3])
            }
            _ => {
                let h1 = self.time[1] - self.time[0];
                let h2 = now - self.time[1];
                let s = h1 + h2;
                (
                    [(2.0 * h2 + h1) / (h2 * s), -s / (h1 * h2), h2 / (h1 * s)],
                    [2.0 / (h2 * s), -2.0 / (h1 * h2), 2.0 / (h1 * s)],
                )
            }
        }
    }
}

/// Everything an FMU state holds: the complete, copyable state of an instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Core {
    pub state: ModelState,
    pub time: f64,
    pub stop_time: Option<f64>,
    pub inputs: [f64; Inputs::COUNT],
    /// First and second time derivatives of each input (Co-Simulation);
    /// written only through [`Core::set_input_derivatives`].
    input_derivatives: [[f64; 2]; Inputs::COUNT],
    /// Whether any input derivative is nonzero (inputs move over a step):
    /// kept by [`Core::set_input_derivatives`] so that the step need not
    /// look, and not serialized.
    inputs_move: bool,
    pub parameters: [f64; 10],
    pub enumerations: [i32; 2],
    pub history: History,
    /// Status of the last fmi2DoStep.
    pub last_step: Status,
}

impl Core {
    /// Stores the input derivatives and what follows from them.
    fn set_input_derivatives(&mut self, derivatives: [[f64; 2]; Inputs::COUNT]) {
        self.input_derivatives = derivatives;
        self.inputs_move = derivatives.as_flattened().iter().any(|&d| d != 0.0);
    }

    /// The model parameters stored in this core.
    fn params(&self) -> Params {
        let friction = variables::friction_model_from_item(self.enumerations[FRICTION_MODEL])
            .expect("stored enumeration values are validated");
        variables::params_from_values(&self.parameters, friction)
    }

    fn start() -> Self {
        let mut inputs = [0.0; Inputs::COUNT];
        let mut parameters = [0.0; 10];
        let mut enumerations = [1; 2];
        for v in &VARIABLES {
            match (v.storage, v.kind) {
                (Storage::Input(i), Kind::Real(r)) => inputs[i] = r.start.unwrap_or(0.0),
                (Storage::Parameter(i), Kind::Real(r)) => parameters[i] = r.start.unwrap_or(0.0),
                (Storage::Enumeration(i), Kind::Enumeration { start, .. }) => {
                    enumerations[i] = start
                }
                _ => {}
            }
        }
        Core {
            state: ModelState::Instantiated,
            time: 0.0,
            stop_time: None,
            inputs,
            input_derivatives: [[0.0; 2]; Inputs::COUNT],
            inputs_move: false,
            parameters,
            enumerations,
            history: History::default(),
            last_step: Status::Ok,
        }
    }
}

/// An FMU state saved by fmi2GetFMUstate.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedState {
    pub core: Core,
}

/// Magic bytes and version of the serialized FMU state format.
const STATE_MAGIC: &[u8; 8] = b"TFKNEEST";
const STATE_FORMAT_VERSION: u32 = 1;

/// One FMU instance.
pub struct Instance {
    pub name: String,
    pub interface: InterfaceType,
    logger: Logger,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
    pub core: Core,
    /// Parameters validated at the end of initialization.
    params: Params,
    /// Outputs of the current inputs, when computed.
    outputs: Option<[f64; Outputs::COUNT]>,
}

/// Formats a value reference list item for messages.
fn describe(vr: u32) -> String {
    match variables::by_value_reference(vr) {
        Some(v) => format!("{} (value reference {vr})", v.name),
        None => format!("value reference {vr}"),
    }
}

impl Instance {
    /// Creates an instance after the GUID has been checked by the caller.
    pub fn new(name: &str, interface: InterfaceType, logging_on: bool, logger: Logger) -> Self {
        let mut instance = Instance {
            name: name.to_owned(),
            interface,
            logger,
            logging_on,
            categories: [true; LOG_CATEGORIES.len()],
            core: Core::start(),
            params: Params::default(),
            outputs: None,
        };
        instance.categories[LOG_ALL] = logging_on;
        instance
    }

    /// Sends a message to the importer's logger if its category is enabled.
    pub fn log(&mut self, status: Status, message: &str) {
        let category = category_of(status);
        if self.categories[category] {
            (self.logger)(status, LOG_CATEGORIES[category].0, message);
        }
    }

    /// True when `logAll` messages are wanted (so that callers format them only then).
    pub fn tracing(&self) -> bool {
        self.logging_on && self.categories[LOG_ALL]
    }

    /// Logs a call trace (category logAll).
    pub fn trace(&mut self, message: &str) {
        if self.tracing() {
            (self.logger)(Status::Ok, LOG_CATEGORIES[LOG_ALL].0, message);
        }
    }

    /// True when the state machine and the interface allow `f` now: for a
    /// constant `f` one mask test and one compare (the step path's check).
    #[inline]
    pub fn may_call(&self, f: Function) -> bool {
        f.allowed_states() & self.core.state as u32 != 0
            && f.interface().is_none_or(|i| i == self.interface)
    }

    /// Why `f` is refused now (for a call that [`Instance::may_call`] refuses).
    #[cold]
    pub fn refusal(&self, f: Function) -> Failure {
        match f.interface() {
            Some(interface) if interface != self.interface => Failure::error(format!(
                "{}: illegal call sequence: {} is a {} function, and this instance was instantiated for {}",
                f.name(),
                f.name(),
                interface_name(interface),
                interface_name(self.interface)
            )),
            _ => Failure::error(format!(
                "{}: illegal call sequence: not allowed in state {}",
                f.name(),
                self.core.state
            )),
        }
    }

    /// Marks the instance unusable after an internal fault.
    pub fn set_fatal(&mut self) {
        self.core.state = ModelState::Fatal;
    }

    // ---- common functions ----

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(i) => indices.push(i),
                None => {
                    return Err(Failure::error(format!(
                        "fmi2SetDebugLogging: unknown log category {name:?}; the categories are {}",
                        LOG_CATEGORIES.map(|c| c.0).join(", ")
                    )));
                }
            }
        }
        self.logging_on = on;
        if indices.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
        } else {
            for i in indices {
                self.categories[i] = on;
            }
        }
        Ok(Status::Ok)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> CallResult {
        if !start.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetupExperiment: startTime = {start} must be finite"
            )));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Failure::error(format!(
                    "fmi2SetupExperiment: stopTime = {stop} must be finite and >= startTime = {start}"
                )));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(Failure::error(format!(
                    "fmi2SetupExperiment: tolerance = {t} must be finite and > 0"
                )));
            }
        }
        self.core.time = start;
        self.core.stop_time = stop;
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.core.state = ModelState::InitializationMode;
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        let params = self.core.params();
        params.validate().map_err(|e| {
            Failure::error(format!("fmi2ExitInitializationMode: {e}; still in initialization mode, set a valid value and call again"))
        })?;
        if self.interface == InterfaceType::ModelExchange
            && self.derivative_source() != DerivativeSource::Inputs
        {
            let item = ENUMERATIONS[DERIVATIVE_SOURCE].items
                [self.core.enumerations[DERIVATIVE_SOURCE] as usize - 1]
                .0;
            return Err(Failure::error(format!(
                "fmi2ExitInitializationMode: derivative_source = {item} is available in Co-Simulation only; in Model Exchange set derivative_source = inputs and provide omega1, omega2, alpha1, alpha2"
            )));
        }
        self.params = params;
        self.outputs = None;
        self.core.state = match self.interface {
            InterfaceType::ModelExchange => ModelState::EventMode,
            InterfaceType::CoSimulation => ModelState::StepComplete,
        };
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.core.state = ModelState::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> CallResult {
        self.core = Core::start();
        self.params = Params::default();
        self.outputs = None;
        Ok(Status::Ok)
    }

    fn derivative_source(&self) -> DerivativeSource {
        DerivativeSource::from_item(self.core.enumerations[DERIVATIVE_SOURCE])
            .expect("stored enumeration values are validated")
    }

    // ---- variables ----

    fn variable(&self, f: Function, vr: u32) -> CallResult<&'static Variable> {
        variables::by_value_reference(vr).ok_or_else(|| unknown(f, vr))
    }

    /// The model inputs with ω and α taken from the configured source.
    fn effective_inputs(&self) -> Inputs {
        self.effective_inputs_of(
            self.derivative_source(),
            &self.core.inputs,
            &self.core.input_derivatives,
            &self.core.history,
            self.core.time,
        )
    }

    fn effective_inputs_of(
        &self,
        source: DerivativeSource,
        inputs: &[f64; Inputs::COUNT],
        derivatives: &[[f64; 2]; Inputs::COUNT],
        history: &History,
        now: f64,
    ) -> Inputs {
        let mut x = *inputs;
        match source {
            DerivativeSource::Inputs => {}
            DerivativeSource::InputDerivatives => {
                for (theta, omega, alpha) in [(THETA1, OMEGA1, ALPHA1), (THETA2, OMEGA2, ALPHA2)] {
                    x[omega] = derivatives[theta][0];
                    x[alpha] = derivatives[theta][1];
                }
            }
            DerivativeSource::Differentiate => {
                let (w1, w2) = history.weights(now);
                let h = history;
                for (k, (theta, omega, alpha)) in
                    [(THETA1, OMEGA1, ALPHA1), (THETA2, OMEGA2, ALPHA2)]
                        .into_iter()
                        .enumerate()
                {
                    let previous = if h.len >= 1 {
                        h.theta[h.len - 1][k]
                    } else {
                        0.0
                    };
                    let before = if h.len >= 2 { h.theta[0][k] } else { 0.0 };
                    let now = x[theta];
                    x[omega] = w1[0] * now + w1[1] * previous + w1[2] * before;
                    x[alpha] = w2[0] * now + w2[1] * previous + w2[2] * before;
                }
            }
        }
        Inputs::from_array(x)
    }

    /// Computes and caches the outputs of the current inputs (in
    /// initialization mode with the parameters as set so far); a non-finite
    /// result is a Discard.
    #[inline(never)]
    fn compute_outputs(&mut self, f: Function) -> CallResult<[f64; Outputs::COUNT]> {
        if self.core.state == ModelState::InitializationMode {
            self.refresh_params_for_initialization(f)?;
        }
        let x = self.effective_inputs();
        let out = self.params.evaluate_unchecked(&x).to_array();
        if !all_finite(&out) {
            return Err(Failure::discard(self.non_finite_message(f, &x)));
        }
        self.outputs = Some(out);
        Ok(out)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> CallResult {
        let f = Function::GetReal;
        // One pass. On an error the importer's array may be partly written
        // (the standard leaves it undefined); the instance never changes.
        for (value, &vr) in values.iter_mut().zip(vrs) {
            let Some(a) = REAL_ACCESS.get(vr as usize) else {
                return Err(unknown(f, vr));
            };
            let i = a.index as usize;
            *value = match a.target {
                RealAccess::INPUT => self.core.inputs[i],
                RealAccess::PARAMETER => self.core.parameters[i],
                RealAccess::OUTPUT => match &self.outputs {
                    Some(outputs) => outputs[i],
                    None => self.compute_outputs(f)?[i],
                },
                _ => return Err(wrong_type(f, &VARIABLES[vr as usize], "fmi2GetInteger")),
            };
        }
        Ok(Status::Ok)
    }

    /// In initialization mode, outputs use the parameters as set so far.
    fn refresh_params_for_initialization(&mut self, f: Function) -> CallResult<()> {
        let params = self.core.params();
        params
            .validate()
            .map_err(|e| Failure::error(format!("{}: cannot compute outputs: {e}", f.name())))?;
        if params != self.params {
            self.params = params;
            self.outputs = None;
        }
        Ok(())
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> CallResult {
        let f = Function::GetInteger;
        for &vr in vrs {
            let v = self.variable(f, vr)?;
            if !matches!(v.storage, Storage::Enumeration(_)) {
                return Err(wrong_type(f, v, "fmi2GetReal"));
            }
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            if let Storage::Enumeration(i) = VARIABLES[vr as usize].storage {
                *value = self.core.enumerations[i];
            }
        }
        Ok(Status::Ok)
    }

    /// fmi2GetBoolean and fmi2GetString: this FMU has no such variables.
    pub fn get_none(&mut self, f: Function, vrs: &[u32]) -> CallResult {
        self.no_variables_of_type(f, vrs)
    }

    fn no_variables_of_type(&self, f: Function, vrs: &[u32]) -> CallResult {
        match vrs.first() {
            None => Ok(Status::Ok),
            Some(&vr) => {
                let v = self.variable(f, vr)?;
                let right = if v.real().is_some() {
                    "fmi2GetReal/fmi2SetReal"
                } else {
                    "fmi2GetInteger/fmi2SetInteger"
                };
                Err(wrong_type(f, v, right))
            }
        }
    }

    /// Why a variable cannot be set now, if it cannot.
    fn settable(&self, f: Function, v: &Variable) -> CallResult<()> {
        let state = self.core.state;
        match v.causality {
            Causality::Output => Err(Failure::error(format!(
                "{}: {} is an output: it is computed by the FMU and cannot be set",
                f.name(),
                v.name
            ))),
            Causality::Parameter => {
                debug_assert_eq!(v.variability, Variability::Fixed);
                if matches!(
                    state,
                    ModelState::Instantiated | ModelState::InitializationMode
                ) {
                    Ok(())
                } else {
                    Err(Failure::error(format!(
                        "{}: {} is a fixed parameter: it can be set only before fmi2ExitInitializationMode (state is {state})",
                        f.name(),
                        v.name
                    )))
                }
            }
            Causality::Input => Ok(()),
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        let phase = if matches!(
            self.core.state,
            ModelState::Instantiated | ModelState::InitializationMode
        ) {
            variables::BEFORE_INITIALIZED
        } else {
            variables::INITIALIZED
        };
        let setters = &REAL_SETTERS[phase];
        if let (Ok(vrs), Ok(values)) = (
            <&[u32; Inputs::COUNT]>::try_from(vrs),
            <&[f64; Inputs::COUNT]>::try_from(values),
        ) {
            // The usual call, all inputs in their order: fixed-size compares
            // without branches, then one copy.
            let block = &variables::INPUT_BLOCK;
            let accepted = (block.min.iter().zip(&block.max).zip(values))
                .fold(true, |ok, ((min, max), value)| {
                    ok & (min <= value) & (value <= max)
                });
            if accepted && *vrs == block.value_references {
                self.core.inputs = *values;
                self.outputs = None;
                return Ok(Status::Ok);
            }
            // Another set of variables, or a rejected value: the general path.
        }
        // One pass into a copy, committed when every value is accepted: a
        // rejected call changes nothing. The error path builds the message.
        let mut staged = [0.0; SETTABLE_REALS];
        let (inputs, parameters) = staged.split_at_mut(Inputs::COUNT);
        inputs.copy_from_slice(&self.core.inputs);
        parameters.copy_from_slice(&self.core.parameters);
        for (&vr, &value) in vrs.iter().zip(values) {
            if !setters.accepts(vr as usize, value) {
                return Err(self.rejected_real(vr, value));
            }
            staged[setters.slot[vr as usize] as usize] = value;
        }
        let (inputs, parameters) = staged.split_at(Inputs::COUNT);
        self.core.inputs.copy_from_slice(inputs);
        self.core.parameters.copy_from_slice(parameters);
        if !vrs.is_empty() {
            self.outputs = None;
        }
        Ok(Status::Ok)
    }

    /// Why fmi2SetReal rejects `value` for `vr`.
    #[cold]
    #[inline(never)]
    fn rejected_real(&self, vr: u32, value: f64) -> Failure {
        let f = Function::SetReal;
        let v = match self.variable(f, vr) {
            Ok(v) => v,
            Err(failure) => return failure,
        };
        let Some(r) = v.real() else {
            return wrong_type(f, v, "fmi2SetInteger");
        };
        if let Err(failure) = self.settable(f, v) {
            return failure;
        }
        if !value.is_finite() {
            return Failure::error(format!(
                "{}: {} = {value:?} rejected: the value must be finite; {} keeps {:?}",
                f.name(),
                v.name,
                v.name,
                self.stored_real(v)
            ));
        }
        Failure::error(format!(
            "{}: {} = {value:?} {} rejected: outside [{}, {}]; {} keeps {:?}",
            f.name(),
            v.name,
            r.unit,
            r.min.map_or("-inf".into(), |m| format!("{m:?}")),
            r.max.map_or("inf".into(), |m| format!("{m:?}")),
            v.name,
            self.stored_real(v)
        ))
    }

    fn stored_real(&self, v: &Variable) -> f64 {
        match v.storage {
            Storage::Input(i) => self.core.inputs[i],
            Storage::Parameter(i) => self.core.parameters[i],
            _ => f64::NAN,
        }
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        let f = Function::SetInteger;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.variable(f, vr)?;
            let Kind::Enumeration { type_index, .. } = v.kind else {
                return Err(wrong_type(f, v, "fmi2SetReal"));
            };
            self.settable(f, v)?;
            let items = ENUMERATIONS[type_index].items;
            if value < 1 || value as usize > items.len() {
                let list: Vec<String> = items
                    .iter()
                    .enumerate()
                    .map(|(i, (name, _))| format!("{} = {name}", i + 1))
                    .collect();
                return Err(Failure::error(format!(
                    "{}: {} = {value} rejected: not an item of {} ({})",
                    f.name(),
                    v.name,
                    ENUMERATIONS[type_index].name,
                    list.join(", ")
                )));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            if let Storage::Enumeration(i) = VARIABLES[vr as usize].storage {
                self.core.enumerations[i] = value;
            }
        }
        if !vrs.is_empty() {
            self.outputs = None;
        }
        Ok(Status::Ok)
    }

    /// fmi2SetBoolean and fmi2SetString: this FMU has no such variables.
    pub fn set_none(&mut self, f: Function, vrs: &[u32]) -> CallResult {
        self.no_variables_of_type(f, vrs)
    }

    // ---- directional derivatives ----

    /// ∂outputs/∂inputs of the current configuration, including the chain
    /// rule through differentiated θ in the `differentiate` mode.
    fn effective_jacobian(&self) -> nalgebra::SMatrix<f64, { Outputs::COUNT }, { Inputs::COUNT }> {
        let x = self.effective_inputs();
        let mut jac = self.params.jacobian(&x);
        match self.derivative_source() {
            DerivativeSource::Inputs => {}
            DerivativeSource::InputDerivatives => {
                for c in [OMEGA1, OMEGA2, ALPHA1, ALPHA2] {
                    jac.column_mut(c).fill(0.0);
                }
            }
            DerivativeSource::Differentiate => {
                let (w1, w2) = self.core.history.weights(self.core.time);
                for (theta, omega, alpha) in [(THETA1, OMEGA1, ALPHA1), (THETA2, OMEGA2, ALPHA2)] {
                    let through = jac.column(omega) * w1[0] + jac.column(alpha) * w2[0];
                    let mut col = jac.column_mut(theta);
                    col += through;
                    jac.column_mut(omega).fill(0.0);
                    jac.column_mut(alpha).fill(0.0);
                }
            }
        }
        jac
    }

    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> CallResult {
        let f = Function::GetDirectionalDerivative;
        let mut rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            match self.variable(f, vr)?.storage {
                Storage::Output(i) => rows.push(i),
                _ => {
                    return Err(Failure::error(format!(
                        "{}: unknown {} is not an output; directional derivatives are of outputs with respect to inputs",
                        f.name(),
                        describe(vr)
                    )));
                }
            }
        }
        let mut columns = Vec::with_capacity(knowns.len());
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            match self.variable(f, vr)?.storage {
                Storage::Input(j) => columns.push(j),
                _ => {
                    return Err(Failure::error(format!(
                        "{}: known {} is not an input; the knowns of this FMU are its inputs",
                        f.name(),
                        describe(vr)
                    )));
                }
            }
            if !dv.is_finite() {
                return Err(Failure::error(format!(
                    "{}: seed for {} is {dv}: it must be finite",
                    f.name(),
                    describe(vr)
                )));
            }
        }
        if self.core.state == ModelState::InitializationMode {
            self.refresh_params_for_initialization(f)?;
        }
        let jac = self.effective_jacobian();
        for (k, &i) in rows.iter().enumerate() {
            let d: f64 = columns
                .iter()
                .zip(dv_known)
                .map(|(&j, dv)| jac[(i, j)] * dv)
                .sum();
            if !d.is_finite() {
                return Err(Failure::discard(format!(
                    "{}: the derivative of {} is not finite ({d}) at {}",
                    f.name(),
                    Outputs::NAMES[i],
                    describe_inputs(&self.effective_inputs())
                )));
            }
            dv_unknown[k] = d;
        }
        Ok(Status::Ok)
    }

    // ---- FMU states ----

    pub fn get_fmu_state(&self) -> SavedState {
        SavedState { core: self.core }
    }

    pub fn set_fmu_state(&mut self, saved: &SavedState) -> CallResult {
        self.core = saved.core;
        self.outputs = None;
        if !matches!(
            self.core.state,
            ModelState::Instantiated | ModelState::InitializationMode
        ) {
            self.params = self.core.params();
        }
        Ok(Status::Ok)
    }

    /// The length of every serialized state (the format has no variable part).
    pub fn serialized_size(&self) -> usize {
        expected_state_len(variables::guid().len())
    }

    /// The serialized form: magic, format version, GUID, interface, then the
    /// core fields in little-endian order, and an FNV-1a checksum.
    pub fn serialize(&self, saved: &SavedState) -> Vec<u8> {
        let c = &saved.core;
        let mut out = Vec::with_capacity(self.serialized_size());
        out.extend_from_slice(STATE_MAGIC);
        out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
        let guid = variables::guid();
        out.extend_from_slice(guid.as_bytes());
        out.push(self.interface as u8);
        out.extend_from_slice(&(c.state as u32).to_le_bytes());
        out.extend_from_slice(&c.time.to_le_bytes());
        out.push(c.stop_time.is_some() as u8);
        out.extend_from_slice(&c.stop_time.unwrap_or(0.0).to_le_bytes());
        for v in c
            .inputs
            .iter()
            .chain(c.input_derivatives.iter().flatten())
            .chain(&c.parameters)
        {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for e in c.enumerations {
            out.extend_from_slice(&e.to_le_bytes());
        }
        out.push(c.history.len as u8);
        for v in c
            .history
            .time
            .iter()
            .chain(c.history.theta.iter().flatten())
        {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.push(c.last_step as u8);
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        debug_assert_eq!(out.len(), self.serialized_size());
        out
    }

    pub fn deserialize(&self, bytes: &[u8]) -> CallResult<SavedState> {
        let f = Function::DeSerializeFMUstate.name();
        let bad = |why: String| {
            Failure::error(format!(
                "{f}: rejected state buffer of {} bytes: {why}",
                bytes.len()
            ))
        };
        let guid = variables::guid();
        let expected_len = self.serialized_size();
        if bytes.len() < STATE_MAGIC.len() + 4 || &bytes[..8] != STATE_MAGIC {
            return Err(bad(
                "not a TransfemoralKnee FMU state (wrong magic bytes)".into()
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != STATE_FORMAT_VERSION {
            return Err(bad(format!(
                "format version {version}, this FMU reads version {STATE_FORMAT_VERSION}"
            )));
        }
        if bytes.len() != expected_len {
            return Err(bad(format!(
                "expected exactly {expected_len} bytes (truncated or oversized)"
            )));
        }
        let (body, sum) = bytes.split_at(expected_len - 8);
        if fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
            return Err(bad("checksum mismatch (corrupted buffer)".into()));
        }
        let mut r = Reader {
            bytes: body,
            at: 12,
        };
        if r.take(guid.len()) != guid.as_bytes() {
            return Err(bad("saved by an FMU with another GUID".into()));
        }
        let interface = r.u8();
        if interface != self.interface as u8 {
            return Err(bad(format!(
                "saved by a {} instance, this one is {}",
                if interface == 0 {
                    "Model Exchange"
                } else {
                    "Co-Simulation"
                },
                interface_name(self.interface)
            )));
        }
        let state = ModelState::from_bits(r.u32())
            .filter(|s| *s != ModelState::Fatal)
            .ok_or_else(|| bad("invalid model state".into()))?;
        let time = r.f64();
        let has_stop = r.u8();
        let stop = r.f64();
        let mut inputs = [0.0; Inputs::COUNT];
        let mut input_derivatives = [[0.0; 2]; Inputs::COUNT];
        let mut parameters = [0.0; 10];
        for v in inputs
            .iter_mut()
            .chain(input_derivatives.iter_mut().flatten())
            .chain(parameters.iter_mut())
        {
            *v = r.f64();
        }
        let mut enumerations = [0i32; 2];
        for e in enumerations.iter_mut() {
            *e = r.i32();
        }
        let mut history = History {
            len: r.u8() as usize,
            ..History::default()
        };
        for v in history
            .time
            .iter_mut()
            .chain(history.theta.iter_mut().flatten())
        {
            *v = r.f64();
        }
        let last_step = match r.u8() {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            _ => return Err(bad("invalid step status".into())),
        };
        let finite = inputs
            .iter()
            .chain(input_derivatives.iter().flatten())
            .chain(&parameters)
            .chain(&history.time)
            .chain(history.theta.iter().flatten())
            .all(|v| v.is_finite());
        if !finite || !time.is_finite() || has_stop > 1 || history.len > 2 {
            return Err(bad("invalid field values".into()));
        }
        if variables::friction_model_from_item(enumerations[FRICTION_MODEL]).is_none()
            || DerivativeSource::from_item(enumerations[DERIVATIVE_SOURCE]).is_none()
        {
            return Err(bad("invalid enumeration values".into()));
        }
        let mut core = Core {
            state,
            time,
            stop_time: (has_stop == 1).then_some(stop),
            inputs,
            input_derivatives: [[0.0; 2]; Inputs::COUNT],
            inputs_move: false,
            parameters,
            enumerations,
            history,
            last_step,
        };
        core.set_input_derivatives(input_derivatives);
        if !matches!(
            state,
            ModelState::Instantiated | ModelState::InitializationMode
        ) {
            core.params()
                .validate()
                .map_err(|e| bad(format!("invalid parameters: {e}")))?;
        }
        Ok(SavedState { core })
    }

    // ---- Model Exchange ----

    pub fn set_time(&mut self, time: f64) -> CallResult {
        if !time.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetTime: time = {time} must be finite"
            )));
        }
        self.core.time = time;
        Ok(Status::Ok)
    }

    pub fn enter_event_mode(&mut self) -> CallResult {
        self.core.state = ModelState::EventMode;
        Ok(Status::Ok)
    }

    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.core.state = ModelState::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    /// Checks that a state or event-indicator array has the FMU's size, 0.
    pub fn check_no_states(&self, f: Function, what: &str, n: usize) -> CallResult {
        if n != 0 {
            return Err(Failure::error(format!(
                "{}: {what} = {n}, but this FMU has no continuous states and no event indicators (numberOfEventIndicators = 0): pass 0",
                f.name()
            )));
        }
        Ok(Status::Ok)
    }

    // ---- Co-Simulation ----

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> CallResult {
        let f = Function::SetRealInputDerivatives;
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let v = self.variable(f, vr)?;
            let Storage::Input(_) = v.storage else {
                return Err(Failure::error(format!(
                    "{}: {} is not an input: derivatives can be set for inputs only",
                    f.name(),
                    describe(vr)
                )));
            };
            if !(1..=2).contains(&order) {
                return Err(Failure::error(format!(
                    "{}: order {order} for {} rejected: this FMU takes orders 1 and 2 (maxOutputDerivativeOrder is 0; input derivatives up to 2)",
                    f.name(),
                    v.name
                )));
            }
            if !value.is_finite() {
                return Err(Failure::error(format!(
                    "{}: derivative of order {order} of {} = {value:?} rejected: must be finite",
                    f.name(),
                    v.name
                )));
            }
        }
        let mut derivatives = self.core.input_derivatives;
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            if let Storage::Input(i) = VARIABLES[vr as usize].storage {
                derivatives[i][order as usize - 1] = value;
            }
        }
        self.core.set_input_derivatives(derivatives);
        if !vrs.is_empty() {
            self.outputs = None;
        }
        Ok(Status::Ok)
    }

    /// One communication step: the inputs follow their Taylor polynomials
    /// (fmi2SetRealInputDerivatives) to the end of the step, where the
    /// outputs are computed. A non-finite result discards the step and
    /// leaves every value as it was before the call.
    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        // All argument checks as plain compares (NaN fails each); the cold
        // path finds which one failed and says why.
        let end = t + h;
        let tolerance = self.time_tolerance(t);
        let accepted = t.abs() <= f64::MAX
            && h > 0.0
            && end.abs() <= f64::MAX
            && (t - self.core.time).abs() <= tolerance
            && self
                .core
                .stop_time
                .is_none_or(|stop| end <= stop + tolerance);
        if !accepted {
            return Err(self.rejected_step(t, h));
        }
        let source = self.derivative_source();
        if !self.core.inputs_move && source == DerivativeSource::Inputs {
            // The common case: inputs constant over the step, ω and α given.
            // Nothing but the time and the outputs changes, so nothing is copied.
            let out = self
                .params
                .evaluate_unchecked(&Inputs::from_array(self.core.inputs))
                .to_array();
            if !all_finite(&out) {
                let x = self.effective_inputs();
                return Err(self.non_finite_step(&x));
            }
            self.core.time = end;
            self.core.last_step = Status::Ok;
            self.outputs = Some(out);
            return Ok(Status::Ok);
        }
        self.do_step_extrapolating(t, h, end, source)
    }

    /// How far a communication point may be from the FMU's time (rounding of
    /// the importer's time grid), independent of the step size.
    #[inline]
    fn time_tolerance(&self, t: f64) -> f64 {
        1e-9 * t.abs().max(self.core.time.abs()).max(1.0)
    }

    /// Why fmi2DoStep refuses the step from `t` by `h`.
    #[cold]
    #[inline(never)]
    fn rejected_step(&self, t: f64, h: f64) -> Failure {
        let f = Function::DoStep.name();
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return Failure::error(format!(
                "{f}: currentCommunicationPoint = {t}, communicationStepSize = {h}: both must be finite and the step size > 0"
            ));
        }
        let tolerance = self.time_tolerance(t);
        if (t - self.core.time).abs() > tolerance {
            return Failure::error(format!(
                "{f}: currentCommunicationPoint = {t} differs from the FMU's time {} (the end of the previous step)",
                self.core.time
            ));
        }
        let end = t + h;
        if !end.is_finite() {
            return Failure::error(format!(
                "{f}: the step from {t:?} by {h:?} ends at a non-finite time"
            ));
        }
        match self.core.stop_time {
            Some(stop) if end > stop + tolerance => Failure::error(format!(
                "{f}: the step to {end:?} goes past stopTime = {stop:?} set in fmi2SetupExperiment"
            )),
            _ => Failure::error(format!("{f}: the step from {t:?} by {h:?} is refused")),
        }
    }

    /// [`Instance::do_step`] with inputs that move over the step (input
    /// derivatives) or derivatives taken from θ: the step works on copies and
    /// commits only when the outputs at its end are finite, so a discarded
    /// step changes nothing.
    fn do_step_extrapolating(
        &mut self,
        t: f64,
        h: f64,
        end: f64,
        source: DerivativeSource,
    ) -> CallResult {
        let f = Function::DoStep;
        let mut inputs = self.core.inputs;
        let mut derivatives = self.core.input_derivatives;
        for i in 0..Inputs::COUNT {
            let [d1, d2] = derivatives[i];
            if d1 != 0.0 || d2 != 0.0 {
                let value = inputs[i] + h * (d1 + 0.5 * h * d2);
                let rate = d1 + h * d2;
                if !value.is_finite() || !rate.is_finite() {
                    return Err(self.discard_step(format!(
                        "{}: input {} extrapolated over the step is not finite ({value:?})",
                        f.name(),
                        Inputs::NAMES[i]
                    )));
                }
                inputs[i] = value;
                derivatives[i][0] = rate;
            }
        }
        let mut history = self.core.history;
        if source == DerivativeSource::Differentiate {
            history.push(t, [self.core.inputs[THETA1], self.core.inputs[THETA2]]);
        }
        let x = self.effective_inputs_of(source, &inputs, &derivatives, &history, end);
        let out = self.params.evaluate_unchecked(&x).to_array();
        if !all_finite(&out) {
            return Err(self.non_finite_step(&x));
        }
        self.core.inputs = inputs;
        self.core.set_input_derivatives(derivatives);
        self.core.history = history;
        self.core.time = end;
        self.core.last_step = Status::Ok;
        self.outputs = Some(out);
        Ok(Status::Ok)
    }

    /// The step's outputs are not finite: discard it, naming the output and the inputs.
    #[cold]
    #[inline(never)]
    fn non_finite_step(&mut self, x: &Inputs) -> Failure {
        let message = self.non_finite_message(Function::DoStep, x);
        self.discard_step(message)
    }

    /// Which output of `x` is not finite, and the inputs, for a Discard.
    #[cold]
    #[inline(never)]
    fn non_finite_message(&self, f: Function, x: &Inputs) -> String {
        let reason = match self.params.evaluate_unchecked(x).check_finite() {
            Err(e) => e.to_string(),
            Ok(()) => "an output is not finite".into(),
        };
        format!("{}: {reason}: {}", f.name(), describe_inputs(x))
    }

    /// A discarded step: nothing changes but the state (StepFailed) and the
    /// step status.
    #[cold]
    fn discard_step(&mut self, message: String) -> Failure {
        self.core.last_step = Status::Discard;
        self.core.state = ModelState::StepFailed;
        Failure::discard(message)
    }
}

#[cold]
fn unknown(f: Function, vr: u32) -> Failure {
    Failure::error(format!(
        "{}: unknown value reference {vr} (this FMU has value references 0 to {})",
        f.name(),
        VARIABLES.len() - 1
    ))
}

/// True when every value is finite; branch-free, so it vectorizes.
#[inline]
fn all_finite<const N: usize>(values: &[f64; N]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

fn interface_name(i: InterfaceType) -> &'static str {
    match i {
        InterfaceType::ModelExchange => "Model Exchange",
        InterfaceType::CoSimulation => "Co-Simulation",
    }
}

fn wrong_type(f: Function, v: &Variable, use_instead: &str) -> Failure {
    let kind = match v.kind {
        Kind::Real(_) => "a Real",
        Kind::Enumeration { .. } => "an Enumeration",
    };
    Failure::error(format!(
        "{}: {} is {kind} variable: use {use_instead}",
        f.name(),
        describe(v.value_reference())
    ))
}

fn describe_inputs(x: &Inputs) -> String {
    Inputs::NAMES
        .iter()
        .zip(x.to_array())
        .map(|(n, v)| format!("{n} = {v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn expected_state_len(guid_len: usize) -> usize {
    8 + 4
        + guid_len
        + 1
        + 4
        + 8
        + 1
        + 8
        + 8 * (Inputs::COUNT * 3 + PARAMETER_NAMES.len())
        + 4 * 2
        + 1
        + 8 * 6
        + 1
        + 8
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> &'a [u8] {
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        s
    }
    fn u8(&mut self) -> u8 {
        self.take(1)[0]
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().expect("4 bytes"))
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4).try_into().expect("4 bytes"))
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8).try_into().expect("8 bytes"))
    }
}
