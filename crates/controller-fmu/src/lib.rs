//! KneeController: a finite-state impedance controller of a powered knee,
//! of this project's design after the published ones (Sup, Bohara &
//! Goldfarb 2008; the Open Source Leg's finite-state machine): four phases
//! of the gait cycle, each an impedance about its own equilibrium,
//!
//! ```text
//! knee_torque = k_p (knee_angle − θ_p) + b_p knee_velocity,  limited to ±torque_limit,
//! ```
//!
//! (positive in extension: it pulls the knee towards θ_p and brakes its
//! motion), and transitions on the load, the knee's angle and velocity and
//! the time in the phase (docs/controller.md). Co-Simulation only: the phase
//! is a discrete state that changes at communication points, where the
//! inputs then decide; between them the output is the current phase's law
//! of the inputs as set (no integration).

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

pub mod variables;

use fmi_layer::instance::time_tolerance;
use fmi_layer::model::{Capabilities, Context, Model};
use fmi_layer::saved_state::{FieldIo, Payload};
use fmi_layer::status::{CallResult, Status};
use fmi_layer::variables::{Storage, VariableTable};
use variables::{TABLE, input, parameter, vr};

/// The phases, in the codes of the `phase` output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    EarlyStance = 1,
    LateStance = 2,
    EarlySwing = 3,
    LateSwing = 4,
}

impl Phase {
    fn of(code: i32) -> Option<Phase> {
        [
            Phase::EarlyStance,
            Phase::LateStance,
            Phase::EarlySwing,
            Phase::LateSwing,
        ]
        .into_iter()
        .find(|p| *p as i32 == code)
    }
}

/// An instance: the inputs, the parameters, the phase and when it began.
#[derive(Debug, Clone, PartialEq)]
pub struct KneeController {
    inputs: [f64; input::COUNT],
    parameters: [f64; parameter::COUNT],
    phase: Phase,
    /// The initial_phase parameter's code.
    initial_phase: i32,
    time_in_phase: f64,
    torque: f64,
}

const CAPABILITIES: Capabilities = Capabilities {
    model_exchange: false,
    max_output_derivative_order: 0,
    max_input_derivative_order: 0,
    can_interpolate_inputs: false,
    can_handle_variable_communication_step_size: true,
    provides_directional_derivative: false,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    can_not_use_memory_management_functions: true,
    completed_integrator_step_not_needed: true,
};

impl Default for KneeController {
    fn default() -> Self {
        KneeController {
            inputs: [0.0; input::COUNT],
            parameters: variables::default_parameters(),
            phase: Phase::EarlyStance,
            initial_phase: Phase::EarlyStance as i32,
            time_in_phase: 0.0,
            torque: 0.0,
        }
    }
}

impl KneeController {
    /// The phase now.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The torque command of the current phase at the inputs.
    pub fn torque(&self) -> f64 {
        let p = &self.parameters;
        let first = (self.phase as usize - 1) * parameter::PER_PHASE;
        let [k, b, equilibrium] = [p[first], p[first + 1], p[first + 2]];
        let law = k * (self.inputs[input::KNEE_ANGLE] - equilibrium)
            + b * self.inputs[input::KNEE_VELOCITY];
        let limit = p[parameter::TORQUE_LIMIT];
        law.clamp(-limit, limit)
    }

    /// The phase that follows the current one at the inputs, if its
    /// transition holds.
    pub(crate) fn transition(&self) -> Option<Phase> {
        let p = &self.parameters;
        // The time in the phase is a sum of the master's step sizes, whose
        // last bits differ between masters (Ecos's 50 steps of 1 ms sum
        // below 0.05 where FMPy's reach it): the same instant within the
        // layer's time tolerance counts as reached, so every master
        // switches on the same step.
        let min = p[parameter::MIN_PHASE_TIME];
        if self.time_in_phase < min - time_tolerance(self.time_in_phase, min) {
            return None;
        }
        let (angle, velocity, load) = (
            self.inputs[input::KNEE_ANGLE],
            self.inputs[input::KNEE_VELOCITY],
            self.inputs[input::LOAD],
        );
        match self.phase {
            // The stance flexion has peaked: the knee extends again.
            Phase::EarlyStance => (velocity < 0.0).then_some(Phase::LateStance),
            // Toe-off.
            Phase::LateStance => (load < p[parameter::SWING_LOAD]
                || angle > p[parameter::SWING_FLEXION])
                .then_some(Phase::EarlySwing),
            // The swing flexion has peaked.
            Phase::EarlySwing => (velocity < 0.0).then_some(Phase::LateSwing),
            // Heel strike: the foot loaded, or the knee extended and flexing again.
            Phase::LateSwing => (load > p[parameter::STANCE_LOAD]
                || (angle < p[parameter::HEEL_STRIKE_FLEXION] && velocity >= 0.0))
                .then_some(Phase::EarlyStance),
        }
    }

