//! `knee analyze --loop`: the trial's record in the closed loop, natively
//! (`transfemoral_knee::closed_loop`), as loop.csv and loop.json.

use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;
use transfemoral_knee::closed_loop::{
    Judged, LoopKnee, LoopRow, LoopTrial, Score, StrideSplit, TUNING_EVALUATIONS, Tuning,
    normal_floor, phases, recorded_knee, run, score, tune_and_judge, tuning_method,
};
use transfemoral_knee::lab::Analysis;
use transfemoral_knee::playback::Record;

/// The loop's communication step, s (a controller's rate).
const STEP: f64 = 1e-3;
/// The passive knee's damper, N·m·s/rad.
pub(super) const PASSIVE_BETA2: f64 = 1.5;

/// One knee's run, scored.
#[derive(Serialize)]
struct Run {
    knee: &'static str,
    /// Over the scored strides (those after the first; the one stride
    /// where only one is complete), in degrees.
    rmse_deg: f64,
    largest_difference_deg: f64,
    /// Where the largest difference is, as a fraction of the scored window.
    largest_at: f64,
    /// The phases the controller went through, per stride.
    phases_per_stride: Vec<Vec<i32>>,
}

#[derive(Serialize)]
struct Report {
    record: String,
    step: f64,
    body_mass: Option<f64>,
    force: bool,
    /// The strides looped (heel strike, next heel strike), and those
    /// scored.
    strides: Vec<(f64, f64)>,
    scored: Vec<(f64, f64)>,
    /// Winter's normal knee against the trial's per scored stride, at the
    /// best shift within ±10 % (degrees): the floor of an untuned tracker.
    normal_floor_deg: Vec<f64>,
    runs: Vec<Run>,
    /// With --tune: the fit and its errors.
    #[serde(skip_serializing_if = "Option::is_none")]
    tuned: Option<Tuned>,
}

/// The phase-based mode fitted to the trial (--tune).
#[derive(Serialize)]
struct Tuned {
    /// What was fitted and how.
    method: String,
    /// The strides fitted on, and those it is judged on (the others; the
    /// fitted one where the trial has one stride only: then the error is
    /// the fit's own, not a prediction).
    fitted: Vec<(f64, f64)>,
    judged: Vec<(f64, f64)>,
    fit: Tuning,
    /// The knee angle's RMSE on the fitted and on the judged strides, deg.
    rmse_fitted_deg: f64,
    rmse_judged_deg: f64,
    largest_judged_deg: f64,
    parameter_set: String,
}

/// The trial's complete strides (heel strike, next heel strike), or the
/// error that says how to get one.
pub(super) fn strides(analysis: &Analysis) -> Result<Vec<(f64, f64)>> {
    let strides: Vec<(f64, f64)> = analysis
        .trial
        .strides
        .iter()
        .map(|s| (s.heel_strike, s.next_heel_strike))
        .collect();
    if strides.is_empty() {
        let time = &analysis.trial.kinematics.time;
        bail!(
            "--loop needs a complete stride (heel strike to the next) and the trial from {:.3} to {:.3} s has none: pass a longer window (--start, --end) or trial, or take the events from the force (--events-from-force)",
            time[0],
            time[time.len() - 1]
        );
    }
    Ok(strides)
}

/// Runs the loop on the analysis's inputs.csv (read as GaitPlayback reads
/// its record) and writes loop.csv and loop.json into `out`.
pub(super) fn write(out: &Path, analysis: &Analysis, tuning: bool) -> Result<()> {
    let strides = strides(analysis)?;
    let inputs = out.join("inputs.csv");
    let record = Record::read(&inputs).map_err(anyhow::Error::msg)?;
    write_report(out, (&inputs, &record), &strides, analysis, tuning)
}

