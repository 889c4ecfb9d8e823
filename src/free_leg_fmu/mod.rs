//! TransfemoralFreeLeg: the leg as a plant with both segments free, behind
//! the FMI layer. The hip torque turns the thigh and the knee actuator's
//! torque acts between thigh and shank; the hip accelerations and the
//! ground reaction force are inputs, as in TransfemoralLeg. Both segments'
//! angles and velocities are the continuous states; the knee's stops are
//! events, their impacts an impulse along the knee that keeps the leg's
//! angular momentum about the hip (`plant::FreeLeg`). Co-Simulation
//! integrates with the same fixed-step RK4 and event location as
//! TransfemoralLeg (`plant::integrate`, for the same reasons: see
//! `leg_fmu`).
//!
//! Directional derivatives of the state derivatives and the outputs come
//! from the free leg's hand-derived partials (`jacobian.rs`).

mod jacobian;
pub mod variables;

use crate::fmi::model::{Capabilities, Context, EventUpdate, Model};
use crate::fmi::saved_state::{FieldIo, Payload};
use crate::fmi::status::{CallResult, Failure, Status};
use crate::fmi::variables::{Storage, VariableTable};
use crate::leg_fmu::{
    LegPayloadOf, check_start, get_integers, knee_joint, mode_code, segments,
    set_input_derivatives, set_integers, step_refusal,
};
use crate::model::KneeMode;
use crate::plant::{self, FreeInputValues, FreeLeg, FreeStates, Hybrid, LinearPath, Path};
use variables::{TABLE, input, output, parameter, state};

/// An instance: the inputs as set, the inputs in use now (after a
/// Co-Simulation step, the inputs moved to its end), the parameters, the
/// leg's states and the knee's mode.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeLegInstance {
    inputs: FreeInputValues,
    held: FreeInputValues,
    /// First derivatives of the inputs for the next step (then cleared).
    input_derivatives: FreeInputValues,
    parameters: [f64; parameter::COUNT],
    /// Codes of friction_model and grf_point.
    choices: [i32; 2],
    states: FreeStates,
    mode: KneeMode,
    outputs: [f64; output::COUNT],
    /// The events handled so far (Co-Simulation and Model Exchange).
    pub events: u64,
}

const CAPABILITIES: Capabilities = Capabilities {
    model_exchange: true,
    max_output_derivative_order: 0,
    max_input_derivative_order: 1,
    can_interpolate_inputs: true,
    can_handle_variable_communication_step_size: true,
    provides_directional_derivative: true,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    can_not_use_memory_management_functions: true,
    completed_integrator_step_not_needed: true,
};

impl Default for FreeLegInstance {
    fn default() -> Self {
        let inputs = TABLE.real_starts(|s| match s {
            Storage::Input(i) => Some(i),
            _ => None,
        });
        let parameters = variables::default_parameters();
        FreeLegInstance {
            inputs,
            held: inputs,
            input_derivatives: [0.0; input::COUNT],
            parameters,
            choices: [1, 1],
            states: std::array::from_fn(|i| parameters[parameter::THETA1_START + i]),
            mode: KneeMode::Free,
            outputs: [0.0; output::COUNT],
            events: 0,
        }
    }
}

impl FreeLegInstance {
    /// The plant of the parameters as set.
    pub fn plant(&self) -> FreeLeg {
        let p = &self.parameters;
        FreeLeg {
            params: segments(p, self.choices),
            knee: knee_joint(p, p[parameter::EXTENSION_STOP]),
        }
    }

    /// The knee's mode now.
    pub fn mode(&self) -> KneeMode {
        self.mode
    }

    /// The value of a real variable (the layer has checked `r`).
    fn real_value(&self, r: u32) -> f64 {
        match TABLE.variables[r as usize].storage {
            Storage::Input(i) => self.inputs[i],
            Storage::Output(i) => self.outputs[i],
            Storage::State(i) => self.states[i],
            Storage::Parameter(i) => self.parameters[i],
            Storage::Choice(_) => unreachable!("the layer checks the type"),
        }
    }

