//! `tune_loop`: the closed loop's tuning (`knee analyze --loop --tune`)
//! for Python, over one trial or many, the GIL released while it runs (so
//! that Dask's threads and processes run tunings side by side).

use crate::error::knee_error;
use crate::params::Params;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use transfemoral_knee::closed_loop::{FitWindow, LoopKnee, LoopTrial, run, score, tune};
use transfemoral_knee::playback::Record;

/// One trial as Python gives it.
struct TrialSpec {
    record: Record,
    start: f64,
    fitted: (f64, f64),
    judged: (f64, f64),
    params: transfemoral_knee::Params,
    body_mass: Option<f64>,
    force: bool,
}

fn spec(item: &Bound<'_, PyAny>) -> PyResult<TrialSpec> {
    let d = item.cast::<PyDict>()?;
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?.ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "a trial needs {key:?} (record, start, fitted, judged, params, body_mass, force)"
            ))
        })
    };
    let path: PathBuf = get("record")?.extract()?;
    let record = Record::read(&path).map_err(crate::error::KneeError::new_err)?;
    let params: PyRef<'_, Params> = get("params")?.extract()?;
    Ok(TrialSpec {
        record,
        start: get("start")?.extract()?,
        fitted: get("fitted")?.extract()?,
        judged: get("judged")?.extract()?,
        params: params.inner,
        body_mass: get("body_mass")?.extract()?,
        force: get("force")?.extract()?,
    })
}

/// tune_loop(trials, max_evaluations=200, step=0.001): one fit of the
/// phase-based mode over every trial's fitted window (a list of dicts:
/// record, the path of a CSV GaitPlayback plays; start, the first heel
/// strike, s; fitted and judged, (from, to) windows; params, a Params of
/// the subject's segments; body_mass, kg or None; force, whether the
/// record's force drives the plant). Returns a dict: parameters (name →
/// value), start_rmse_deg and rmse_deg (the objective, the mean over the
/// trials), evaluations, and per trial rmse_fitted_deg and
/// rmse_judged_deg.
#[pyfunction]
#[pyo3(signature = (trials, max_evaluations = 200, step = 1e-3))]
pub(crate) fn tune_loop<'py>(
    py: Python<'py>,
    trials: &Bound<'py, PyList>,
    max_evaluations: usize,
    step: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let specs: Vec<TrialSpec> = trials.iter().map(|t| spec(&t)).collect::<PyResult<_>>()?;
    fn loop_trial(s: &TrialSpec, end: f64) -> LoopTrial<'_> {
        LoopTrial {
            record: &s.record,
            start: s.start,
            end,
            params: Some(&s.params),
            body_mass: s.body_mass,
            force: s.force,
        }
    }
    let result = py.detach(|| {
        let windows: Vec<FitWindow> = specs
            .iter()
            .map(|s| FitWindow {
                trial: loop_trial(s, s.fitted.1),
                from: s.fitted.0,
                to: s.fitted.1,
            })
            .collect();
        let fit = tune(&windows, step, max_evaluations)?;
        let knee = LoopKnee::Controlled {
            mode: 1,
            parameters: fit.parameters.clone(),
        };
        let mut scores = Vec::new();
        for s in &specs {
            let rows = run(&loop_trial(s, s.fitted.1.max(s.judged.1)), &knee, step)?;
            scores.push((
                score(&s.record, &rows, s.fitted.0, s.fitted.1).rmse,
                score(&s.record, &rows, s.judged.0, s.judged.1).rmse,
            ));
        }
        Ok::<_, transfemoral_knee::closed_loop::LoopError>((fit, scores))
    });
    let (fit, scores) = result.map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    let parameters = PyDict::new(py);
    for (name, value) in &fit.parameters {
        parameters.set_item(name, value)?;
    }
    d.set_item("parameters", parameters)?;
    d.set_item("start_rmse_deg", fit.start_rmse.to_degrees())?;
    d.set_item("rmse_deg", fit.rmse.to_degrees())?;
    d.set_item("evaluations", fit.evaluations)?;
    let per_trial = PyList::empty(py);
    for (fitted, judged) in scores {
        let t = PyDict::new(py);
        t.set_item("rmse_fitted_deg", fitted.to_degrees())?;
        t.set_item("rmse_judged_deg", judged.to_degrees())?;
        per_trial.append(t)?;
    }
    d.set_item("trials", per_trial)?;
    Ok(d)
}
