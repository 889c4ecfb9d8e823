//! fmi2Get/Set of the knee's variables through the variable table
//! ([`crate::variables`]): compile-time tables for the reals, one copy for
//! the master's usual call (all inputs in their order), the master's last
//! call remembered for the next ([`CallShape`]), two branch-free passes for
//! any other, and a message naming the variable, the value and the reason
//! for every refusal.

use super::{Knee, derivative_source};
use crate::fmi::instance::{CallResult, Failure, Function, InterfaceType, Status};
use crate::fmi::model::Context;
use crate::model::Inputs;
use crate::model::input_index::{THETA1, THETA2};
use crate::variables::{
    self, CHOICES, Causality, DERIVATIVE_SOURCE, DerivativeSource, Kind, REAL_ACCESS, REAL_SETTERS,
    RealAccess, RealSetters, Storage, VARIABLES, Variability, Variable,
};

/// "name (value reference n)".
pub(super) fn describe(vr: u32) -> String {
    match variables::by_value_reference(vr) {
        Some(v) => format!("{} (value reference {vr})", v.name),
        None => format!("value reference {vr}"),
    }
}

#[cold]
pub(super) fn unknown(f: Function, vr: u32) -> Failure {
    Failure::error(format!(
        "{}: unknown value reference {vr} (this FMU has value references 0 to {})",
        f.name(),
        VARIABLES.len() - 1
    ))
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
        let setters = &REAL_SETTERS[variables::INITIALIZED];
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

/// What fmi2GetReal reads where no output was asked for.
static NOT_COMPUTED: [f64; crate::Outputs::COUNT] = [f64::NAN; crate::Outputs::COUNT];

/// fmi2GetReal of a value reference that is not a Real variable.
#[cold]
#[inline(never)]
fn not_real(f: Function, vr: u32) -> Failure {
    match variables::by_value_reference(vr) {
        Some(v) => wrong_type(f, v, "fmi2GetInteger"),
        None => unknown(f, vr),
    }
}

pub(super) fn variable(f: Function, vr: u32) -> CallResult<&'static Variable> {
    variables::by_value_reference(vr).ok_or_else(|| unknown(f, vr))
}

fn wrong_type(f: Function, v: &Variable, use_instead: &str) -> Failure {
    let kind = match v.kind {
        Kind::Real(_) => "a Real",
        Kind::Choice { .. } => "an Integer",
    };
    Failure::error(format!(
        "{}: {} is {kind} variable: use {use_instead}",
        f.name(),
        describe(v.value_reference())
    ))
}

