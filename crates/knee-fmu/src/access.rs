//! fmi2Get/Set of the knee's variables through the variable table
//! ([`crate::variables`]): compile-time tables for the reals, one copy for
//! the master's usual call (all inputs in their order), the master's last
//! call remembered for the next ([`CallShape`]), two branch-free passes for
//! any other, and a message naming the variable, the value and the reason
//! for every refusal.

use super::dispatch::{self, INPUT_BLOCK, REAL_ACCESS, REAL_SETTERS, RealAccess, RealSetters};
use super::variables::{
    self, DERIVATIVE_SOURCE, DerivativeSource, Kind, Storage, TABLE, VARIABLES, Variable,
};
use super::{Knee, derivative_source};
use fmi_layer::model::{Context, Phase};
use fmi_layer::status::{CallResult, Failure, Status};
use fmi_layer::variables::Access;
use knee_model::Inputs;
use knee_model::input_index::{THETA1, THETA2};

/// "name (value reference n)".
pub(super) fn describe(vr: u32) -> String {
    TABLE.describe(vr)
}

/// How many values a remembered fmi2SetReal call may have.
const SHAPE_CAPACITY: usize = 16;

/// The last fmi2SetReal call accepted after initialization, prepared for
/// its next time: masters repeat one call every step. For each value in the
/// call's order: the value reference, the accepted range and the input it
/// is stored into, so that the next call with the same value references is
/// checked with contiguous, vectorized compares and stored without looking
/// anything up. A cache, not state: equal for every instance, not saved.
#[derive(Clone, Copy)]
pub(super) struct CallShape {
    len: usize,
    value_references: [u32; SHAPE_CAPACITY],
    min: [f64; SHAPE_CAPACITY],
    max: [f64; SHAPE_CAPACITY],
    slot: [u8; SHAPE_CAPACITY],
    /// The call as runs of consecutive inputs (input, first value, length),
    /// each stored with one copy, when it has at most [`RUNS_CAPACITY`].
    runs: [(u8, u8, u8); RUNS_CAPACITY],
    run_count: usize,
}

/// How many runs of consecutive inputs a remembered call is stored in; a
/// call with more is stored value by value.
const RUNS_CAPACITY: usize = 3;

impl CallShape {
    pub(super) const EMPTY: CallShape = CallShape {
        len: usize::MAX,
        value_references: [0; SHAPE_CAPACITY],
        min: [f64::NAN; SHAPE_CAPACITY],
        max: [f64::NAN; SHAPE_CAPACITY],
        slot: [0; SHAPE_CAPACITY],
        runs: [(0, 0, 0); RUNS_CAPACITY],
        run_count: usize::MAX,
    };

    /// Remembers an accepted call of inputs (after initialization) of two
    /// or more values.
    fn remember(&mut self, vrs: &[u32]) {
        if !(2..=SHAPE_CAPACITY).contains(&vrs.len()) {
            return;
        }
        let setters = &REAL_SETTERS[dispatch::INITIALIZED];
        for (j, &vr) in vrs.iter().enumerate() {
            let row = RealSetters::row(vr);
            self.value_references[j] = vr;
            self.min[j] = setters.min[row];
            self.max[j] = setters.max[row];
            self.slot[j] = setters.slot[row];
        }
        self.len = vrs.len();
        self.run_count = 0;
        for j in 0..self.len {
            let continues = j > 0 && self.slot[j] == self.slot[j - 1] + 1;
            if continues {
                self.runs[self.run_count - 1].2 += 1;
            } else if self.run_count == RUNS_CAPACITY {
                self.run_count = usize::MAX;
                break;
            } else {
                self.runs[self.run_count] = (self.slot[j], j as u8, 1);
                self.run_count += 1;
            }
        }
    }
}

impl std::fmt::Debug for CallShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("CallShape")
    }
}

/// A cache: two knees with the same state are equal whatever calls they remember.
impl PartialEq for CallShape {
    fn eq(&self, _: &CallShape) -> bool {
        true
    }
}

/// A read or write of a value reference that is not a variable of the
/// type: the layer's words.
#[cold]
#[inline(never)]
fn not_of_type(vr: u32, access: Access) -> Failure {
    match TABLE.get(vr) {
        Some(v) => TABLE.wrong_type(v, access),
        None => TABLE.unknown(vr),
    }
}

