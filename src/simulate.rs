//! Any of the FMUs' models run natively in Co-Simulation: the model the
//! FMU's library holds, stepped through the FMI layer's instance in Rust
//! (no FFI, no importer), with its inputs from sampled signals and its
//! start values set by name. This is the exporter's own simulation of an
//! FMU: the reference of the FMI cross-check results
//! (examples/cross_check.py) and `knee simulate`.
//!
//! The exchange at each communication point t_k = start + k h is a
//! master's with the cross-check rules (and FMPy's defaults): the inputs
//! at t_k, linear between the signals' samples and held outside them, set
//! before the step from t_k; the outputs read after it, as the row of
//! t_(k+1). The first row is the outputs after initialization.

use crate::controller_fmu::KneeController;
use crate::fmi::instance::{Instance, InterfaceType};
use crate::fmi::model::Model;
use crate::fmi::variables::{Causality, Kind};
use crate::free_leg_fmu::FreeLegInstance;
use crate::knee_fmu::Knee;
use crate::leg_fmu::Leg;
use crate::playback::fmu::GaitPlayback;
use std::path::Path;

/// The models of the FMUs, by their model identifiers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuModel {
    TransfemoralKnee,
    GaitPlayback,
    TransfemoralLeg,
    TransfemoralFreeLeg,
    KneeController,
}

impl FmuModel {
    pub const ALL: [FmuModel; 5] = [
        FmuModel::TransfemoralKnee,
        FmuModel::GaitPlayback,
        FmuModel::TransfemoralLeg,
        FmuModel::TransfemoralFreeLeg,
        FmuModel::KneeController,
    ];

    /// The model identifier (the FMU's file name without `.fmu`).
    pub fn identifier(self) -> &'static str {
        match self {
            FmuModel::TransfemoralKnee => "TransfemoralKnee",
            FmuModel::GaitPlayback => "GaitPlayback",
            FmuModel::TransfemoralLeg => "TransfemoralLeg",
            FmuModel::TransfemoralFreeLeg => "TransfemoralFreeLeg",
            FmuModel::KneeController => "KneeController",
        }
    }
}

/// The communication points: from `start` to `stop` by `step` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// Sampled input signals: `time` ascending, one column per input.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Signals {
    pub time: Vec<f64>,
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Signals {
    /// A column's value at `t`: linear between samples, held outside them.
    fn at(&self, column: &[f64], t: f64) -> f64 {
        let time = &self.time;
        let after = time.partition_point(|&s| s <= t);
        if after == 0 {
            return column[0];
        }
        if after == time.len() {
            return column[time.len() - 1];
        }
        let (t0, t1) = (time[after - 1], time[after]);
        let (v0, v1) = (column[after - 1], column[after]);
        if t == t0 {
            v0
        } else {
            v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        }
    }
}

/// A start value to set by name before initialization.
#[derive(Debug, Clone, PartialEq)]
pub enum StartValue {
    Number(f64),
    Text(String),
}

/// The outputs at the communication points: `names` after the time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub names: Vec<String>,
    /// Per row the time, then the values in the order of `names`
    /// (Integer outputs as numbers).
    pub rows: Vec<Vec<f64>>,
}

/// Why a run could not be made: the variable, the value and what to pass.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SimulateError(String);

impl From<crate::fmi::status::Failure> for SimulateError {
    fn from(f: crate::fmi::status::Failure) -> Self {
        SimulateError(f.message)
    }
}

/// Runs `model` over `experiment`: its resources folder where it reads one
/// (GaitPlayback), `start_values` set before initialization, `inputs`
/// played into its inputs, `outputs` (empty: every output) read at each
/// communication point.
pub fn simulate(
    model: FmuModel,
    resources: Option<&Path>,
    start_values: &[(String, StartValue)],
    inputs: &Signals,
    outputs: &[String],
    experiment: Experiment,
) -> Result<Trajectory, SimulateError> {
    let run = Run {
        model: model.identifier(),
        resources,
        start_values,
        inputs,
        outputs,
        experiment,
    };
    match model {
        FmuModel::TransfemoralKnee => run.of::<Knee>(),
        FmuModel::GaitPlayback => run.of::<GaitPlayback>(),
        FmuModel::TransfemoralLeg => run.of::<Leg>(),
        FmuModel::TransfemoralFreeLeg => run.of::<FreeLegInstance>(),
        FmuModel::KneeController => run.of::<KneeController>(),
    }
}

struct Run<'a> {
    model: &'static str,
    resources: Option<&'a Path>,
    start_values: &'a [(String, StartValue)],
    inputs: &'a Signals,
    outputs: &'a [String],
    experiment: Experiment,
}

