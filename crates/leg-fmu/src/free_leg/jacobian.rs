//! TransfemoralFreeLeg's directional derivatives: of the state derivatives
//! and the Real outputs with respect to the states and the inputs (FMI 2.0
//! §3.2.1: a Model Exchange master's Jacobian of the right-hand side,
//! J · seed), from the free leg's hand-derived partials
//! (`Params::leg_acceleration_partials`).

use super::FreeLegInstance;
use super::variables::{TABLE, input, output, state};
use crate::jacobian::{multiply, parse_request};
use fmi_layer::status::{CallResult, Failure};
use fmi_layer::variables::Storage;
use knee_model::plant::{self, Hybrid};
use knee_model::{KneeMode, leg_partial};

/// What is differentiated.
#[derive(Clone, Copy)]
enum Unknown {
    /// A state (also the derivative of the angle before it, for ω1, ω2).
    State(usize),
    /// α1 or α2 (also der(ω1), der(ω2)).
    Acceleration(usize),
    KneeAngle,
    KneeVelocity,
    KneePower,
    HipPower,
}

fn unknown(vr: u32) -> Result<Unknown, Failure> {
    Ok(match TABLE.variable(vr)?.storage {
        Storage::State(s) => Unknown::State(s),
        Storage::Output(output::ALPHA1) => Unknown::Acceleration(0),
        Storage::Output(output::ALPHA2) => Unknown::Acceleration(1),
        Storage::Output(output::KNEE_ANGLE) => Unknown::KneeAngle,
        Storage::Output(output::KNEE_VELOCITY) => Unknown::KneeVelocity,
        Storage::Output(output::KNEE_POWER) => Unknown::KneePower,
        Storage::Output(output::HIP_POWER) => Unknown::HipPower,
        _ => {
            return Err(Failure::error(format!(
                "unknown {} is not a state derivative or a Real output: directional derivatives are of theta1, theta2, omega1, omega2, alpha1, alpha2, knee_angle, knee_velocity, knee_power and hip_power",
                TABLE.describe(vr)
            )));
        }
    })
}

/// A known's column of [`leg_partial`]: the states in their order, then
/// the inputs in theirs (the two orders are the same).
fn known(vr: u32) -> Result<usize, Failure> {
    Ok(match TABLE.variable(vr)?.storage {
        Storage::State(s) => leg_partial::THETA1 + s,
        Storage::Input(i) => leg_partial::HIP_AX + i,
        _ => {
            return Err(Failure::error(format!(
                "known {} is not a continuous state or a Real input: directional derivatives are with respect to theta1, theta2, omega1, omega2 and the inputs",
                TABLE.describe(vr)
            )));
        }
    })
}

const _: () = {
    assert!(leg_partial::OMEGA2 - leg_partial::THETA1 == state::OMEGA2);
    assert!(leg_partial::HIP_TORQUE - leg_partial::HIP_AX == input::HIP_TORQUE);
    assert!(leg_partial::KNEE_TORQUE - leg_partial::HIP_AX == input::KNEE_TORQUE);
    assert!(leg_partial::COP_DY - leg_partial::HIP_AX == input::COP_DY);
};

impl FreeLegInstance {
    /// `out` = ∂unknowns/∂knowns · `seeds`, at the inputs in use and the
    /// states now, in the knee's mode.
    pub(super) fn jacobian_product(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        let (rows, columns) = parse_request(&TABLE, unknowns, knowns, seeds, unknown, known)?;
        let (u, x) = (&self.held, &self.states);
        let leg = self.plant();
        let partials = leg.params.leg_acceleration_partials(
            &leg.knee,
            &plant::free_leg_state(x),
            &plant::free_drive(u),
            self.mode != KneeMode::Free,
        );
        let (_, rate) = leg.flexion(u, x);
        let (knee_torque, hip_torque) = (u[input::KNEE_TORQUE], u[input::HIP_TORQUE]);
        let q = |s: usize| leg_partial::THETA1 + s;
        let entry = |row: Unknown, column: usize| -> f64 {
            match row {
                Unknown::State(s) => f64::from(u8::from(column == q(s))),
                Unknown::Acceleration(k) => partials[k][column],
                Unknown::KneeAngle if column == q(state::THETA1) => 1.0,
                Unknown::KneeAngle if column == q(state::THETA2) => -1.0,
                Unknown::KneeVelocity if column == q(state::OMEGA1) => 1.0,
                Unknown::KneeVelocity if column == q(state::OMEGA2) => -1.0,
                // knee_power = −knee_torque (ω1 − ω2).
                Unknown::KneePower if column == leg_partial::KNEE_TORQUE => -rate,
                Unknown::KneePower if column == q(state::OMEGA1) => -knee_torque,
                Unknown::KneePower if column == q(state::OMEGA2) => knee_torque,
                // hip_power = hip_torque ω1.
                Unknown::HipPower if column == leg_partial::HIP_TORQUE => x[state::OMEGA1],
                Unknown::HipPower if column == q(state::OMEGA1) => hip_torque,
                _ => 0.0,
            }
        };
        multiply(&rows, &columns, seeds, out, entry)
    }
}