    fn checked_plant(&self) -> CallResult<FreeLeg> {
        let plant = self.plant();
        plant.params.validate().map_err(|e| {
            Failure::error(format!(
                "{e}; still in initialization mode, set a valid value and call again"
            ))
        })?;
        Ok(plant)
    }

    fn compute_outputs(&mut self, plant: &FreeLeg) {
        let (u, x) = (&self.held, &self.states);
        let ([alpha1, alpha2], _) = plant.accelerations(u, x, self.mode);
        let (phi, rate) = plant.flexion(u, x);
        self.outputs[output::ALPHA1] = alpha1;
        self.outputs[output::ALPHA2] = alpha2;
        self.outputs[output::KNEE_ANGLE] = phi;
        self.outputs[output::KNEE_VELOCITY] = rate;
        self.outputs[output::KNEE_POWER] = -u[input::KNEE_TORQUE] * rate;
        self.outputs[output::HIP_POWER] = u[input::HIP_TORQUE] * x[state::OMEGA1];
    }

    /// Settles the knee at the current inputs and states (the initial mode,
    /// every event); whether the states jumped.
    fn settle(&mut self) -> bool {
        let plant = self.plant();
        plant.handle_event(&self.held, &mut self.states, &mut self.mode)
    }
}

impl Model for FreeLegInstance {
    const VARIABLES: VariableTable = TABLE;
    const EVENT_INDICATORS: usize = 2;
    const CAPABILITIES: Capabilities = CAPABILITIES;