/// The loop's report (loop.csv, loop.svg, loop.json and, with `tuning`,
/// controller-tuned.ssv) in `out`, over `strides` of `record` (read from
/// the file `inputs`, which the report names).
pub(super) fn write_report(
    out: &Path,
    (inputs, record): (&Path, &Record),
    strides: &[(f64, f64)],
    analysis: &Analysis,
    tuning: bool,
) -> Result<()> {
    let strides = strides.to_vec();
    let (first, last) = (strides[0], strides[strides.len() - 1]);
    let trial = LoopTrial {
        record,
        start: first.0,
        end: last.1,
        params: Some(&analysis.params),
        body_mass: analysis.body_mass,
        force: analysis.trial.force.is_some(),
    };
    let scored: Vec<(f64, f64)> = if strides.len() > 1 {
        strides[1..].to_vec()
    } else {
        strides.clone()
    };
    let (from, to) = (scored[0].0, scored[scored.len() - 1].1);
    let (runs, results) = three_knees(&trial, &strides, (from, to))?;
    write_rows(out, record, &results)?;
    let tuned = if tuning {
        Some(tuned(out, &trial, &strides)?)
    } else {
        None
    };
    // The fit's own loop, drawn beside the defaults' (the figure of a
    // patient's tuning: where the fitted knee still leaves the record).
    let tuned_run = tuned
        .as_ref()
        .map(|fit| {
            let knee = LoopKnee::Controlled {
                mode: 1,
                parameters: fit.fit.parameters.clone(),
            };
            run(&trial, &knee, STEP).map(|rows| TunedRun { fit, rows })
        })
        .transpose()?;
    write_chart(
        out,
        analysis,
        record,
        (&runs, &results, tuned_run.as_ref()),
        &strides,
    )?;
    let report = Report {
        record: inputs.display().to_string(),
        step: STEP,
        body_mass: analysis.body_mass,
        force: trial.force,
        normal_floor_deg: scored
            .iter()
            .map(|&(a, b)| normal_floor(record, a, b, STEP).to_degrees())
            .collect(),
        strides,
        scored,
        runs,
        tuned,
    };
    let json = out.join("loop.json");
    std::fs::write(&json, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("cannot write {}", json.display()))?;
    for r in &report.runs {
        println!(
            "loop, {} knee: RMSE {:.2} deg against the trial's knee, largest {:.1} deg at {:.0} % (normal-gait floor {:.2} deg)",
            r.knee,
            r.rmse_deg,
            r.largest_difference_deg,
            100.0 * r.largest_at,
            report.normal_floor_deg.iter().copied().fold(0.0, f64::max)
        );
    }
    if let Some(t) = &report.tuned {
        println!(
            "loop, phase-based knee tuned on {} stride(s): RMSE {:.2} deg on them, {:.2} deg on {} ({})",
            t.fitted.len(),
            t.rmse_fitted_deg,
            t.rmse_judged_deg,
            if t.judged == t.fitted {
                "the same stride: the trial has one".to_owned()
            } else {
                format!("the other {}", t.judged.len())
            },
            t.fit
                .parameters
                .iter()
                .map(|(n, v)| format!("{n} = {v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        println!("wrote {}", t.parameter_set);
    }
    println!("wrote {}", out.join("loop.csv").display());
    println!("wrote {}", out.join("loop.svg").display());
    println!("wrote {}", json.display());
    Ok(())
}

/// The loop with the phase-based and the finite-state modes' defaults and
/// the passive knee, each scored over [from, to].
fn three_knees(
    trial: &LoopTrial,
    strides: &[(f64, f64)],
    (from, to): (f64, f64),
) -> Result<(Vec<Run>, Vec<Vec<LoopRow>>)> {
    let record = trial.record;
    let defaults = |mode| LoopKnee::Controlled {
        mode,
        parameters: Vec::new(),
    };
    let knees = [
        ("phase-based", defaults(1)),
        ("finite-state", defaults(2)),
        (
            "passive",
            LoopKnee::Passive {
                beta2: PASSIVE_BETA2,
            },
        ),
    ];
    let mut runs = Vec::new();
    let mut results: Vec<Vec<LoopRow>> = Vec::new();
    for (name, knee) in knees {
        let rows = run(trial, &knee, STEP)?;
        let Score {
            rmse,
            largest,
            largest_at,
        } = score(record, &rows, from, to);
        runs.push(Run {
            knee: name,
            rmse_deg: rmse.to_degrees(),
            largest_difference_deg: largest.to_degrees(),
            largest_at,
            phases_per_stride: match knee {
                LoopKnee::Controlled { .. } => {
                    strides.iter().map(|&(a, b)| phases(&rows, a, b)).collect()
                }
                LoopKnee::Passive { .. } => Vec::new(),
            },
        });
        results.push(rows);
    }
    Ok((runs, results))
}

/// loop.csv: per communication point the recorded knee, each run's knee,
/// the phase-based torque, phase and gait phase.
fn write_rows(out: &Path, record: &Record, results: &[Vec<LoopRow>]) -> Result<()> {
    let path = out.join("loop.csv");
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    w.write_record([
        "time",
        "recorded_knee",
        "knee_phase_based",
        "torque_phase_based",
        "phase",
        "gait_phase",
        "knee_finite_state",
        "knee_passive",
    ])?;
    for (i, r) in results[0].iter().enumerate() {
        w.write_record(
            [
                r.time,
                recorded_knee(record, r.time),
                r.knee_angle,
                r.knee_torque,
                f64::from(r.phase),
                r.gait_phase,
                results[1][i].knee_angle,
                results[2][i].knee_angle,
            ]
            .map(|v| format!("{v:?}")),
        )?;
    }
    w.flush()?;
    Ok(())
}

/// Fits the phase-based mode on the first stride (all but the last where
/// the trial has more than two: the first ones), judges it on the others,
/// and writes the fit as an SSP parameter set for the controller.
fn tuned(out: &Path, trial: &LoopTrial, strides: &[(f64, f64)]) -> Result<Tuned> {
    let split = StrideSplit::of(strides).expect("the loop has checked there is a stride");
    let (fit, judged) = tune_and_judge(&[(*trial, &split)], STEP, TUNING_EVALUATIONS)?;
    let path = out.join("controller-tuned.ssv");
    let mut values: Vec<(&str, f64)> = fit.parameters.clone();
    if let Some(mass) = trial.body_mass {
        values.push(("body_mass", mass));
    }
    std::fs::write(&path, parameter_set(&values))
        .with_context(|| format!("cannot write {}", path.display()))?;
    let Judged { fitted, judged } = judged[0];
    Ok(Tuned {
        method: tuning_method(STEP, TUNING_EVALUATIONS),
        fitted: split.fitted,
        judged: split.judged,
        rmse_fitted_deg: fitted.rmse.to_degrees(),
        rmse_judged_deg: judged.rmse.to_degrees(),
        largest_judged_deg: judged.largest.to_degrees(),
        fit,
        parameter_set: path.display().to_string(),
    })
}

/// An SSP 1.0 parameter set (.ssv) of Real values for KneeController, as
/// TransfemoralLegLoop.ssp's controller.ssv is bound: the names are the
/// controller's variables (ASCII), the values written to round-trip.
fn parameter_set(values: &[(&str, f64)]) -> String {
    let mut xml = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"controller-tuned\" description=\"KneeController's phase-based mode fitted to a trial by knee analyze --loop --tune\">\n  <ssv:Parameters>\n",
    );
    for (name, value) in values {
        xml += &format!(
            "    <ssv:Parameter name=\"{name}\">\n      <ssv:Real value=\"{value:?}\"/>\n    </ssv:Parameter>\n"
        );
    }
    xml += "  </ssv:Parameters>\n</ssv:ParameterSet>\n";
    xml
}

/// The fitted phase-based knee's own loop, for the chart.
struct TunedRun<'a> {
    fit: &'a Tuned,
    rows: Vec<LoopRow>,
}

/// loop.svg: the trial's knee and each run's (with --tune, the fitted
/// phase-based knee and its RMSE on the judged strides too), the heel
/// strikes marked.
fn write_chart(
    out: &Path,
    analysis: &Analysis,
    record: &Record,
    (runs, results, tuned): (&[Run], &[Vec<LoopRow>], Option<&TunedRun<'_>>),
    strides: &[(f64, f64)],
) -> Result<()> {
    let degrees = |rows: &[LoopRow]| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| (r.time, r.knee_angle.to_degrees()))
            .collect()
    };
    let mut lines = vec![(
        "the trial's knee".to_owned(),
        results[0]
            .iter()
            .map(|r| (r.time, recorded_knee(record, r.time).to_degrees()))
            .collect::<Vec<_>>(),
    )];
    for (run, rows) in runs.iter().zip(results) {
        lines.push((
            format!("{} (RMSE {:.1} deg)", run.knee, run.rmse_deg),
            degrees(rows),
        ));
    }
    if let Some(t) = tuned {
        lines.push((
            format!("phase-based, tuned (RMSE {:.1} deg)", t.fit.rmse_judged_deg),
            degrees(&t.rows),
        ));
    }
    let mut strikes: Vec<f64> = strides.iter().map(|s| s.0).collect();
    strikes.extend(strides.last().map(|s| s.1));
    let name = analysis.markers.file_name().map_or_else(
        || analysis.markers.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    crate::figures::loop_chart(
        &out.join("loop.svg"),
        &format!("the {} leg of {name} in the closed loop", analysis.leg),
        &lines,
        &strikes,
    )
    .map_err(|e| anyhow::Error::msg(e.to_string()))
}
