//! TransfemoralLeg's directional derivatives: of the state derivatives and
//! the outputs with respect to the states and the inputs (FMI 2.0 §3.2.1:
//! a Model Exchange master's Jacobian of the right-hand side, J · seed),
//! from the shank's hand-derived partials (`model::forward`).

use super::Leg;
use super::variables::{TABLE, input, output};
use fmi_layer::status::{CallResult, Failure, Status};
use fmi_layer::variables::{Storage, VariableTable};
use knee_model::ShankPartials;

/// What is differentiated.
#[derive(Clone, Copy)]
enum Unknown {
    Theta2,
    /// ω2, also der(θ2).
    Omega2,
    /// α2, also der(ω2).
    Alpha2,
    KneeAngle,
    KneeVelocity,
    KneePower,
}

/// With respect to what.
#[derive(Clone, Copy)]
enum Known {
    Theta2,
    Omega2,
    Input(usize),
}

fn unknown(vr: u32) -> Result<Unknown, Failure> {
    Ok(match TABLE.variable(vr)?.storage {
        Storage::State(0) => Unknown::Theta2,
        Storage::State(_) => Unknown::Omega2,
        Storage::Output(output::ALPHA2) => Unknown::Alpha2,
        Storage::Output(output::KNEE_ANGLE) => Unknown::KneeAngle,
        Storage::Output(output::KNEE_VELOCITY) => Unknown::KneeVelocity,
        Storage::Output(output::KNEE_POWER) => Unknown::KneePower,
        _ => {
            return Err(Failure::error(format!(
                "unknown {} is not a state derivative or a Real output: directional derivatives are of theta2, omega2, alpha2, knee_angle, knee_velocity and knee_power",
                TABLE.describe(vr)
            )));
        }
    })
}

fn known(vr: u32) -> Result<Known, Failure> {
    Ok(match TABLE.variable(vr)?.storage {
        Storage::State(0) => Known::Theta2,
        Storage::State(_) => Known::Omega2,
        Storage::Input(i) => Known::Input(i),
        _ => {
            return Err(Failure::error(format!(
                "known {} is not a continuous state or a Real input: directional derivatives are with respect to theta2, omega2 and the inputs",
                TABLE.describe(vr)
            )));
        }
    })
}

/// ∂α2/∂known.
fn acceleration(p: &ShankPartials, k: Known) -> f64 {
    match k {
        Known::Theta2 => p.theta2,
        Known::Omega2 => p.omega2,
        Known::Input(i) => match i {
            input::THETA1 => p.theta1,
            input::OMEGA1 => p.omega1,
            input::ALPHA1 => p.alpha1,
            input::HIP_AX => p.hip_ax,
            input::HIP_AY => p.hip_ay,
            input::F1 => p.f1,
            input::F2 => p.f2,
            input::COP_DX => p.cop_dx,
            input::COP_DY => p.cop_dy,
            _ => p.knee_torque,
        },
    }
}

impl Leg {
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
        let u = &self.held;
        let partials = self
            .plant()
            .acceleration_partials(u, &self.states, self.mode);
        let (torque, rate) = (u[input::KNEE_TORQUE], u[input::OMEGA1] - self.states[1]);
        let entry = |row: Unknown, column: Known| -> f64 {
            match (row, column) {
                (Unknown::Theta2, Known::Theta2) | (Unknown::Omega2, Known::Omega2) => 1.0,
                (Unknown::Alpha2, k) => acceleration(&partials, k),
                (Unknown::KneeAngle, Known::Input(input::THETA1)) => 1.0,
                (Unknown::KneeAngle, Known::Theta2) => -1.0,
                (Unknown::KneeVelocity, Known::Input(input::OMEGA1)) => 1.0,
                (Unknown::KneeVelocity, Known::Omega2) => -1.0,
                // knee_power = −knee_torque (ω1 − ω2).
                (Unknown::KneePower, Known::Input(input::KNEE_TORQUE)) => -rate,
                (Unknown::KneePower, Known::Input(input::OMEGA1)) => -torque,
                (Unknown::KneePower, Known::Omega2) => torque,
                _ => 0.0,
            }
        };
        multiply(&rows, &columns, seeds, out, entry)
    }
}

/// The unknowns and knowns of a leg FMU's fmi2GetDirectionalDerivative, each
/// parsed (a refusal names its variable), and the seeds checked finite:
/// all before any work.
pub(crate) fn parse_request<R, C>(
    table: &VariableTable,
    unknowns: &[u32],
    knowns: &[u32],
    seeds: &[f64],
    unknown: impl Fn(u32) -> Result<R, Failure>,
    known: impl Fn(u32) -> Result<C, Failure>,
) -> Result<(Vec<R>, Vec<C>), Failure> {
    let rows = unknowns
        .iter()
        .map(|&vr| unknown(vr))
        .collect::<Result<Vec<_>, _>>()?;
    let columns = knowns
        .iter()
        .map(|&vr| known(vr))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some((&vr, &seed)) = knowns.iter().zip(seeds).find(|(_, s)| !s.is_finite()) {
        return Err(Failure::error(format!(
            "seed for {} is {seed}: it must be finite",
            table.describe(vr)
        )));
    }
    Ok((rows, columns))
}

/// `out` = J · `seeds`, J's entries by `entry(row, column)`; a product that
/// is not finite is a Discard.
pub(crate) fn multiply<R: Copy, C: Copy>(
    rows: &[R],
    columns: &[C],
    seeds: &[f64],
    out: &mut [f64],
    entry: impl Fn(R, C) -> f64,
) -> CallResult {
    for (o, &row) in out.iter_mut().zip(rows) {
        *o = columns
            .iter()
            .zip(seeds)
            .map(|(&c, s)| entry(row, c) * s)
            .sum();
    }
    if out.iter().any(|v| !v.is_finite()) {
        return Err(Failure::discard(
            "a directional derivative is not finite at these states and inputs".to_string(),
        ));
    }
    Ok(Status::Ok)
}