    fn real_value(&self, r: u32) -> f64 {
        match TABLE.variables[r as usize].storage {
            Storage::Input(i) => self.inputs[i],
            Storage::Parameter(i) => self.parameters[i],
            _ if r == vr::TIME_IN_PHASE => self.time_in_phase,
            _ => self.torque,
        }
    }
}

impl Model for KneeController {
    const VARIABLES: VariableTable = TABLE;
    const CAPABILITIES: Capabilities = CAPABILITIES;

    fn guid() -> &'static str {
        variables::guid()
    }

    fn instantiate(_: Option<&std::path::Path>) -> Result<Self, String> {
        Ok(KneeController::default())
    }

    fn reset(&mut self) {
        *self = KneeController::default();
    }

    fn calculate_outputs(&mut self, _: &Context) -> CallResult<()> {
        self.torque = self.torque();
        Ok(())
    }

    fn get_real(&mut self, _: &Context, vrs: &[u32], values: &mut [f64]) -> CallResult {
        for (value, &r) in values.iter_mut().zip(vrs) {
            *value = self.real_value(r);
        }
        Ok(Status::Ok)
    }

    /// Every value is checked before any is set: finite, within its range.
    fn set_real(&mut self, _: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        TABLE.check_reals(vrs, values, |r| self.real_value(r))?;
        for (&value, &r) in values.iter().zip(vrs) {
            match TABLE.variables[r as usize].storage {
                Storage::Input(i) => self.inputs[i] = value,
                Storage::Parameter(i) => self.parameters[i] = value,
                _ => unreachable!("the layer lets only inputs and parameters be set"),
            }
        }
        Ok(Status::Ok)
    }

    fn get_integer(&mut self, _: &Context, vrs: &[u32], values: &mut [i32]) -> CallResult {
        for (value, &r) in values.iter_mut().zip(vrs) {
            *value = if r == vr::PHASE {
                self.phase as i32
            } else {
                self.initial_phase
            };
        }
        Ok(Status::Ok)
    }

    /// initial_phase, the one Integer that can be set (the layer checked
    /// the value reference and the phase of the call).
    fn set_integer(&mut self, _: &Context, vrs: &[u32], values: &[i32]) -> CallResult {
        TABLE.check_codes(vrs, values)?;
        for &value in values {
            self.initial_phase = value;
            self.phase = Phase::of(value).expect("a code, checked");
        }
        Ok(Status::Ok)
    }

    /// The run starts in initial_phase, its time in the phase at 0.
    fn exit_initialization(&mut self, _: &Context) -> CallResult<()> {
        self.phase = Phase::of(self.initial_phase).expect("a code checked when set");
        self.time_in_phase = 0.0;
        Ok(())
    }

    /// The phase's transition is decided by the inputs at the step's start
    /// (one at most per step: each phase ends on a different cue), then the
    /// time in the phase runs on; the torque is the law at the inputs.
    fn do_step(&mut self, _: &Context, h: f64, _end: f64) -> CallResult {
        if let Some(next) = self.transition() {
            self.phase = next;
            self.time_in_phase = 0.0;
        }
        self.time_in_phase += h;
        self.torque = self.torque();
        Ok(Status::Ok)
    }

    type Payload = ControllerPayload;

    fn payload(&self) -> ControllerPayload {
        ControllerPayload {
            inputs: self.inputs,
            parameters: self.parameters,
            phase: self.phase as i32,
            initial_phase: self.initial_phase,
            time_in_phase: self.time_in_phase,
        }
    }

    fn restored(&self, p: &ControllerPayload, _: &Context) -> Result<Self, String> {
        let phase = Phase::of(p.phase)
            .ok_or_else(|| format!("phase = {} is not a code (1 to 4)", p.phase))?;
        // Every field as the call that sets it would take it: the inputs
        // and parameters in their ranges, initial_phase a code; the time
        // in the phase as a run counts it, from 0.
        let real_of = |storage| match storage {
            Storage::Input(i) => Some(p.inputs[i]),
            Storage::Parameter(i) => Some(p.parameters[i]),
            _ => None,
        };
        let code_of = |storage| match storage {
            Storage::Choice(_) => Some(p.initial_phase),
            _ => None,
        };
        if let Some(why) = TABLE.stored_refusal(real_of, code_of) {
            return Err(why);
        }
        if !(p.time_in_phase.is_finite() && p.time_in_phase >= 0.0) {
            return Err(format!(
                "time_in_phase = {:?} s: a run counts it from 0, finite",
                p.time_in_phase
            ));
        }
        let mut restored = KneeController {
            inputs: p.inputs,
            parameters: p.parameters,
            phase,
            initial_phase: p.initial_phase,
            time_in_phase: p.time_in_phase,
            torque: 0.0,
        };
        restored.torque = restored.torque();
        Ok(restored)
    }
}