/// Whether a read of `vrs` asks for an output.
#[inline(always)]
pub(super) fn reads_output(vrs: &[u32]) -> bool {
    vrs.iter()
        .any(|&vr| REAL_ACCESS[RealSetters::row(vr)].target == RealAccess::OUTPUT)
}

pub(super) fn variable(vr: u32) -> CallResult<&'static Variable> {
    TABLE.variable(vr)
}

pub(super) fn describe_inputs(x: &Inputs) -> String {
    Inputs::NAMES
        .iter()
        .zip(x.to_array())
        .map(|(n, v)| format!("{n} = {v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// fmi2SetReal's tables for the instance's phase.
#[inline(always)]
fn setters(ctx: &Context) -> &'static RealSetters {
    if ctx.phase.parameters_settable() {
        &REAL_SETTERS[dispatch::BEFORE_INITIALIZED]
    } else {
        &REAL_SETTERS[dispatch::INITIALIZED]
    }
}

impl Knee {
    /// Computes the outputs of the current inputs (in Initialization Mode
    /// with the parameters as set so far), when the layer finds them stale.
    /// They may be non-finite: each read says so for the outputs it asks for.
    #[inline(always)]
    pub(super) fn compute_outputs(&mut self, ctx: &Context) -> CallResult<()> {
        if ctx.phase == Phase::Initialization {
            self.refresh_params_for_initialization()?;
        }
        let x = self.effective_inputs();
        self.outputs.0 = self.evaluate(&x).to_array();
        Ok(())
    }

    #[inline(always)]
    pub(super) fn read_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> CallResult {
        // The layer has brought the outputs up to date if the call asks for one.
        let outputs = &self.outputs.0;
        // One pass. On an error the importer's array may be partly written
        // (the standard leaves it undefined); the instance never changes.
        // Inputs and parameters are always finite, so only outputs can fail
        // the finiteness fold.
        let mut finite = true;
        for (value, &vr) in values.iter_mut().zip(vrs) {
            let a = REAL_ACCESS[RealSetters::row(vr)];
            let i = a.index as usize;
            *value = match a.target {
                RealAccess::INPUT => self.inputs[i],
                RealAccess::PARAMETER => self.parameters[i],
                RealAccess::OUTPUT => outputs[i],
                _ => return Err(not_of_type(vr, Access::Get)),
            };
            finite &= value.is_finite();
        }
        if !finite {
            return Err(self.non_finite_read("", vrs, values));
        }
        Ok(Status::Ok)
    }

    /// A read whose values include a non-finite output: every value is
    /// written; a Discard says the inputs are outside the model's domain.
    /// The layer returns it where the function may (Model Exchange's
    /// fmi2GetReal: the integrator retries with a smaller step) and as a
    /// warning elsewhere (`Failure::as_returned_by`).
    #[cold]
    #[inline(never)]
    pub(super) fn non_finite_read(&self, what: &str, vrs: &[u32], values: &[f64]) -> Failure {
        let (vr, value) = vrs
            .iter()
            .zip(values)
            .find(|(_, v)| !v.is_finite())
            .map_or((0, f64::NAN), |(vr, v)| (*vr, *v));
        Failure::discard(format!(
            "{what}{} = {value:?} is not finite: the inputs are outside the model's domain ({}); every requested value is written, the finite ones are valid",
            describe(vr),
            describe_inputs(&self.effective_inputs())
        ))
    }

    pub(super) fn read_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> CallResult {
        for &vr in vrs {
            let v = variable(vr)?;
            if !matches!(v.storage, Storage::Choice(_)) {
                return Err(TABLE.wrong_type(v, Access::Get));
            }
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            if let Storage::Choice(i) = VARIABLES[vr as usize].storage {
                *value = self.choice_codes()[i];
            }
        }
        Ok(Status::Ok)
    }

    #[inline(always)]
    pub(super) fn write_reals(&mut self, ctx: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        if let (Ok(vrs), Ok(values)) = (
            <&[u32; Inputs::COUNT]>::try_from(vrs),
            <&[f64; Inputs::COUNT]>::try_from(values),
        ) {
            // The usual call, all inputs in their order: fixed-size compares
            // without branches, then one copy.
            let block = &INPUT_BLOCK;
            let differs = (vrs.iter().zip(&block.value_references))
                .fold(0, |differs, (vr, input)| differs | (vr ^ input));
            if differs == 0 && block.accepts(values) {
                let replaced = self.theta();
                self.inputs = *values;
                self.theta_set(ctx.time, replaced);
                return Ok(Status::Ok);
            }
            // Another set of variables, or a rejected value: the general path.
        }
        let shape = &self.call_shape;
        if vrs.len() == shape.len && !ctx.phase.parameters_settable() {
            // The call made last time: its value references compared and
            // its values checked against contiguous ranges, then stored.
            // (Only calls of two or more values are remembered: a one-value
            // call costs no more on the general path.)
            let n = shape.len;
            let differs = (vrs.iter().zip(&shape.value_references[..n]))
                .fold(0, |differs, (vr, remembered)| differs | (vr ^ remembered));
            let accepted = (values.iter().zip(&shape.min[..n]).zip(&shape.max[..n]))
                .fold(true, |ok, ((value, min), max)| {
                    ok & (min <= value) & (value <= max)
                });
            if accepted & (differs == 0) {
                let replaced = self.theta();
                if shape.run_count <= RUNS_CAPACITY {
                    for &(slot, first, len) in &shape.runs[..shape.run_count] {
                        let (slot, first, len) = (slot as usize, first as usize, len as usize);
                        self.inputs[slot..slot + len].copy_from_slice(&values[first..first + len]);
                    }
                } else {
                    for (&slot, &value) in shape.slot[..n].iter().zip(values) {
                        self.inputs[slot as usize] = value;
                    }
                }
                self.inputs_written(ctx, vrs, replaced);
                return Ok(Status::Ok);
            }
        }
        self.write_any_reals(ctx, vrs, values)?;
        if !ctx.phase.parameters_settable() {
            self.call_shape.remember(vrs);
        }
        Ok(Status::Ok)
    }

    /// fmi2SetReal of any other set of variables, in two passes over the
    /// call: every value is checked (two compares against its variable's
    /// range in this phase, without a branch per value), then, if all are
    /// accepted, stored. A rejected call changes nothing, and nothing of
    /// the instance is copied.
    #[inline(always)]
    fn write_any_reals(&mut self, ctx: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        let setters = setters(ctx);
        let accepted = (vrs.iter().zip(values))
            .fold(true, |ok, (&vr, &value)| ok & setters.accepts(vr, value));
        if !accepted {
            return Err(self.rejected_reals(ctx, vrs, values));
        }
        let replaced = self.theta();
        for (&vr, &value) in vrs.iter().zip(values) {
            let slot = setters.slot[RealSetters::row(vr)] as usize;
            match self.inputs.get_mut(slot) {
                Some(input) => *input = value,
                None => self.parameters[slot - Inputs::COUNT] = value,
            }
        }
        self.inputs_written(ctx, vrs, replaced);
        Ok(Status::Ok)
    }

    /// After an accepted fmi2SetReal of `vrs` (θ was `replaced`): in the
    /// `differentiate` mode a call that sets θ1 or θ2 makes a sample (the
    /// outputs' staleness is the layer's).
    #[inline(always)]
    fn inputs_written(&mut self, ctx: &Context, vrs: &[u32], replaced: [f64; 2]) {
        if self.derivative_source == DerivativeSource::Differentiate {
            self.theta_written(ctx.time, vrs, replaced);
        }
    }

    /// In the `differentiate` mode, a call that sets θ1 or θ2 makes a sample.
    #[inline(never)]
    fn theta_written(&mut self, now: f64, vrs: &[u32], replaced: [f64; 2]) {
        let sets_theta = vrs.iter().any(|&vr| {
            variables::by_value_reference(vr).is_some_and(
                |v| matches!(v.storage, Storage::Input(i) if i == THETA1 || i == THETA2),
            )
        });
        if sets_theta {
            self.theta_set(now, replaced);
        }
    }

    /// The first value of a rejected fmi2SetReal call, and why.
    #[cold]
    #[inline(never)]
    fn rejected_reals(&self, ctx: &Context, vrs: &[u32], values: &[f64]) -> Failure {
        let setters = setters(ctx);
        let (&vr, &value) = vrs
            .iter()
            .zip(values)
            .find(|&(&vr, &value)| !setters.accepts(vr, value))
            .expect("a rejected call has a value its phase does not accept");
        self.rejected_real(ctx, vr, value)
    }

    /// Why fmi2SetReal rejects `value` for `vr`, in the layer's words.
    #[cold]
    #[inline(never)]
    fn rejected_real(&self, ctx: &Context, vr: u32, value: f64) -> Failure {
        let v = match variable(vr) {
            Ok(v) => v,
            Err(failure) => return failure,
        };
        if v.real().is_none() {
            return TABLE.wrong_type(v, Access::Set);
        }
        if let Err(failure) = TABLE.settable(v, ctx.phase) {
            return failure;
        }
        TABLE.rejected_real(v, value, self.stored_real(v))
    }

    fn stored_real(&self, v: &Variable) -> f64 {
        match v.storage {
            Storage::Input(i) => self.inputs[i],
            Storage::Parameter(i) => self.parameters[i],
            _ => f64::NAN,
        }
    }

    pub(super) fn write_integers(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        values: &[i32],
    ) -> CallResult {
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = variable(vr)?;
            let Kind::Choice { .. } = v.kind else {
                return Err(TABLE.wrong_type(v, Access::Set));
            };
            TABLE.settable(v, ctx.phase)?;
            if v.storage == Storage::Choice(DERIVATIVE_SOURCE)
                && let Some(why) = DerivativeSource::from_item(value)
                    .and_then(|source| derivative_source::source_unavailable(ctx, source))
            {
                return Err(Failure::error(format!(
                    "{why}; derivative_source keeps {}",
                    self.derivative_source as i32
                )));
            }
            if !TABLE.choice_type(v).is_some_and(|codes| codes.has(value)) {
                return Err(TABLE.not_a_code(v, value));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let Storage::Choice(i) = VARIABLES[vr as usize].storage else {
                unreachable!("checked above: choice parameters only")
            };
            let set = self.set_choice(i, value);
            debug_assert!(set, "checked above: a code of the parameter");
        }
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::KneeVariable;
    use fmi_layer::instance::InterfaceType;

    fn ctx(interface: InterfaceType, phase: Phase) -> Context {
        Context {
            interface,
            version: fmi_layer::model::FmiVersion::Fmi2,
            phase,
            time: 0.0,
            early_return_allowed: false,
            event_mode_used: false,
        }
    }

    #[test]
    fn the_usual_call_and_the_general_path_store_the_same() {
        let c = ctx(InterfaceType::CoSimulation, Phase::Running);
        let vrs = INPUT_BLOCK.value_references;
        let values: [f64; Inputs::COUNT] = std::array::from_fn(|i| 0.1 * i as f64 + 0.05);
        let mut fast = Knee::new();
        fast.write_reals(&c, &vrs, &values).unwrap();
        let mut general = Knee::new();
        for (vr, value) in vrs.iter().zip(values) {
            general.write_reals(&c, &[*vr], &[value]).unwrap();
        }
        assert_eq!(fast.inputs, general.inputs);
        assert_eq!(fast.inputs, values);
    }

    #[test]
    fn a_refused_value_names_the_variable_and_changes_nothing() {
        let c = ctx(InterfaceType::CoSimulation, Phase::Running);
        let mut knee = Knee::new();
        let beta2 = variables::by_name("beta2").unwrap().value_reference();
        let theta1 = variables::by_name("theta1").unwrap().value_reference();
        let before = knee;
        let failure = knee
            .write_reals(&c, &[theta1, beta2], &[0.5, -1.0])
            .unwrap_err();
        assert!(
            failure.message.contains("beta2 = -1.0"),
            "{}",
            failure.message
        );
        assert_eq!(knee, before);
        // a parameter after initialization
        let m2 = variables::by_name("m2").unwrap().value_reference();
        let failure = knee.write_reals(&c, &[m2], &[3.0]).unwrap_err();
        assert!(failure.message.contains("fixed parameter"));
    }

    #[test]
    fn model_exchange_refuses_the_co_simulation_sources_when_set() {
        let c = ctx(InterfaceType::ModelExchange, Phase::Initialization);
        let mut knee = Knee::new();
        let source = variables::by_name("derivative_source")
            .unwrap()
            .value_reference();
        let failure = knee.write_integers(&c, &[source], &[3]).unwrap_err();
        assert!(failure.message.contains("Co-Simulation only"));
        assert_eq!(knee.derivative_source, DerivativeSource::Inputs);
        let cs = ctx(InterfaceType::CoSimulation, Phase::Initialization);
        knee.write_integers(&cs, &[source], &[3]).unwrap();
        assert_eq!(knee.derivative_source, DerivativeSource::Differentiate);
    }
}
