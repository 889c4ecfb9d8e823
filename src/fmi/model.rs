//! What a model gives the FMI layer: the one interface between the
//! model-agnostic FMI 2.0 machinery ([`crate::fmi`]) and a model (its
//! variables, its evaluation, its Jacobian, its saved-state payload). The
//! knee ([`crate::knee_fmu::Knee`]) is the first model.
//!
//! The FMI layer owns the state machine, the time, the stop time, the step
//! status, logging and the C ABI; it calls a model only where the standard
//! allows the call, and tells it where it stands through a [`Context`].

use super::saved_state::Payload;
use super::state_machine::{Function, InterfaceType, ModelState};
use super::status::CallResult;

/// Where the instance stands when the FMI layer calls the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    pub interface: InterfaceType,
    pub state: ModelState,
    /// The FMU's time: the current communication point (Co-Simulation) or
    /// the time set by fmi2SetTime (Model Exchange).
    pub time: f64,
}

/// The capability flags of the model description, in one place: the XML,
/// the documentation and the code read them here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// Whether the model can be instantiated as Model Exchange (every model
    /// here is Co-Simulation; one without a continuous-time form, such as a
    /// played record, is Co-Simulation only).
    pub model_exchange: bool,
    /// Highest order of fmi2GetRealOutputDerivatives (0: none).
    pub max_output_derivative_order: u32,
    /// Highest order fmi2SetRealInputDerivatives accepts (0: none).
    pub max_input_derivative_order: u32,
    pub can_interpolate_inputs: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub provides_directional_derivative: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub can_not_use_memory_management_functions: bool,
    pub completed_integrator_step_not_needed: bool,
}

/// A model behind the FMI layer. Every method returns a [`CallResult`]:
/// `Err` with `Error` or `Discard` leaves the model exactly as it was.
pub trait Model: Clone + Sized + 'static {
    /// The GUID of the model description this binary belongs to.
    fn guid() -> &'static str;
    /// The magic bytes that begin this model's serialized FMU states, and
    /// the version of their format: its payload's.
    const STATE_MAGIC: [u8; 8] = <Self::Payload as Payload>::MAGIC;
    const STATE_FORMAT_VERSION: u32 = <Self::Payload as Payload>::FORMAT_VERSION;
    const CAPABILITIES: Capabilities;

    /// fmi2Instantiate: a model at its start values; `resources` is the
    /// unzipped FMU's resources folder when the importer gave one. An `Err`
    /// says why the FMU cannot be instantiated (fmi2Instantiate returns NULL
    /// with the message logged).
    fn instantiate(resources: Option<&std::path::Path>) -> Result<Self, String>;
    /// fmi2Reset: back to the start values, keeping what `instantiate` loaded.
    fn reset(&mut self);
    /// fmi2SetupExperiment moved the time to the start time `ctx.time`
    /// (before initialization): what the model recorded against the time
    /// before is not of this run. Nothing by default.
    fn experiment_set_up(&mut self, _ctx: &Context) {}
    /// fmi2EnterInitializationMode: the run starts at `ctx.time`.
    fn enter_initialization(&mut self, ctx: &Context);
    /// fmi2ExitInitializationMode: the parameters are checked and fixed.
    fn exit_initialization(&mut self, ctx: &Context) -> CallResult<()>;

    fn get_real(&mut self, ctx: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult;
    fn set_real(&mut self, ctx: &Context, vrs: &[u32], values: &[f64]) -> CallResult;
    fn get_integer(&mut self, ctx: &Context, vrs: &[u32], values: &mut [i32]) -> CallResult;
    fn set_integer(&mut self, ctx: &Context, vrs: &[u32], values: &[i32]) -> CallResult;
    /// fmi2Get/SetBoolean and fmi2Get/SetString (`f` says which).
    fn access_other(&mut self, ctx: &Context, f: Function, vrs: &[u32]) -> CallResult;
    /// ∂unknowns/∂knowns · `seeds` into `out`.
    fn directional_derivative(
        &mut self,
        ctx: &Context,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult;
    fn set_real_input_derivatives(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> CallResult;
    fn get_real_output_derivatives(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> CallResult;
    /// One Co-Simulation step from `ctx.time` by `h` to `end` (checked by
    /// the FMI layer). A Discard changes nothing.
    fn do_step(&mut self, ctx: &Context, h: f64, end: f64) -> CallResult;

    /// The model's part of a serialized FMU state, as stored (its layout:
    /// [`Payload::visit`]).
    type Payload: Payload;
    fn payload(&self) -> Self::Payload;
    /// The model of a payload read back into the instance whose model is
    /// `self` (which keeps what it loaded), or why no run of this model could
    /// have saved it (each field must pass the check of the call that sets
    /// it); `ctx` is the validated envelope.
    fn restored(&self, payload: &Self::Payload, ctx: &Context) -> Result<Self, String>;
}