/// A variable of the run: its value reference and whether an Integer.
#[derive(Debug, Clone, Copy)]
struct Slot {
    vr: u32,
    integer: bool,
}

impl Run<'_> {
    fn of<M: Model>(&self) -> Result<Trajectory, SimulateError> {
        let Experiment { start, stop, step } = self.experiment;
        if !(start.is_finite() && stop.is_finite() && stop >= start) {
            return Err(SimulateError(format!(
                "the experiment runs from {start} s to {stop} s: pass a finite start and a \
                 stop time not before it"
            )));
        }
        if !(step.is_finite() && step > 0.0) {
            return Err(SimulateError(format!(
                "step {step} s: pass a positive communication step"
            )));
        }
        let inputs = self.input_slots::<M>()?;
        let names: Vec<String> = if self.outputs.is_empty() {
            M::VARIABLES
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .map(|v| v.name.to_owned())
                .collect()
        } else {
            self.outputs.to_vec()
        };
        let outputs = names
            .iter()
            .map(|n| self.slot::<M>(n, "output", |c| c == Causality::Output))
            .collect::<Result<Vec<_>, _>>()?;

        let quiet = Box::new(|_, _: &str, _: &str| {});
        let mut instance: Instance<M> = Instance::with_resources(
            self.model,
            InterfaceType::CoSimulation,
            quiet,
            self.resources,
        )
        .map_err(|why| {
            SimulateError(format!(
                "{}: {why}: pass the folder (an unzipped FMU's resources/, or \
                 modelDescription/{}/resources in the source tree)",
                self.model, self.model
            ))
        })?;
        instance.setup_experiment(None, start, Some(stop))?;
        for (name, value) in self.start_values {
            self.set_start(&mut instance, name, value)?;
        }
        self.set_inputs(&mut instance, &inputs, start)?;
        instance.enter_initialization_mode()?;
        instance.exit_initialization_mode()?;

        // The last point within a millionth of a step of `stop` is `stop`.
        let steps = ((stop - start) / step * (1.0 + 1e-12) + 1e-6).floor() as usize;
        let mut rows = Vec::with_capacity(steps + 1);
        rows.push(Self::row(&mut instance, &outputs, start)?);
        for k in 0..steps {
            let now = start + k as f64 * step;
            self.set_inputs(&mut instance, &inputs, now)?;
            instance
                .do_step(now, step)
                .map_err(|f| SimulateError(format!("the step from {now} s: {}", f.message)))?;
            rows.push(Self::row(
                &mut instance,
                &outputs,
                start + (k + 1) as f64 * step,
            )?);
        }
        Ok(Trajectory { names, rows })
    }

    /// A variable of `M` by name, whose causality `wanted` accepts.
    fn slot<M: Model>(
        &self,
        name: &str,
        role: &str,
        wanted: impl Fn(Causality) -> bool,
    ) -> Result<Slot, SimulateError> {
        let table = M::VARIABLES;
        let of_role = || -> Vec<&str> {
            table
                .variables
                .iter()
                .filter(|v| wanted(v.causality) && !matches!(v.kind, Kind::String { .. }))
                .map(|v| v.name)
                .collect()
        };
        match table.by_name(name) {
            Some(v) if wanted(v.causality) && !matches!(v.kind, Kind::String { .. }) => Ok(Slot {
                vr: table.value_reference(v),
                integer: matches!(v.kind, Kind::Choice { .. }),
            }),
            _ => Err(SimulateError(format!(
                "{}: {name:?} is no {role} of the model; its {role}s are {}",
                self.model,
                of_role().join(", ")
            ))),
        }
    }

    fn input_slots<M: Model>(&self) -> Result<Vec<(Slot, &[f64])>, SimulateError> {
        if !self.inputs.columns.is_empty() {
            let time = &self.inputs.time;
            if time.is_empty() {
                return Err(SimulateError("the inputs have no rows".into()));
            }
            if let Some(i) = time.iter().position(|t| !t.is_finite()) {
                return Err(SimulateError(format!(
                    "the inputs' time at row {} is {}: pass finite times",
                    i + 2,
                    time[i]
                )));
            }
            if let Some(i) = time.windows(2).position(|w| w[1] < w[0]) {
                return Err(SimulateError(format!(
                    "the inputs' time goes back at row {} ({} s after {} s): pass ascending times",
                    i + 2,
                    time[i + 1],
                    time[i]
                )));
            }
        }
        self.inputs
            .columns
            .iter()
            .map(|(name, values)| {
                let slot = self.slot::<M>(name, "input", |c| c == Causality::Input)?;
                Ok((slot, values.as_slice()))
            })
            .collect()
    }

    fn set_inputs<M: Model>(
        &self,
        instance: &mut Instance<M>,
        inputs: &[(Slot, &[f64])],
        t: f64,
    ) -> Result<(), SimulateError> {
        for &(slot, column) in inputs {
            let value = self.inputs.at(column, t);
            if slot.integer {
                instance.set_integer(&[slot.vr], &[value.round() as i32])?;
            } else {
                instance.set_real(&[slot.vr], &[value])?;
            }
        }
        Ok(())
    }

    fn set_start<M: Model>(
        &self,
        instance: &mut Instance<M>,
        name: &str,
        value: &StartValue,
    ) -> Result<(), SimulateError> {
        let table = M::VARIABLES;
        let variable = table.by_name(name).ok_or_else(|| {
            let settable: Vec<&str> = table
                .variables
                .iter()
                .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
                .map(|v| v.name)
                .collect();
            SimulateError(format!(
                "{}: no variable {name:?}; its parameters and inputs are {}",
                self.model,
                settable.join(", ")
            ))
        })?;
        let vr = table.value_reference(variable);
        let wrong = |wanted: &str| {
            SimulateError(format!(
                "{}: {name} takes {wanted}, not {value:?}",
                self.model
            ))
        };
        match (&variable.kind, value) {
            (Kind::Real(_), StartValue::Number(x)) => {
                instance.set_real(&[vr], &[*x])?;
            }
            (Kind::Choice { .. }, StartValue::Number(x)) if x.fract() == 0.0 => {
                instance.set_integer(&[vr], &[*x as i32])?;
            }
            (Kind::Choice { .. }, _) => return Err(wrong("an integer code")),
            (Kind::String { .. }, StartValue::Text(text)) => {
                instance.set_string(&[vr], &[text.as_str()])?;
            }
            (Kind::String { .. }, StartValue::Number(x)) => {
                instance.set_string(&[vr], &[x.to_string().as_str()])?;
            }
            (Kind::Real(_), StartValue::Text(_)) => return Err(wrong("a number")),
        }
        Ok(())
    }

    fn row<M: Model>(
        instance: &mut Instance<M>,
        outputs: &[Slot],
        t: f64,
    ) -> Result<Vec<f64>, SimulateError> {
        let mut row = Vec::with_capacity(outputs.len() + 1);
        row.push(t);
        for slot in outputs {
            if slot.integer {
                let mut v = [0];
                instance.get_integer(&[slot.vr], &mut v)?;
                row.push(f64::from(v[0]));
            } else {
                let mut v = [0.0];
                instance.get_real(&[slot.vr], &mut v)?;
                row.push(v[0]);
            }
        }
        Ok(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_are_linear_between_samples_and_held_outside() {
        let s = Signals {
            time: vec![0.0, 1.0, 3.0],
            columns: vec![],
        };
        let c = [1.0, 3.0, 7.0];
        assert_eq!(s.at(&c, -1.0), 1.0);
        assert_eq!(s.at(&c, 0.5), 2.0);
        assert_eq!(s.at(&c, 1.0), 3.0);
        assert_eq!(s.at(&c, 2.0), 5.0);
        assert_eq!(s.at(&c, 4.0), 7.0);
    }

    #[test]
    fn a_name_that_is_no_input_is_refused_with_the_inputs() {
        let inputs = Signals {
            time: vec![0.0],
            columns: vec![("tau2".into(), vec![1.0])],
        };
        let e = simulate(
            FmuModel::TransfemoralKnee,
            None,
            &[],
            &inputs,
            &[],
            Experiment {
                start: 0.0,
                stop: 0.1,
                step: 0.01,
            },
        )
        .unwrap_err();
        assert!(e.0.contains("\"tau2\" is no input"), "{e}");
        assert!(e.0.contains("theta1, theta2"), "{e}");
    }

    #[test]
    fn the_playback_plays_its_record_at_the_points() {
        let t = simulate(
            FmuModel::GaitPlayback,
            Some(
                &Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("modelDescription/GaitPlayback/resources"),
            ),
            &[],
            &Signals::default(),
            &["theta1".into()],
            Experiment {
                start: 0.0,
                stop: 0.0286,
                step: 0.0143,
            },
        )
        .unwrap();
        assert_eq!(t.rows.len(), 3);
        // The record's first rows (resources/trial.csv).
        assert_eq!(t.rows[0][1], -0.12615045638691796);
        assert_eq!(t.rows[1][1], -0.07246259971714683);
    }
}
