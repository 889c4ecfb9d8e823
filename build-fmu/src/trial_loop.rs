//! A user's trial as a ready closed loop (`knee analyze --loop-package`):
//! GaitPlayback repackaged with the trial as its embedded record, the plant
//! and the controller as built, and the loop's SSP with the trial's
//! parameter sets bound. The FMUs come from a folder build-fmu wrote (its
//! FMI 2.0 units: the SSP is SSP 1.0 over FMI 2.0); nothing is compiled.
//!
//! The record is embedded, not named by `record`: a master unzips an SSP's
//! FMUs into a folder of its own, where a path relative to the package
//! means nothing, and an absolute path would tie the package to this
//! machine.

use crate::loop_ssp::{ComponentSet, Variant, ssv, system};
use crate::package::{Entry, archive, write_fmu};
use anyhow::{Context, Result, bail};
use std::io::Read;
use std::path::{Path, PathBuf};
use transfemoral_knee::controller_fmu::KneeController;
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::leg_fmu::Leg;
use transfemoral_knee::playback::Interpolation;
use transfemoral_knee::playback::fmu::GaitPlayback;
use transfemoral_knee::playback::variables::RECORD_FILE;

/// The FMUs a loop is made of, by model identifier.
pub const LOOP_FMUS: [&str; 3] = ["GaitPlayback", "TransfemoralLeg", "KneeController"];

/// What the package binds: the record (CSV as `knee analyze` writes
/// inputs.csv, its time starting the loop at 0), the loop's length, the
/// plant's values (its start, the subject's segments, where the force
/// acts) and the controller's (the body mass, a fit), by variable name;
/// the passive knee's damper.
pub struct TrialLoop<'a> {
    /// What the sets' descriptions call the trial.
    pub trial: &'a str,
    pub record_csv: &'a str,
    pub stop: f64,
    pub leg: Vec<(&'static str, f64)>,
    pub controller: Vec<(&'static str, f64)>,
    pub passive_beta2: f64,
}

/// A parameter's binding as its model's table declares it: a Real with
/// its unit, a choice as an Integer code.
fn binding<M: Model>(
    name: &'static str,
    value: f64,
) -> Result<(&'static str, f64, Option<&'static str>)> {
    let Some(variable) = M::VARIABLES.by_name(name) else {
        bail!("the loop binds {name}, which is not a variable of its FMU");
    };
    Ok(match variable.real() {
        Some(r) if r.unit.is_empty() => (name, value, Some("1")),
        Some(r) => (name, value, Some(r.unit)),
        None => (name, value, None),
    })
}

fn bindings<M: Model>(
    values: &[(&'static str, f64)],
) -> Result<Vec<(&'static str, f64, Option<&'static str>)>> {
    values.iter().map(|&(n, v)| binding::<M>(n, v)).collect()
}

impl TrialLoop<'_> {
    /// The playback's set: the record played as the native loop plays it
    /// (natural cubic spline, `interpolation` = 3).
    fn playback_set(&self) -> Result<ComponentSet> {
        Ok(ComponentSet {
            file: PLAYBACK_SET,
            description: format!(
                "The playback: {} (embedded), as a natural cubic spline",
                self.trial
            ),
            values: bindings::<GaitPlayback>(&[(
                "interpolation",
                f64::from(Interpolation::Cubic.code()),
            )])?,
        })
    }

    /// A variant's plant and controller sets.
    fn sets(&self, variant: Variant) -> Result<[ComponentSet; 2]> {
        let [leg_file, controller_file] = variant.set_files();
        let mut leg = bindings::<Leg>(&self.leg)?;
        let (beta2, leg_words, controller, controller_words) = match variant {
            Variant::Controlled => (
                0.0,
                "no damper (the controller is the knee)".to_owned(),
                bindings::<KneeController>(&self.controller)?,
                "KneeController's phase-based mode",
            ),
            Variant::Passive => (
                self.passive_beta2,
                format!(
                    "the knee damper beta2 = {} N.m.s/rad, no actuator",
                    self.passive_beta2
                ),
                bindings::<KneeController>(&[("torque_limit", 0.0)])?,
                "No actuator: the controller's torque limited to 0",
            ),
        };
        leg.push(binding::<Leg>("beta2", beta2)?);
        Ok([
            ComponentSet {
                file: leg_file,
                description: format!(
                    "The plant on {}: the shank's angle and velocity at the loop's start, the subject's segments, {leg_words}",
                    self.trial
                ),
                values: leg,
            },
            ComponentSet {
                file: controller_file,
                description: format!("{controller_words} on {}", self.trial),
                values: controller,
            },
        ])
    }
}

/// The playback's parameter set in the package.
const PLAYBACK_SET: &str = "playback.ssv";

/// The FMI 2.0 FMU `name` in `fmus`, or an error that says how to get it.
pub fn built_fmu(fmus: &Path, name: &str) -> Result<PathBuf> {
    let path = fmus.join(format!("{name}.fmu"));
    if !path.is_file() {
        bail!(
            "{} does not exist: build the FMUs with `cargo run --release -p build-fmu` (they go to target/fmu) or name the folder that holds {} with --fmus",
            path.display(),
            LOOP_FMUS.map(|n| format!("{n}.fmu")).join(", ")
        );
    }
    Ok(path)
}

/// GaitPlayback.fmu's entries with `record_csv` as its embedded record and
/// the model description that states the record's times.
pub fn playback_with_record(playback: &Path, record_csv: &str) -> Result<Vec<Entry>> {
    let file = std::fs::File::open(playback)
        .with_context(|| format!("cannot open {}", playback.display()))?;
    let mut archive = zip::ZipArchive::new(file)
        .with_context(|| format!("{} is not an FMU (zip)", playback.display()))?;
    let record_entry = format!("resources/{RECORD_FILE}");
    let mut entries = Vec::with_capacity(archive.len());
    let mut replaced = 0;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i)?;
        if entry.is_dir() {
            continue;
        }
        let path = entry.name()?.into_owned();
        let executable = entry.unix_mode().is_some_and(|m| m & 0o111 != 0);
        let contents = if path == record_entry {
            replaced += 1;
            record_csv.as_bytes().to_vec()
        } else if path == "modelDescription.xml" {
            replaced += 1;
            crate::playback::model_description(record_csv)?.into_bytes()
        } else {
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes)?;
            bytes
        };
        entries.push(Entry {
            path,
            contents,
            executable,
        });
    }
    if replaced != 2 {
        bail!(
            "{} has no {record_entry} or modelDescription.xml: it is not the GaitPlayback.fmu build-fmu writes",
            playback.display()
        );
    }
    Ok(entries)
}

