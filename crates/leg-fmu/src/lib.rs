//! TransfemoralLeg: the leg as a plant behind the FMI layer. The thigh's
//! motion is given (the residual limb moves the socket: θ1, ω1, α1 and the
//! hip accelerations are inputs, as are the ground reaction force and the
//! knee actuator's torque); the shank is free, its angle θ2 and velocity
//! ω2 are the continuous states, and the knee's stops are events
//! ([`plant`]). Model Exchange gives the states, their derivatives and the
//! event indicators to the master's integrator; Co-Simulation integrates
//! inside fmi2DoStep with fixed-step RK4 and locates the events in the
//! step (`plant::step_until`).
//!
//! Why fixed-step RK4 in Co-Simulation: the same work and the same
//! substep grid for the same communication step on every machine (results
//! to the last digit, which the system-model tests compare across
//! masters), no tolerance to tune, and an event located on the
//! integrator's own solution; the substep is a parameter (`max_substep`,
//! 0.5 ms by default: the shank's swing changes over tens of ms).

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

pub mod free_leg;
mod instance;
pub(crate) mod jacobian;
pub(crate) mod shared;
pub mod variables;

pub use instance::{LegFmu, LegKind};
pub use shared::LegPayloadOf;
pub(crate) use shared::{knee_joint, segments};

use fmi_layer::saved_state::{FieldIo, Payload};
use fmi_layer::status::CallResult;
use fmi_layer::variables::VariableTable;
use knee_model::KneeMode;
use knee_model::plant::{InputPath, InputValues, Plant, States};
use variables::{TABLE, input, output, parameter};

/// TransfemoralLeg: the thigh prescribed by the inputs, the shank's angle
/// and velocity the states.
pub type Leg =
    LegFmu<ThighPrescribed, { input::COUNT }, { parameter::COUNT }, 2, { output::COUNT }>;

/// The configuration of TransfemoralLeg ([`Plant`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ThighPrescribed;

impl LegKind<{ input::COUNT }, { parameter::COUNT }, 2, { output::COUNT }> for ThighPrescribed {
    type Plant = Plant;
    type Path = InputPath;
    const TABLE: VariableTable = TABLE;
    const FLEXION_OF_STATES: bool = false;

    fn guid() -> &'static str {
        variables::guid()
    }

    fn plant(p: &[f64; parameter::COUNT], choices: [i32; 2]) -> Plant {
        Plant {
            params: segments(p, choices),
            knee: knee_joint(p, p[parameter::EXTENSION_STOP]),
        }
    }

    fn segments(plant: &Plant) -> &knee_model::Params {
        &plant.params
    }

    /// Those of θ1 and ω1 are ω1's and α1's own (the thigh moves as one
    /// motion), so α1's derivative is the one that bends the thigh's path.
    fn path(start: InputValues, derivatives: InputValues) -> InputPath {
        InputPath { start, derivatives }
    }

    fn initial_states(p: &[f64; parameter::COUNT]) -> States {
        [p[parameter::THETA2_START], p[parameter::OMEGA2_START]]
    }

    fn state_started_by(i: usize) -> Option<usize> {
        match i {
            parameter::THETA2_START => Some(0),
            parameter::OMEGA2_START => Some(1),
            _ => None,
        }
    }

    fn outputs(
        plant: &Plant,
        u: &InputValues,
        x: &States,
        mode: KneeMode,
        outputs: &mut [f64; output::COUNT],
    ) {
        let (alpha2, _) = plant.acceleration(u, x, mode);
        let rate = u[input::OMEGA1] - x[1];
        outputs[output::ALPHA2] = alpha2;
        outputs[output::KNEE_ANGLE] = u[input::THETA1] - x[0];
        outputs[output::KNEE_VELOCITY] = rate;
        outputs[output::KNEE_POWER] = -u[input::KNEE_TORQUE] * rate;
    }

    fn start_words(u: &InputValues, x: &States) -> String {
        format!(
            "theta2_start = {} rad with theta1 = {} rad",
            x[0],
            u[input::THETA1]
        )
    }

    fn not_finite_words(x: &States) -> String {
        format!(
            "the shank's acceleration is not finite at theta2 = {}, omega2 = {}",
            x[0], x[1]
        )
    }

    fn jacobian_product(
        fmu: &Leg,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        fmu.jacobian_product(unknowns, knowns, seeds, out)
    }
}

/// TransfemoralLeg's saved-state payload.
pub(crate) type LegPayload =
    LegPayloadOf<{ input::COUNT }, { parameter::COUNT }, 2, { output::COUNT }>;

impl Payload for LegPayload {
    const MAGIC: [u8; 8] = *b"FEMLEG01";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        self.visit_fields(io);
    }
}
