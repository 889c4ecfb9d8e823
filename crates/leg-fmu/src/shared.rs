//! What both leg FMUs share below their configurations: knee_mode's
//! codes, the segments and the knee joint of the parameters, the refusals
//! of a start and of a step, the payload layout, and the integer and
//! input-derivative calls.

use super::variables::parameter;
use fmi_layer::saved_state::FieldIo;
use fmi_layer::status::{CallResult, Failure, Status};
use fmi_layer::variables::{Storage, VariableTable};
use knee_fmu::variables::{friction_model_from_item, grf_point_from_item, params_from_values};
use knee_model::plant::{self, StepFailure};
use knee_model::{KneeJoint, KneeMode};

/// knee_mode's code of a mode.
pub(crate) fn mode_code(mode: KneeMode) -> i32 {
    match mode {
        KneeMode::Free => 1,
        KneeMode::AtExtensionStop => 2,
        KneeMode::AtFlexionStop => 3,
    }
}

/// The mode of a knee_mode code.
pub(crate) fn mode_of(code: i32) -> Option<KneeMode> {
    match code {
        1 => Some(KneeMode::Free),
        2 => Some(KneeMode::AtExtensionStop),
        3 => Some(KneeMode::AtFlexionStop),
        _ => None,
    }
}

/// The segment parameters of the first [`parameter::SEGMENTS`] values
/// and the codes of friction_model and grf_point (the layer has checked
/// them).
pub(crate) fn segments(p: &[f64], choices: [i32; 2]) -> knee_model::Params {
    params_from_values(
        p[..parameter::SEGMENTS]
            .try_into()
            .expect("the segments first"),
        friction_model_from_item(choices[0]).unwrap_or_default(),
        grf_point_from_item(choices[1]).unwrap_or_default(),
    )
}

/// The knee joint of the parameters at TransfemoralLeg's indices (shared by
/// TransfemoralFreeLeg) and the extension stop's flexion.
pub(crate) fn knee_joint(p: &[f64], extension_stop: f64) -> KneeJoint {
    KneeJoint {
        beta2: p[parameter::BETA2],
        stiffness: p[parameter::STIFFNESS],
        rest_flexion: p[parameter::REST_FLEXION],
        extension_stop: Some(extension_stop),
        flexion_stop: Some(p[parameter::FLEXION_STOP]),
        restitution: p[parameter::RESTITUTION],
    }
}

/// The refusal of a Co-Simulation step from `time` by `h` (Discard: the
/// state is as before the step).
pub(crate) fn step_refusal(failure: StepFailure, time: f64, h: f64, max_substep: f64) -> Failure {
    Failure::discard(match failure {
        StepFailure::NotFinite { time: at } => format!(
            "the step from t = {time} s by {h} s was not taken: the leg's state is not finite at t = {at} s (the inputs drive it beyond the model); the state is as before the step, retry with a shorter step or other inputs"
        ),
        StepFailure::TooLong { substeps } => format!(
            "the step from t = {time} s by {h} s was not taken: it needs {substeps:e} substeps of max_substep = {max_substep} s, more than {:e}; the state is as before the step, take shorter steps or raise max_substep",
            plant::MAX_SUBSTEPS_PER_STEP
        ),
        StepFailure::Chatter { time: at } => format!(
            "the step from t = {time} s by {h} s was not taken: the knee took more than {} events on its stops by t = {at} s; the state is as before the step, set restitution to 0 or retry with a shorter step",
            plant::MAX_EVENTS_PER_STEP
        ),
    })
}

/// Refuses stops that leave the knee no range, or a start beyond them
/// (`phi`: the initial flexion; the angles named for the message).
pub(crate) fn check_start(knee: &KneeJoint, phi: f64, start: &str) -> CallResult<()> {
    outside_stops(knee, phi, start).map_or(Ok(()), |why| {
        Err(Failure::error(format!(
            "{why}; still in initialization mode, {}",
            start_advice(knee)
        )))
    })
}

/// Why a knee at flexion `phi` (`at`: what puts it there, for the message)
/// is not within its stops, if it is not, or the stops leave it no range.
pub(crate) fn outside_stops(knee: &KneeJoint, phi: f64, at: &str) -> Option<String> {
    let stop = knee.flexion_stop.unwrap_or(f64::INFINITY);
    let extension = knee.extension_stop.unwrap_or(f64::NEG_INFINITY);
    if extension >= stop {
        return Some(format!(
            "extension_stop = {extension} rad is not below flexion_stop = {stop} rad: the knee would have no range"
        ));
    }
    (!(extension - 1e-9..=stop + 1e-9).contains(&phi)).then(|| {
        format!(
            "{at} puts the knee at flexion {phi} rad, beyond its stops [extension_stop = {extension}, flexion_stop = {stop}]"
        )
    })
}

