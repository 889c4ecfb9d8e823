//! `tune_loop`: the closed loop's tuning (`knee analyze --loop --tune`)
//! for Python, over one trial or many, the GIL released while it runs (so
//! that Dask's threads and processes run tunings side by side). The split
//! of the strides, the fit and the judging are the library's
//! ([`tune_and_judge`]), the CLI's own.

use crate::error::{KneeError, knee_error};
use crate::params::Params;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use transfemoral_knee::closed_loop::{
    LoopTrial, StrideSplit, TUNING_EVALUATIONS, tune_and_judge, tuning_method,
};
use transfemoral_knee::playback::Record;

/// One trial as Python gives it.
struct TrialSpec {
    record: Record,
    split: StrideSplit,
    start: f64,
    params: transfemoral_knee::Params,
    body_mass: Option<f64>,
    force: bool,
}

impl TrialSpec {
    fn loop_trial(&self) -> LoopTrial<'_> {
        LoopTrial {
            record: &self.record,
            start: self.start,
            end: self.start,
            params: Some(&self.params),
            body_mass: self.body_mass,
            force: self.force,
        }
    }
}

fn spec(item: &Bound<'_, PyAny>) -> PyResult<TrialSpec> {
    let d = item.cast::<PyDict>()?;
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?.ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "a trial needs {key:?} (record, strides, params, body_mass, force)"
            ))
        })
    };
    let path: PathBuf = get("record")?.extract()?;
    let record = Record::read(&path).map_err(KneeError::new_err)?;
    let strides: Vec<(f64, f64)> = get("strides")?.extract()?;
    let split = StrideSplit::of(&strides).ok_or_else(|| {
        KneeError::new_err(format!(
            "{}: no complete stride (heel strike to the next): analyze a longer trial or window",
            path.display()
        ))
    })?;
    let params: PyRef<'_, Params> = get("params")?.extract()?;
    Ok(TrialSpec {
        record,
        start: strides[0].0,
        split,
        params: params.inner,
        body_mass: get("body_mass")?.extract()?,
        force: get("force")?.extract()?,
    })
}

fn windows<'py>(py: Python<'py>, strides: &[(f64, f64)]) -> PyResult<Bound<'py, PyAny>> {
    Ok((strides[0].0, strides[strides.len() - 1].1)
        .into_pyobject(py)?
        .into_any())
}

/// tune_loop(trials, max_evaluations=200, step=0.001): one fit of the
/// phase-based mode over every trial's fitted strides (a list of dicts:
/// record, the path of a CSV GaitPlayback plays; strides, its complete
/// strides as (heel strike, next heel strike), s; params, a Params of the
/// subject's segments; body_mass, kg or None; force, whether the record's
/// force drives the plant). Returns a dict: method, parameters (name →
/// value), start_rmse_deg and rmse_deg (the objective, the mean over the
/// trials), evaluations, and per trial its fitted and judged windows,
/// judged_is_fitted, rmse_fitted_deg and rmse_judged_deg.
#[pyfunction]
#[pyo3(signature = (trials, max_evaluations = TUNING_EVALUATIONS, step = 1e-3))]
pub(crate) fn tune_loop<'py>(
    py: Python<'py>,
    trials: &Bound<'py, PyList>,
    max_evaluations: usize,
    step: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let specs: Vec<TrialSpec> = trials.iter().map(|t| spec(&t)).collect::<PyResult<_>>()?;
    let result = py.detach(|| {
        let trials: Vec<(LoopTrial, &StrideSplit)> =
            specs.iter().map(|s| (s.loop_trial(), &s.split)).collect();
        tune_and_judge(&trials, step, max_evaluations)
    });
    let (fit, judged) = result.map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("method", tuning_method(step, max_evaluations))?;
    let parameters = PyDict::new(py);
    for (name, value) in &fit.parameters {
        parameters.set_item(name, value)?;
    }
    d.set_item("parameters", parameters)?;
    d.set_item("start_rmse_deg", fit.start_rmse.to_degrees())?;
    d.set_item("rmse_deg", fit.rmse.to_degrees())?;
    d.set_item("evaluations", fit.evaluations)?;
    let per_trial = PyList::empty(py);
    for (s, scores) in specs.iter().zip(judged) {
        let t = PyDict::new(py);
        t.set_item("fitted", windows(py, &s.split.fitted)?)?;
        t.set_item("judged", windows(py, &s.split.judged)?)?;
        t.set_item("judged_is_fitted", s.split.judged_is_fitted())?;
        t.set_item("rmse_fitted_deg", scores.fitted.rmse.to_degrees())?;
        t.set_item("rmse_judged_deg", scores.judged.rmse.to_degrees())?;
        per_trial.append(t)?;
    }
    d.set_item("trials", per_trial)?;
    Ok(d)
}