pub(super) fn describe_inputs(x: &Inputs) -> String {
    Inputs::NAMES
        .iter()
        .zip(x.to_array())
        .map(|(n, v)| format!("{n} = {v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// fmi2GetBoolean, fmi2SetBoolean, fmi2GetString, fmi2SetString: this FMU
/// has no such variables, so only the empty call succeeds.
pub(super) fn no_variables_of_type(f: Function, vrs: &[u32]) -> CallResult {
    match vrs.first() {
        None => Ok(Status::Ok),
        Some(&vr) => {
            let v = variable(f, vr)?;
            let right = if v.real().is_some() {
                "fmi2GetReal/fmi2SetReal"
            } else {
                "fmi2GetInteger/fmi2SetInteger"
            };
            Err(wrong_type(f, v, right))
        }
    }
}

/// fmi2SetReal's tables for the instance's phase.
#[inline(always)]
fn setters(ctx: &Context) -> &'static RealSetters {
    if ctx.state.before_initialized() {
        &REAL_SETTERS[variables::BEFORE_INITIALIZED]
    } else {
        &REAL_SETTERS[variables::INITIALIZED]
    }
}

impl Knee {
    /// Computes and caches the outputs of the current inputs (in
    /// Initialization Mode with the parameters as set so far). They may be
    /// non-finite: each read says so for the outputs it asks for.
    #[inline(never)]
    fn compute_outputs(&mut self, ctx: &Context, f: Function) -> CallResult<()> {
        if ctx.state == crate::fmi::instance::ModelState::InitializationMode {
            self.refresh_params_for_initialization(f)?;
        }
        let x = self.effective_inputs();
        self.outputs = Some(self.evaluate(&x).to_array());
        Ok(())
    }

    #[inline(always)]
    pub(super) fn read_reals(
        &mut self,
        ctx: &Context,
        vrs: &[u32],
        values: &mut [f64],
    ) -> CallResult {
        let f = Function::GetReal;
        // Outputs are computed (once) when they are asked for and the inputs
        // changed since they were (Model Exchange, or fmi2SetReal after a step).
        let wants_output = |vr: u32| REAL_ACCESS[RealSetters::row(vr)].target == RealAccess::OUTPUT;
        if self.outputs.is_none() && vrs.iter().any(|&vr| wants_output(vr)) {
            self.compute_outputs(ctx, f)?;
        }
        let outputs = self.outputs.as_ref().unwrap_or(&NOT_COMPUTED);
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
                _ => return Err(not_real(f, vr)),
            };
            finite &= value.is_finite();
        }
        if !finite {
            return Err(self.non_finite_read(ctx, f, "", vrs, values));
        }
        Ok(Status::Ok)
    }

    /// A read whose values include a non-finite output: every value is
    /// written; the status says the inputs are outside the model's domain.
    /// fmi2GetReal in Model Exchange returns fmi2Discard (the standard's case
    /// of a function outside its domain: the integrator retries with a
    /// smaller step). Everything else returns fmi2Warning: FMI 2.0.4 section
    /// 2.1.3 lists the functions that may return fmi2Discard, and
    /// fmi2GetDirectionalDerivative is not among them; in Co-Simulation it
    /// leaves fmi2Discard to fmi2DoStep, which discards the step.
    #[cold]
    #[inline(never)]
    pub(super) fn non_finite_read(
        &self,
        ctx: &Context,
        f: Function,
        what: &str,
        vrs: &[u32],
        values: &[f64],
    ) -> Failure {
        let (vr, value) = vrs
            .iter()
            .zip(values)
            .find(|(_, v)| !v.is_finite())
            .map_or((0, f64::NAN), |(vr, v)| (*vr, *v));
        let message = format!(
            "{}: {what}{} = {value:?} is not finite: the inputs are outside the model's domain ({}); every requested value is written, the finite ones are valid",
            f.name(),
            describe(vr),
            describe_inputs(&self.effective_inputs())
        );
        match (ctx.interface, f) {
            (InterfaceType::ModelExchange, Function::GetReal) => Failure::discard(message),
            _ => Failure::warning(message),
        }
    }

    pub(super) fn read_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> CallResult {
        let f = Function::GetInteger;
        for &vr in vrs {
            let v = variable(f, vr)?;
            if !matches!(v.storage, Storage::Choice(_)) {
                return Err(wrong_type(f, v, "fmi2GetReal"));
            }
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            if let Storage::Choice(i) = VARIABLES[vr as usize].storage {
                *value = self.choice_codes()[i];
            }
        }
        Ok(Status::Ok)
    }

    /// Why a variable cannot be set now, if it cannot.
    fn settable(ctx: &Context, f: Function, v: &Variable) -> CallResult<()> {
        let state = ctx.state;
        match v.causality {
            Causality::Output => Err(Failure::error(format!(
                "{}: {} is an output: it is computed by the FMU and cannot be set",
                f.name(),
                v.name
            ))),
            Causality::Parameter => {
                debug_assert_eq!(v.variability, Variability::Fixed);
                if state.before_initialized() {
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

    #[inline(always)]
    pub(super) fn write_reals(&mut self, ctx: &Context, vrs: &[u32], values: &[f64]) -> CallResult {
        if let (Ok(vrs), Ok(values)) = (
            <&[u32; Inputs::COUNT]>::try_from(vrs),
            <&[f64; Inputs::COUNT]>::try_from(values),
        ) {
            // The usual call, all inputs in their order: fixed-size compares
            // without branches, then one copy.
            let block = &variables::INPUT_BLOCK;
            let differs = (vrs.iter().zip(&block.value_references))
                .fold(0, |differs, (vr, input)| differs | (vr ^ input));
            if differs == 0 && block.accepts(values) {
                let replaced = self.theta();
                self.inputs = *values;
                self.outputs = None;
                self.theta_set(ctx.time, replaced);
                return Ok(Status::Ok);
            }
            // Another set of variables, or a rejected value: the general path.
        }
        let shape = &self.call_shape;
        if vrs.len() == shape.len && !ctx.state.before_initialized() {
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
        if !ctx.state.before_initialized() {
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

    /// After an accepted fmi2SetReal of `vrs` (θ was `replaced`): the outputs
    /// are stale, and in the `differentiate` mode a call that sets θ1 or θ2
    /// makes a sample.
    #[inline(always)]
    fn inputs_written(&mut self, ctx: &Context, vrs: &[u32], replaced: [f64; 2]) {
        if !vrs.is_empty() {
            self.outputs = None;
        }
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

    /// Why fmi2SetReal rejects `value` for `vr`.
    #[cold]
    #[inline(never)]
    fn rejected_real(&self, ctx: &Context, vr: u32, value: f64) -> Failure {
        let f = Function::SetReal;
        let v = match variable(f, vr) {
            Ok(v) => v,
            Err(failure) => return failure,
        };
        let Some(r) = v.real() else {
            return wrong_type(f, v, "fmi2SetInteger");
        };
        if let Err(failure) = Self::settable(ctx, f, v) {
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
            "{}: {} = {value:?} {} rejected: outside {}; {} keeps {:?}",
            f.name(),
            v.name,
            r.unit,
            r.range(),
            v.name,
            self.stored_real(v)
        ))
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
        let f = Function::SetInteger;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = variable(f, vr)?;
            let Kind::Choice { type_index, .. } = v.kind else {
                return Err(wrong_type(f, v, "fmi2SetReal"));
            };
            Self::settable(ctx, f, v)?;
            let items = CHOICES[type_index].items;
            if v.storage == Storage::Choice(DERIVATIVE_SOURCE)
                && let Some(why) = DerivativeSource::from_item(value)
                    .and_then(|source| derivative_source::source_unavailable(ctx.interface, source))
            {
                return Err(Failure::error(format!(
                    "{}: {why}; derivative_source keeps {}",
                    f.name(),
                    self.derivative_source as i32
                )));
            }
            if value < 1 || value as usize > items.len() {
                let list: Vec<String> = items
                    .iter()
                    .enumerate()
                    .map(|(i, (name, _))| format!("{} = {name}", i + 1))
                    .collect();
                return Err(Failure::error(format!(
                    "{}: {} = {value} rejected: not a code of {} ({})",
                    f.name(),
                    v.name,
                    CHOICES[type_index].name,
                    list.join(", ")
                )));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let Storage::Choice(i) = VARIABLES[vr as usize].storage else {
                unreachable!("checked above: choice parameters only")
            };
            let set = self.set_choice(i, value);
            debug_assert!(set, "checked above: a code of the parameter");
        }
        if !vrs.is_empty() {
            self.outputs = None;
        }
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::instance::ModelState;

    fn ctx(interface: InterfaceType, state: ModelState) -> Context {
        Context {
            interface,
            state,
            time: 0.0,
        }
    }

    #[test]
    fn the_usual_call_and_the_general_path_store_the_same() {
        let c = ctx(InterfaceType::CoSimulation, ModelState::StepComplete);
        let vrs = variables::INPUT_BLOCK.value_references;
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
        let c = ctx(InterfaceType::CoSimulation, ModelState::StepComplete);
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
        let c = ctx(InterfaceType::ModelExchange, ModelState::InitializationMode);
        let mut knee = Knee::new();
        let source = variables::by_name("derivative_source")
            .unwrap()
            .value_reference();
        let failure = knee.write_integers(&c, &[source], &[3]).unwrap_err();
        assert!(failure.message.contains("Co-Simulation only"));
        assert_eq!(knee.derivative_source, DerivativeSource::Inputs);
        let cs = ctx(InterfaceType::CoSimulation, ModelState::InitializationMode);
        knee.write_integers(&cs, &[source], &[3]).unwrap();
        assert_eq!(knee.derivative_source, DerivativeSource::Differentiate);
    }
}