/// What to set when [`outside_stops`] refuses a start.
fn start_advice(knee: &KneeJoint) -> &'static str {
    let stop = knee.flexion_stop.unwrap_or(f64::INFINITY);
    let extension = knee.extension_stop.unwrap_or(f64::NEG_INFINITY);
    if extension >= stop {
        "set extension_stop below flexion_stop"
    } else {
        "set theta2_start (the initial shank angle) between theta1 - flexion_stop and theta1 - extension_stop"
    }
}

/// The saved-state payload of a leg FMU (TransfemoralLeg's and
/// TransfemoralFreeLeg's): `I` inputs, `P` real parameters, `S` states,
/// `O` algebraic outputs. Each FMU's own type (`LegPayload`,
/// `free_leg_fmu::FreeLegPayload`) has its own magic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegPayloadOf<const I: usize, const P: usize, const S: usize, const O: usize> {
    pub inputs: [f64; I],
    pub held: [f64; I],
    pub input_derivatives: [f64; I],
    pub parameters: [f64; P],
    pub choices: [i32; 2],
    pub states: [f64; S],
    pub mode: i32,
    pub outputs: [f64; O],
}

impl<const I: usize, const P: usize, const S: usize, const O: usize> Default
    for LegPayloadOf<I, P, S, O>
{
    fn default() -> Self {
        LegPayloadOf {
            inputs: [0.0; I],
            held: [0.0; I],
            input_derivatives: [0.0; I],
            parameters: [0.0; P],
            choices: [0; 2],
            states: [0.0; S],
            mode: 0,
            outputs: [0.0; O],
        }
    }
}

impl<const I: usize, const P: usize, const S: usize, const O: usize> LegPayloadOf<I, P, S, O> {
    /// Every field, in the layout's order.
    pub(crate) fn visit_fields(&mut self, io: &mut impl FieldIo) {
        for (name, values) in [
            ("inputs", &mut self.inputs),
            ("held", &mut self.held),
            ("input_derivatives", &mut self.input_derivatives),
        ] {
            for (i, v) in values.iter_mut().enumerate() {
                io.f64(name, i, v);
            }
        }
        for (i, v) in self.parameters.iter_mut().enumerate() {
            io.f64("parameters", i, v);
        }
        for (i, v) in self.choices.iter_mut().enumerate() {
            io.i32("choices", i, v);
        }
        for (i, v) in self.states.iter_mut().enumerate() {
            io.f64("states", i, v);
        }
        io.i32("mode", 0, &mut self.mode);
        for (i, v) in self.outputs.iter_mut().enumerate() {
            io.f64("outputs", i, v);
        }
    }

    /// The knee's mode of a payload read back, after the checks that it can
    /// be an instance's state: a mode code, finite values, choice codes.
    pub(crate) fn checked_mode(&self) -> Result<KneeMode, String> {
        let mode = mode_of(self.mode)
            .ok_or_else(|| format!("knee_mode = {} is not a code (1, 2, 3)", self.mode))?;
        let finite = self
            .inputs
            .iter()
            .chain(&self.held)
            .chain(&self.input_derivatives)
            .chain(&self.parameters)
            .chain(&self.states)
            .all(|v| v.is_finite());
        if !finite {
            return Err("a value is not finite".into());
        }
        if friction_model_from_item(self.choices[0]).is_none()
            || grf_point_from_item(self.choices[1]).is_none()
        {
            return Err(format!("choice codes {:?} are not codes", self.choices));
        }
        Ok(mode)
    }
}

/// fmi2GetInteger of a leg FMU: the choices' codes and knee_mode's.
pub(crate) fn get_integers(
    table: &VariableTable,
    choices: &[i32; 2],
    mode: KneeMode,
    vrs: &[u32],
    values: &mut [i32],
) {
    for (value, &r) in values.iter_mut().zip(vrs) {
        *value = match table.variables[r as usize].storage {
            Storage::Choice(i) => choices[i],
            _ => mode_code(mode),
        };
    }
}

/// fmi2SetInteger of a leg FMU: every code checked before any is set.
pub(crate) fn set_integers(
    table: &VariableTable,
    choices: &mut [i32; 2],
    vrs: &[u32],
    values: &[i32],
) -> CallResult {
    table.check_codes(vrs, values)?;
    for (&value, &r) in values.iter().zip(vrs) {
        if let Storage::Choice(i) = table.variables[r as usize].storage {
            choices[i] = value;
        }
    }
    Ok(Status::Ok)
}

/// fmi2SetRealInputDerivatives of a leg FMU: first derivatives of inputs,
/// every value finite or nothing is set.
pub(crate) fn set_input_derivatives(
    table: &VariableTable,
    derivatives: &mut [f64],
    vrs: &[u32],
    values: &[f64],
) -> CallResult {
    if let Some((&r, &value)) = vrs.iter().zip(values).find(|(_, v)| !v.is_finite()) {
        return Err(Failure::error(format!(
            "the derivative of {} = {value:?} rejected: it must be finite; nothing was set",
            table.describe(r)
        )));
    }
    for (&r, &value) in vrs.iter().zip(values) {
        if let Storage::Input(i) = table.variables[r as usize].storage {
            derivatives[i] = value;
        }
    }
    Ok(Status::Ok)
}