/// The saved-state payload.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerPayload {
    pub inputs: [f64; input::COUNT],
    pub parameters: [f64; parameter::COUNT],
    pub phase: i32,
    pub initial_phase: i32,
    pub time_in_phase: f64,
}

impl Payload for ControllerPayload {
    const MAGIC: [u8; 8] = *b"KNEECTL1";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        for (i, v) in self.inputs.iter_mut().enumerate() {
            io.f64("inputs", i, v);
        }
        for (i, v) in self.parameters.iter_mut().enumerate() {
            io.f64("parameters", i, v);
        }
        io.i32("phase", 0, &mut self.phase);
        io.i32("initial_phase", 0, &mut self.initial_phase);
        io.f64("time_in_phase", 0, &mut self.time_in_phase);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_layer::instance::{Instance, InterfaceType};

    /// The step on which the phase first leaves early stance, with the knee
    /// extending from the start (its cue holds at once) and the step sizes
    /// `h(k)`.
    fn switch_step(h: impl Fn(usize) -> f64) -> usize {
        let mut i = Instance::<KneeController>::new(
            "phases",
            InterfaceType::CoSimulation,
            false,
            Box::new(|_, _, _| {}),
        );
        i.enter_initialization_mode().unwrap();
        let velocity = TABLE.value_reference(TABLE.by_name("knee_velocity").unwrap());
        i.set_real(&[velocity], &[-1.0]).unwrap();
        i.exit_initialization_mode().unwrap();
        let mut t = 0.0;
        for k in 0..200 {
            i.do_step(t, h(k)).unwrap();
            t += h(k);
            let mut phase = [0];
            i.get_integer(&[vr::PHASE], &mut phase).unwrap();
            if phase[0] != Phase::EarlyStance as i32 {
                return k;
            }
        }
        panic!("the phase never changed")
    }

    #[test]
    fn masters_whose_step_sizes_differ_in_the_last_bits_switch_on_the_same_step() {
        // A master that steps by h = 1 ms, one that steps by the
        // differences of its grid of k ms (each a few ulps off), and one
        // whose steps are a little short.
        let plain = switch_step(|_| 1e-3);
        let grid = switch_step(|k| (k + 1) as f64 * 1e-3 - k as f64 * 1e-3);
        // A grid of rounded times: steps a part in 1e12 short of 1 ms.
        let short = switch_step(|_| 1e-3 * (1.0 - 1e-12));
        assert_eq!(plain, grid);
        assert_eq!(plain, short);
        // min_phase_time = 0.05 s by default: the cue is taken at the step
        // that starts 50 ms into the phase.
        assert_eq!(plain, 50);
    }
}