    fn guid() -> &'static str {
        variables::guid()
    }

    fn instantiate(_: Option<&std::path::Path>) -> Result<Self, String> {
        Ok(FreeLegInstance::default())
    }

    fn reset(&mut self) {
        *self = FreeLegInstance::default();
    }

    /// The parameters are checked and the knee's initial mode found, as in
    /// TransfemoralLeg.
    fn exit_initialization(&mut self, _: &Context) -> CallResult<()> {
        let plant = self.checked_plant()?;
        let (phi, _) = plant.flexion(&self.held, &self.states);
        let start = format!(
            "theta2_start = {} rad with theta1_start = {} rad",
            self.states[state::THETA2],
            self.states[state::THETA1]
        );
        check_start(&plant.knee, phi, &start)?;
        self.settle();
        Ok(())
    }

    fn calculate_outputs(&mut self, ctx: &Context) -> CallResult<()> {
        let plant = if ctx.phase.parameters_settable() {
            self.checked_plant()
                .map_err(|e| Failure::error(format!("cannot compute outputs: {}", e.message)))?
        } else {
            self.plant()
        };
        self.compute_outputs(&plant);
        Ok(())
    }

    fn get_real(&mut self, _: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult {
        for (value, &r) in values.iter_mut().zip(vrs) {
            *value = self.real_value(r);
        }
        Ok(Status::Ok)
    }

    /// Every value is checked before any is set: finite, and a parameter
    /// within its range.
    fn set_real(&mut self, _: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        TABLE.check_reals(vrs, values, |r| self.real_value(r))?;
        for (&value, &r) in values.iter().zip(vrs) {
            match TABLE.variables[r as usize].storage {
                Storage::Input(i) => {
                    self.inputs[i] = value;
                    self.held[i] = value;
                }
                Storage::Parameter(i) => {
                    self.parameters[i] = value;
                    // The initial state follows its parameters until
                    // initialization ends (parameters are fixed then).
                    if let Some(s) = i.checked_sub(parameter::THETA1_START) {
                        self.states[s] = value;
                    }
                }
                _ => unreachable!("the layer lets only inputs and parameters be set"),
            }
        }
        Ok(Status::Ok)
    }

    fn get_integer(&mut self, _: &Context, vrs: &[u32], values: &mut [i32]) -> CallResult {
        get_integers(&TABLE, &self.choices, self.mode, vrs, values);
        Ok(Status::Ok)
    }

    fn set_integer(&mut self, _: &Context, vrs: &[u32], values: &[i32]) -> CallResult {
        set_integers(&TABLE, &mut self.choices, vrs, values)
    }

    /// First derivatives of any input: the inputs move linearly over the
    /// next step.
    fn set_real_input_derivatives(
        &mut self,
        _: &Context,
        vrs: &[u32],
        _orders: &[i32],
        values: &[f64],
    ) -> CallResult {
        set_input_derivatives(&TABLE, &mut self.input_derivatives, vrs, values)
    }

    /// Integrates the step (fixed-step RK4, events located in it); a step
    /// that cannot be taken is discarded and changes nothing.
    fn do_step(&mut self, ctx: &Context, h: f64, _end: f64) -> CallResult {
        let plant = self.plant();
        let path = LinearPath {
            start: self.held,
            derivatives: self.input_derivatives,
        };
        let max_substep = self.parameters[parameter::MAX_SUBSTEP];
        let (states, mode, events) = plant::step(
            &plant,
            &path,
            self.states,
            self.mode,
            (h, max_substep, ctx.time),
            &mut |_, _, _| {},
        )
        .map_err(|failure| step_refusal(failure, ctx.time, h, max_substep))?;
        self.states = states;
        self.mode = mode;
        self.events += events as u64;
        self.held = path.at(h);
        self.input_derivatives = [0.0; input::COUNT];
        self.compute_outputs(&plant);
        Ok(Status::Ok)
    }

    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.states);
    }

    fn set_continuous_states(&mut self, _: &Context, x: &[f64]) -> CallResult<()> {
        self.states.copy_from_slice(x);
        Ok(())
    }

    fn derivatives(&mut self, _: &Context, dx: &mut [f64]) -> CallResult<()> {
        let d = self
            .plant()
            .derivatives(&self.held, &self.states, self.mode);
        if !d.iter().all(|v| v.is_finite()) {
            return Err(Failure::discard(format!(
                "the leg's accelerations are not finite at theta1 = {}, theta2 = {}, omega1 = {}, omega2 = {}",
                self.states[0], self.states[1], self.states[2], self.states[3]
            )));
        }
        dx.copy_from_slice(&d);
        Ok(())
    }

    fn directional_derivative(
        &mut self,
        _: &Context,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        self.jacobian_product(unknowns, knowns, seeds, out)
    }

    fn event_indicators(&mut self, _: &Context, z: &mut [f64]) -> CallResult<()> {
        z.copy_from_slice(&self.plant().indicators(&self.held, &self.states, self.mode));
        Ok(())
    }

    fn update_discrete_states(&mut self, _: &Context) -> CallResult<EventUpdate> {
        let changed = self.settle();
        self.events += 1;
        Ok(EventUpdate {
            states_changed: changed,
            ..EventUpdate::default()
        })
    }

    type Payload = FreeLegPayload;

    fn payload(&self) -> FreeLegPayload {
        FreeLegPayload {
            inputs: self.inputs,
            held: self.held,
            input_derivatives: self.input_derivatives,
            parameters: self.parameters,
            choices: self.choices,
            states: self.states,
            mode: mode_code(self.mode),
            outputs: self.outputs,
        }
    }

    fn restored(&self, p: &FreeLegPayload, _: &Context) -> Result<Self, String> {
        let mode = p.checked_mode()?;
        Ok(FreeLegInstance {
            inputs: p.inputs,
            held: p.held,
            input_derivatives: p.input_derivatives,
            parameters: p.parameters,
            choices: p.choices,
            states: p.states,
            mode,
            outputs: p.outputs,
            events: self.events,
        })
    }
}

/// The saved-state payload (the leg FMUs' layout, `LegPayloadOf`).
pub type FreeLegPayload =
    LegPayloadOf<{ input::COUNT }, { parameter::COUNT }, { state::COUNT }, { output::COUNT }>;

impl Payload for FreeLegPayload {
    const MAGIC: [u8; 8] = *b"FEMFREE1";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        self.visit_fields(io);
    }
}
