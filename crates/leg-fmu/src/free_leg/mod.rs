//! TransfemoralFreeLeg: the leg as a plant with both segments free, behind
//! the FMI layer. The hip torque turns the thigh and the knee actuator's
//! torque acts between thigh and shank; the hip accelerations and the
//! ground reaction force are inputs, as in TransfemoralLeg. Both segments'
//! angles and velocities are the continuous states; the knee's stops are
//! events, their impacts an impulse along the knee that keeps the leg's
//! angular momentum about the hip (`plant::FreeLeg`). Co-Simulation
//! integrates with the same fixed-step RK4 and event location as
//! TransfemoralLeg (`plant::step_until`, for the same reasons: see
//! `leg_fmu`).
//!
//! Directional derivatives of the state derivatives and the outputs come
//! from the free leg's hand-derived partials (`jacobian.rs`).

mod jacobian;
pub mod variables;

use crate::{LegFmu, LegKind, LegPayloadOf, knee_joint, segments};
use fmi_layer::saved_state::{FieldIo, Payload};
use fmi_layer::status::CallResult;
use fmi_layer::variables::VariableTable;
use knee_model::KneeMode;
use knee_model::plant::{FreeInputValues, FreeLeg, FreeStates, Hybrid, LinearPath};
use variables::{TABLE, input, output, parameter, state};

/// TransfemoralFreeLeg: both segments' angles and velocities the states.
pub type FreeLegInstance =
    LegFmu<BothFree, { input::COUNT }, { parameter::COUNT }, { state::COUNT }, { output::COUNT }>;

/// The configuration of TransfemoralFreeLeg ([`FreeLeg`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BothFree;

impl LegKind<{ input::COUNT }, { parameter::COUNT }, { state::COUNT }, { output::COUNT }>
    for BothFree
{
    type Plant = FreeLeg;
    type Path = LinearPath<{ input::COUNT }>;
    const TABLE: VariableTable = TABLE;
    const FLEXION_OF_STATES: bool = true;

    fn guid() -> &'static str {
        variables::guid()
    }

    fn plant(p: &[f64; parameter::COUNT], choices: [i32; 2]) -> FreeLeg {
        FreeLeg {
            params: segments(p, choices),
            knee: knee_joint(p, p[parameter::EXTENSION_STOP]),
        }
    }

    fn segments(plant: &FreeLeg) -> &knee_model::Params {
        &plant.params
    }

    /// The inputs move linearly over the next step.
    fn path(start: FreeInputValues, derivatives: FreeInputValues) -> LinearPath<{ input::COUNT }> {
        LinearPath { start, derivatives }
    }

    fn initial_states(p: &[f64; parameter::COUNT]) -> FreeStates {
        std::array::from_fn(|i| p[parameter::THETA1_START + i])
    }

    fn state_started_by(i: usize) -> Option<usize> {
        i.checked_sub(parameter::THETA1_START)
    }

    fn outputs(
        plant: &FreeLeg,
        u: &FreeInputValues,
        x: &FreeStates,
        mode: KneeMode,
        outputs: &mut [f64; output::COUNT],
    ) {
        let ([alpha1, alpha2], _) = plant.accelerations(u, x, mode);
        let (phi, rate) = plant.flexion(u, x);
        outputs[output::ALPHA1] = alpha1;
        outputs[output::ALPHA2] = alpha2;
        outputs[output::KNEE_ANGLE] = phi;
        outputs[output::KNEE_VELOCITY] = rate;
        outputs[output::KNEE_POWER] = -u[input::KNEE_TORQUE] * rate;
        outputs[output::HIP_POWER] = u[input::HIP_TORQUE] * x[state::OMEGA1];
    }

    fn start_words(_: &FreeInputValues, x: &FreeStates) -> String {
        format!(
            "theta2_start = {} rad with theta1_start = {} rad",
            x[state::THETA2],
            x[state::THETA1]
        )
    }

    fn not_finite_words(x: &FreeStates) -> String {
        format!(
            "the leg's accelerations are not finite at theta1 = {}, theta2 = {}, omega1 = {}, omega2 = {}",
            x[0], x[1], x[2], x[3]
        )
    }

    fn jacobian_product(
        fmu: &FreeLegInstance,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        fmu.jacobian_product(unknowns, knowns, seeds, out)
    }
}

/// The saved-state payload (the leg FMUs' layout, `LegPayloadOf`).
pub(crate) type FreeLegPayload =
    LegPayloadOf<{ input::COUNT }, { parameter::COUNT }, { state::COUNT }, { output::COUNT }>;

impl Payload for FreeLegPayload {
    const MAGIC: [u8; 8] = *b"FEMFREE1";
    const FORMAT_VERSION: u32 = 1;

    fn visit(&mut self, io: &mut impl FieldIo) {
        self.visit_fields(io);
    }
}