/// Writes into `out`: GaitPlayback.fmu with the trial, TransfemoralLeg.fmu
/// and KneeController.fmu as built, and TransfemoralLegLoop.ssp holding
/// them and the parameter sets (the controlled knee its system, the
/// passive knee a variant). Returns the SSP's path.
pub fn write(out: &Path, fmus: &Path, trial: &TrialLoop) -> Result<PathBuf> {
    let [playback, leg, controller] = LOOP_FMUS.map(|n| built_fmu(fmus, n));
    let mut units = vec![(
        LOOP_FMUS[0],
        archive(&playback_with_record(&playback?, trial.record_csv)?)?,
    )];
    for (name, path) in [(LOOP_FMUS[1], leg?), (LOOP_FMUS[2], controller?)] {
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        units.push((name, bytes));
    }
    for (name, bytes) in &units {
        let copy = out.join(format!("{name}.fmu"));
        std::fs::write(&copy, bytes).with_context(|| format!("cannot write {}", copy.display()))?;
    }
    let text = |path: &str, contents: String| Entry {
        path: path.into(),
        contents: contents.into_bytes(),
        executable: false,
    };
    let mut entries = Vec::new();
    for variant in Variant::ALL {
        entries.push(text(
            variant.ssd_file(),
            system(variant, trial.stop, Some(PLAYBACK_SET)),
        ));
    }
    for (name, bytes) in units {
        entries.push(Entry {
            path: format!("resources/{name}.fmu"),
            contents: bytes,
            executable: false,
        });
    }
    let mut sets = vec![trial.playback_set()?];
    for variant in Variant::ALL {
        sets.extend(trial.sets(variant)?);
    }
    for set in &sets {
        entries.push(text(&format!("resources/{}", set.file), ssv(set)));
    }
    let ssp = out.join("TransfemoralLegLoop.ssp");
    write_fmu(&ssp, &entries)?;
    Ok(ssp)
}
