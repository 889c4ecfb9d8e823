//! `knee analyze --loop-package`: the trial as a ready closed loop for a
//! master. The record is the trial's inputs.csv with its time shifted to
//! start the loop at 0 at its first heel strike (every master starts an
//! SSP at 0 by default); GaitPlayback embeds it, and the loop's SSP binds
//! the trial's parameter sets (build_fmu::trial_loop). The report beside it
//! is the same loop run natively on that record.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use transfemoral_knee::closed_loop::{PlantStart, segment_values};
use transfemoral_knee::lab::Analysis;
use transfemoral_knee::playback::Record;

use super::closed_loop::{PASSIVE_BETA2, strides, write_report};

/// The folder of the package in the output folder.
const FOLDER: &str = "loop-package";
/// The record's file in it.
const RECORD: &str = "loop-record.csv";

/// The folder build-fmu writes the FMUs to, seen from this program
/// (target/release/knee → target/fmu), if it is there.
pub(super) fn default_fmus() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.join("fmu"))
}

/// inputs.csv with `offset` taken from its time column; the other columns
/// as they are, to the last digit.
fn shifted_record(inputs: &Path, offset: f64) -> Result<String> {
    let mut reader = csv::Reader::from_path(inputs)
        .with_context(|| format!("cannot read {}", inputs.display()))?;
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(reader.headers()?)?;
    for (line, row) in reader.records().enumerate() {
        let row = row?;
        let time: f64 = row[0].parse().with_context(|| {
            format!(
                "{}:{}: column time: not a number: {:?}",
                inputs.display(),
                line + 2,
                &row[0]
            )
        })?;
        let mut shifted = vec![format!("{:?}", time - offset)];
        shifted.extend(row.iter().skip(1).map(str::to_owned));
        writer.write_record(&shifted)?;
    }
    Ok(String::from_utf8(writer.into_inner()?)?)
}

/// Writes OUT/loop-package: the record, the three FMUs (from `fmus`), the
/// loop's SSP with the trial's sets bound, and the native loop's report
/// on the same record (with `tuning`, its fit as controller-tuned.ssv).
pub(super) fn write(out: &Path, analysis: &Analysis, fmus: &Path, tuning: bool) -> Result<()> {
    let strides = strides(analysis)?;
    let offset = strides[0].0;
    let dir = out.join(FOLDER);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = shifted_record(&out.join("inputs.csv"), offset)?;
    let record_path = dir.join(RECORD);
    std::fs::write(&record_path, &csv)
        .with_context(|| format!("cannot write {}", record_path.display()))?;
    let shifted: Vec<(f64, f64)> = strides
        .iter()
        .map(|&(a, b)| (a - offset, b - offset))
        .collect();
    let record = Record::parse(&record_path, &csv).map_err(anyhow::Error::msg)?;
    let start = PlantStart::of(&record, 0.0);
    // The thigh's angle too, as the input's start: a master that leaves
    // the connectors at 0 until the first step (FMPy) would otherwise put
    // a knee near full extension at heel strike beyond its stop in
    // fmi2ExitInitializationMode.
    let mut leg = vec![
        ("theta1", start.theta1),
        ("theta2_start", start.theta2),
        ("omega2_start", start.omega2),
    ];
    leg.extend(segment_values(&analysis.params));
    if analysis.trial.force.is_some() {
        let (name, code, _) = build_fmu::loop_ssp::GRF_AT_COP;
        leg.push((name, code));
    }
    let controller: Vec<(&str, f64)> = analysis
        .body_mass
        .map(|m| ("body_mass", m))
        .into_iter()
        .collect();
    let name = analysis.markers.file_name().map_or_else(
        || analysis.markers.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let ssp = build_fmu::trial_loop::write(
        &dir,
        fmus,
        &build_fmu::trial_loop::TrialLoop {
            trial: &format!("the {} leg of {name}", analysis.leg),
            record_csv: &csv,
            stop: shifted[shifted.len() - 1].1,
            leg,
            controller,
            passive_beta2: PASSIVE_BETA2,
        },
    )?;
    println!(
        "wrote {} (the loop from the first heel strike at {offset:.3} s of the trial, now 0 s, to {:.3} s; GaitPlayback.fmu with the trial embedded, TransfemoralLeg.fmu and KneeController.fmu from {})",
        ssp.display(),
        shifted[shifted.len() - 1].1,
        fmus.display()
    );
    write_report(&dir, (&record_path, &record), &shifted, analysis, tuning)
}
