//! `knee analyze --loop`: the trial's record in the closed loop, natively
//! (`transfemoral_knee::closed_loop`), as loop.csv and loop.json.

use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;
use transfemoral_knee::closed_loop::{
    LoopKnee, LoopRow, LoopTrial, Score, normal_floor, phases, recorded_knee, run, score,
};
use transfemoral_knee::lab::Analysis;
use transfemoral_knee::playback::Record;

/// The loop's communication step, s (a controller's rate).
const STEP: f64 = 1e-3;
/// The passive knee's damper, N·m·s/rad.
const PASSIVE_BETA2: f64 = 1.5;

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
}

/// Runs the loop on the analysis's inputs.csv (read as GaitPlayback reads
/// its record) and writes loop.csv and loop.json into `out`.
pub(super) fn write(out: &Path, analysis: &Analysis) -> Result<()> {
    let strides: Vec<(f64, f64)> = analysis
        .trial
        .strides
        .iter()
        .map(|s| (s.heel_strike, s.next_heel_strike))
        .collect();
    let (Some(first), Some(last)) = (strides.first(), strides.last()) else {
        let time = &analysis.trial.kinematics.time;
        bail!(
            "--loop needs a complete stride (heel strike to the next) and the trial from {:.3} to {:.3} s has none: pass a longer window (--start, --end) or trial, or take the events from the force (--events-from-force)",
            time[0],
            time[time.len() - 1]
        );
    };
    let inputs = out.join("inputs.csv");
    let record = Record::read(&inputs).map_err(anyhow::Error::msg)?;
    let trial = LoopTrial {
        record: &record,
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
    let knees = [
        ("phase-based", LoopKnee::Controlled { mode: 1 }),
        ("finite-state", LoopKnee::Controlled { mode: 2 }),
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
        let rows = run(&trial, knee, STEP)?;
        let Score {
            rmse,
            largest,
            largest_at,
        } = score(&record, &rows, from, to);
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
                recorded_knee(&record, r.time),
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
    let report = Report {
        record: inputs.display().to_string(),
        step: STEP,
        body_mass: analysis.body_mass,
        force: trial.force,
        normal_floor_deg: scored
            .iter()
            .map(|&(a, b)| normal_floor(&record, a, b, STEP).to_degrees())
            .collect(),
        strides,
        scored,
        runs,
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
    println!("wrote {}", path.display());
    println!("wrote {}", json.display());
    Ok(())
}
