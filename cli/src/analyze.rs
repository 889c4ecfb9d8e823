//! `knee analyze`: a gait lab's trial in one command: joint centres and the
//! measured ground reaction force in, per-frame torques, the stride
//! normalised to 0–100 %, figures and, when given, the comparison with
//! OpenSim's inverse dynamics out.

use super::{ParamArgs, figures};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use transfemoral_knee::c3d::C3dFile;
use transfemoral_knee::forceplate::PlateOptions;
use transfemoral_knee::gait::Markers;
use transfemoral_knee::model::{GrfPoint, Outputs, Params};
use transfemoral_knee::opensim::{ExternalLoads, ForceColumns, LengthUnit, Storage, TrcFile};
use transfemoral_knee::osim::{Flexion, OsimModel};
use transfemoral_knee::table::write_outputs;
use transfemoral_knee::trial::{
    self, Axis, ForceRecord, JointCentres, Leg, Stride, Trial, TrialOptions,
};

#[derive(Clone, Copy, ValueEnum)]
enum LegArg {
    Right,
    Left,
}

impl From<LegArg> for Leg {
    fn from(leg: LegArg) -> Leg {
        match leg {
            LegArg::Right => Leg::Right,
            LegArg::Left => Leg::Left,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum UnitArg {
    Mm,
    Cm,
    M,
}

/// A trial → knee and hip torques per frame and per percent of the stride,
/// beside OpenSim's inverse dynamics when given.
#[derive(Args)]
pub struct AnalyzeArgs {
    /// Joint centres: an OpenSim .trc marker file with the hip, knee and
    /// ankle joint centres of the leg (examples/opensim_joint_centres.py
    /// writes one from OpenSim's IK), or a sagittal marker file as `knee
    /// inputs` reads it (Winter's Table A.1, or CSV with hip_x, hip_y, ...).
    #[arg(long)]
    markers: PathBuf,
    /// The leg to analyse.
    #[arg(long, value_enum, default_value = "right")]
    leg: LegArg,
    /// Hip joint-centre marker (default: Winter's name, "RIGHT HIP" or "LEFT HIP").
    #[arg(long)]
    hip: Option<String>,
    /// Knee joint-centre marker (default "RIGHT KNEE" / "LEFT KNEE").
    #[arg(long)]
    knee: Option<String>,
    /// Ankle joint-centre marker (default "RIGHT ANKLE" / "LEFT ANKLE").
    #[arg(long)]
    ankle: Option<String>,
    /// The markers' length unit, overriding the file's header.
    #[arg(long, value_enum)]
    marker_unit: Option<UnitArg>,
    /// Ground reaction forces: an OpenSim .mot/.sto file (default: the
    /// ExternalLoads file's datafile).
    #[arg(long)]
    grf: Option<PathBuf>,
    /// OpenSim ExternalLoads .xml: the force set applied to the leg's foot
    /// (a body ending in _r or _l) is used.
    #[arg(long)]
    external_loads: Option<PathBuf>,
    /// The foot's force columns by prefix instead (e.g. ground_force_v or
    /// 1_ground_force_v; the point and torque columns follow OpenSim's names).
    #[arg(long)]
    grf_force: Option<String>,
    /// Segment values from a scaled OpenSim model (.osim).
    #[arg(long, conflicts_with = "mass")]
    osim: Option<PathBuf>,
    /// Segment values from body mass (kg) and the measured segment lengths
    /// (Winter's fractions).
    #[arg(long)]
    mass: Option<f64>,
    /// Torques per kg of body mass in the stride table and figures.
    #[arg(long)]
    per_kg: bool,
    /// Knee friction β2, N·m·s/rad (default 0: the limb's own joint, as
    /// inverse dynamics sees it; a prosthesis adds its friction here).
    #[arg(long, default_value_t = 0.0)]
    beta2: f64,
    /// OpenSim inverse-dynamics result (.sto) to compare with
    /// (knee_angle_<r|l>_moment, hip_flexion_<r|l>_moment).
    #[arg(long)]
    compare: Option<PathBuf>,
    /// Find the gait events in the force even when the file (C3D) has them.
    #[arg(long)]
    events_from_force: bool,
    /// Analyse without a ground reaction force (F1 = F2 = 0): the torques
    /// are then right in swing only. Without it, a trial with no force for
    /// the leg's foot is an error.
    #[arg(long)]
    no_force: bool,
    /// Which complete stride of the trial to normalise (1 = the first).
    #[arg(long, default_value_t = 1)]
    stride: usize,
    /// The lab's vertical axis (x, y, z, -y, ...; default: detected).
    #[arg(long, allow_hyphen_values = true)]
    vertical: Option<Axis>,
    /// The walking direction (default: detected; a walk toward - is mirrored).
    #[arg(long, allow_hyphen_values = true)]
    forward: Option<Axis>,
    /// Interpolate gaps of up to this many frames in the joint centres.
    #[arg(long, default_value_t = 0)]
    fill_gaps: usize,
    /// Use the joint centres unfiltered (default: 6 Hz zero-lag low-pass).
    #[arg(long)]
    no_filter: bool,
    /// Low-pass the force record at this cut-off, Hz (default: unfiltered,
    /// as OpenSim's inverse dynamics).
    #[arg(long)]
    grf_lowpass: Option<f64>,
    /// Vertical-force threshold of heel strike and toe-off, N.
    #[arg(long, default_value_t = 20.0)]
    force_threshold: f64,
    /// First time to analyse, s.
    #[arg(long)]
    start: Option<f64>,
    /// Last time to analyse, s.
    #[arg(long)]
    end: Option<f64>,
    #[command(flatten)]
    params: ParamArgs,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
}

/// The reference's knee and hip moments at the frames (None where it has
/// no value).
type Reference = (Vec<Option<f64>>, Vec<Option<f64>>);

/// RMSE of the model against the reference, N·m, per phase of the stride.
#[derive(Serialize, Clone, Copy, Default)]
struct Rmse {
    stride: Option<f64>,
    stance: Option<f64>,
    swing: Option<f64>,
    frames: Option<f64>,
}

#[derive(Serialize)]
struct Summary {
    markers: String,
    leg: String,
    forward_axis: String,
    vertical_axis: String,
    notes: Vec<String>,
    parameters: serde_json::Value,
    measured_thigh_length: f64,
    measured_shank_length: f64,
    body_mass: Option<f64>,
    frames: usize,
    first_time: f64,
    last_time: f64,
    events: Vec<(String, f64)>,
    strides: Vec<StrideSummary>,
    knee_rmse: Option<Rmse>,
    hip_rmse: Option<Rmse>,
}

#[derive(Serialize)]
struct StrideSummary {
    heel_strike: f64,
    toe_off: f64,
    next_heel_strike: f64,
    stance_percent: f64,
}

impl AnalyzeArgs {
    pub fn run(self) -> Result<()> {
        let leg = Leg::from(self.leg);
        let default_name = |joint: &str| format!("{} {joint}", leg.word());
        let names = [
            self.hip.clone().unwrap_or_else(|| default_name("HIP")),
            self.knee.clone().unwrap_or_else(|| default_name("KNEE")),
            self.ankle.clone().unwrap_or_else(|| default_name("ANKLE")),
        ];
        let extension = crate::extension(&self.markers);
        let mut options = TrialOptions {
            up: self.vertical,
            forward: self.forward,
            fill_gaps: self.fill_gaps,
            filter: !self.no_filter,
            grf_lowpass: self.grf_lowpass,
            force_threshold: self.force_threshold,
            start: self.start,
            end: self.end,
            longest_window: false,
            events: None,
        };
        let mut reading_notes = Vec::new();
        let mut c3d_force = None;
        let mut file_mass = None;
        let (centres, force) = match extension.as_str() {
            "trc" => (self.trc_centres(&names)?, self.force_record(leg)?),
            "c3d" => {
                let c3d = C3dFile::read(&self.markers)?;
                let names = match (&self.hip, &self.knee, &self.ankle) {
                    (None, None, None) => trial::c3d::default_names(&c3d, leg).with_context(|| {
                        format!(
                            "{}: no joint centres of the {leg} leg by the usual names ({s}HJC/{s}KJC/{s}AJC, Plug-in Gait's {s}FEP/{s}FEO/{s}TIO): pass --hip, --knee and --ankle; the points are {}",
                            self.markers.display(),
                            c3d.point_labels.join(", "),
                            s = if leg == Leg::Right { "R" } else { "L" },
                        )
                    })?,
                    _ => names.clone(),
                };
                reading_notes.push(format!("joint centres: {}", names.join(", ")));
                let centres = JointCentres::from_c3d(
                    &c3d,
                    [names[0].as_str(), names[1].as_str(), names[2].as_str()],
                )
                .map_err(crate::wording::flags)?;
                options.longest_window = true;
                let events = trial::c3d::events(&c3d, leg);
                if !events.is_empty() && !self.events_from_force {
                    reading_notes.push(format!(
                        "gait events: the file's EVENT group ({} of the {leg} foot; --events-from-force finds them in the force)",
                        events.len()
                    ));
                    options.events = Some(events);
                }
                file_mass = c3d.body_mass();
                for (name, value) in c3d.subject_values() {
                    reading_notes.push(format!("subject: {name} = {value}"));
                }
                let force = if self.grf.is_some() {
                    self.force_record(leg)?
                } else {
                    let other = trial::c3d::other_side(&names[2])
                        .and_then(|n| c3d.point(&n))
                        .map(|p| {
                            p.into_iter()
                                .map(|v| v.map(|x| x * centres.unit_metres))
                                .collect::<Vec<_>>()
                        });
                    let plate_options = PlateOptions {
                        threshold: self.force_threshold,
                        lowpass: self.grf_lowpass,
                    };
                    // The plates are filtered here, not again in the trial.
                    options.grf_lowpass = None;
                    let leg_force = trial::c3d::leg_force(
                        &c3d,
                        &centres.ankle,
                        other.as_deref(),
                        &plate_options,
                    )
                    .map_err(crate::wording::flags)?;
                    let record = leg_force.as_ref().map(|f| f.record.clone());
                    if let Some(f) = &leg_force {
                        reading_notes.extend(f.notes.iter().cloned());
                    }
                    c3d_force = leg_force;
                    record
                };
                (centres, force)
            }
            _ => {
                // Winter's Table A.1 or a CSV of sagittal markers (x forward, y up).
                let m = Markers::read(&self.markers)?;
                let lab = |t: &transfemoral_knee::gait::Trajectory| -> Vec<[f64; 3]> {
                    t.x.iter().zip(&t.y).map(|(x, y)| [*x, *y, 0.0]).collect()
                };
                let centres = JointCentres {
                    file: self.markers.clone(),
                    names: ["hip", "knee", "ankle"].map(str::to_owned),
                    t0: m.t0,
                    dt: m.dt,
                    hip: lab(&m.hip),
                    knee: lab(&m.knee),
                    ankle: lab(&m.ankle),
                    unit: "m".into(),
                    unit_metres: 1.0,
                };
                (centres, self.force_record(leg)?)
            }
        };
        let trial = trial::build(centres, force, &options).map_err(crate::wording::flags)?;
        if trial.force.is_none() && !self.no_force {
            let why = if extension == "c3d" && self.grf.is_none() {
                "none of the file's force plates gives one (or it has none: FORCE_PLATFORM:USED = 0)"
            } else {
                "no force record was given"
            };
            bail!(
                "{}: no ground reaction force for the {leg} foot: {why}; a stance's knee and hip torques need it: pass --grf FILE (an OpenSim .mot, with --external-loads), or --no-force to analyse without force (the torques are then right in swing only)",
                self.markers.display()
            );
        }
        let mut notes = reading_notes;
        notes.extend(trial.notes.iter().map(crate::wording::note));
        // A C3D file's body mass: its own, else from its force plates
        // (estimated, and said, only where the body mass is used).
        let c3d_mass = |notes: &mut Vec<String>| {
            file_mass.or_else(|| {
                let stride = trial.strides.first()?;
                let m = c3d_force
                    .as_ref()?
                    .body_mass(stride.next_heel_strike - stride.heel_strike)?;
                notes.push(format!(
                    "body mass {m:.1} kg, estimated from the force plates (one complete stance of each foot: their vertical impulse / (g × stride time)); pass --mass to set it"
                ));
                Some(m)
            })
        };

        // The scaled model, read once: the segments, and the senses of the
        // coordinates the comparison reads.
        let osim = match &self.osim {
            Some(path) => {
                let instead = || {
                    format!(
                        "--osim {}: cannot take the {leg} leg's segments from the model; pass --mass KG (Winter's fractions of the body mass) or the segment values (--m1, --r1, --I1, --m2, --r2, --I2) instead",
                        path.display()
                    )
                };
                let model = OsimModel::read(path).with_context(instead)?;
                let segments = model.leg(leg.suffix()).with_context(instead)?;
                Some((path, model, segments))
            }
            None => None,
        };

        // Parameters: the subject's when given, the measured lengths always.
        let (base, body_mass) = if let Some((osim, _, s)) = &osim {
            for (name, model_value, measured) in [
                ("thigh", s.l1, trial.thigh_length),
                ("shank", s.l2, trial.shank_length),
            ] {
                if (model_value - measured).abs() > 0.01 {
                    notes.push(format!(
                        "the {name} is {measured:.4} m long in the markers and {model_value:.4} m in {}: the markers' length is used",
                        osim.display()
                    ));
                }
            }
            let p = Params {
                m1: s.m1,
                r1: s.r1,
                i1: s.i1,
                l1: trial.thigh_length,
                m2: s.m2,
                r2: s.r2,
                i2: s.i2,
                l2: trial.shank_length,
                ..Params::default()
            };
            (p, Some(s.body_mass))
        } else if let Some(mass) = self.mass.or_else(|| c3d_mass(&mut notes)) {
            if !(mass.is_finite() && (10.0..=300.0).contains(&mass)) {
                bail!("--mass {mass}: a body mass in kg between 10 and 300 is expected");
            }
            (
                Params::from_body_mass(mass, trial.thigh_length, trial.shank_length),
                Some(mass),
            )
        } else {
            let p = &self.params;
            let all_given = [p.m1, p.r1, p.i1, p.m2, p.r2, p.i2]
                .iter()
                .all(Option::is_some);
            if !all_given {
                notes.push(
                    "segment masses and inertias: the paper's (Table 1, a prosthesis) where no flag gives them; pass --osim or --mass for the subject's".into(),
                );
            }
            (
                Params {
                    l1: trial.thigh_length,
                    l2: trial.shank_length,
                    ..Params::default()
                },
                None,
            )
        };
        let grf_default = if trial.force.is_some() {
            GrfPoint::Given
        } else {
            GrfPoint::FootPoint
        };
        let params = self.params.params_over(base, grf_default)?;
        let inputs = trial.inputs(self.beta2);
        let mut outputs = Vec::with_capacity(inputs.len());
        for (x, t) in inputs.iter().zip(&trial.kinematics.time) {
            outputs.push(
                params
                    .evaluate(x)
                    .with_context(|| format!("{}: frame at {t} s", self.markers.display()))?,
            );
        }

        std::fs::create_dir_all(&self.output)
            .with_context(|| format!("cannot create {}", self.output.display()))?;
        let written = self.write_frames(&trial, &inputs, &outputs)?;
        let mut written = vec![written.0, written.1];

        let time = &trial.kinematics.time;
        let knee: Vec<f64> = outputs.iter().map(|o| o.tau2).collect();
        let hip: Vec<f64> = outputs.iter().map(|o| o.tau_hip).collect();
        let model = osim.as_ref().map(|(_, model, _)| model);
        let reference = self.reference(leg, &trial, model, [&knee, &hip], &mut notes)?;
        let stride = match trial.strides.len() {
            0 => None,
            n if self.stride >= 1 && self.stride <= n => Some(trial.strides[self.stride - 1]),
            n => bail!(
                "--stride {}: the trial has {n} complete stride{} of the {leg} foot",
                self.stride,
                if n == 1 { "" } else { "s" }
            ),
        };
        let (knee_rmse, hip_rmse) = match &reference {
            Some((k, h)) => (
                Some(phase_rmse(time, &knee, k, stride.as_ref())),
                Some(phase_rmse(time, &hip, h, stride.as_ref())),
            ),
            None => (None, None),
        };

        if let Some(s) = &stride {
            written.extend(self.write_stride(s, &trial, &outputs, &reference, body_mass)?);
        } else if trial.force.is_some() {
            notes.push(format!(
                "no complete stride of the {leg} foot (heel strike, toe-off, heel strike) inside the frames: no stride table"
            ));
        }

        let summary = Summary {
            markers: self.markers.display().to_string(),
            leg: leg.to_string(),
            forward_axis: trial.forward.to_string(),
            vertical_axis: trial.up.to_string(),
            notes: notes.clone(),
            parameters: serde_json::json!({
                "m1": params.m1, "r1": params.r1, "I1": params.i1, "L1": params.l1,
                "m2": params.m2, "r2": params.r2, "I2": params.i2, "L2": params.l2,
                "g": params.g, "beta1": params.beta1, "beta2": self.beta2,
                "grf_point": match params.grf_point { GrfPoint::FootPoint => "foot-point", GrfPoint::Given => "inputs" },
            }),
            measured_thigh_length: trial.thigh_length,
            measured_shank_length: trial.shank_length,
            body_mass,
            frames: time.len(),
            first_time: time[0],
            last_time: time[time.len() - 1],
            events: trial
                .events
                .iter()
                .map(|e| (e.kind.to_string(), e.time))
                .collect(),
            strides: trial
                .strides
                .iter()
                .map(|s| StrideSummary {
                    heel_strike: s.heel_strike,
                    toe_off: s.toe_off,
                    next_heel_strike: s.next_heel_strike,
                    stance_percent: 100.0 * s.stance_fraction(),
                })
                .collect(),
            knee_rmse,
            hip_rmse,
        };
        let path = self.output.join("summary.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        written.push(path);

        // What the user reads.
        println!(
            "{} leg, {} frames from {:.3} to {:.3} s; forward {}, up {}",
            leg,
            time.len(),
            time[0],
            time[time.len() - 1],
            trial.forward,
            trial.up
        );
        for n in &notes {
            println!("note: {n}");
        }
        if let Some(s) = &stride {
            println!(
                "stride {}: heel strike {:.4} s, toe-off {:.4} s, heel strike {:.4} s (stance {:.1} %)",
                self.stride,
                s.heel_strike,
                s.toe_off,
                s.next_heel_strike,
                100.0 * s.stance_fraction()
            );
        }
        for (what, r) in [("knee", knee_rmse), ("hip", hip_rmse)] {
            if let Some(r) = r {
                let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.2}"));
                let reference = self.compare.as_ref().expect("a reference").display();
                match r.stride {
                    Some(stride) => println!(
                        "{what} torque vs {reference}: RMSE {} N.m over the stride, {} in stance, {} in swing",
                        f(Some(stride)),
                        f(r.stance),
                        f(r.swing)
                    ),
                    None => println!(
                        "{what} torque vs {reference}: RMSE {} N.m over all frames (no complete stride)",
                        f(r.frames)
                    ),
                }
            }
        }
        for p in written {
            println!("wrote {}", p.display());
        }
        Ok(())
    }

    /// The joint centres `names` of an OpenSim marker file, in metres.
    fn trc_centres(&self, names: &[String; 3]) -> Result<JointCentres> {
        let mut trc = TrcFile::read(&self.markers)?;
        if let Some(unit) = self.marker_unit {
            let unit = match unit {
                UnitArg::Mm => LengthUnit::Millimetre,
                UnitArg::Cm => LengthUnit::Centimetre,
                UnitArg::M => LengthUnit::Metre,
            };
            let scale = unit.metres() / trc.unit.metres();
            for row in &mut trc.coordinates {
                for p in row.iter_mut() {
                    *p = p.map(|v| v * scale);
                }
            }
            trc.unit = unit;
        }
        JointCentres::from_trc(
            &self.markers,
            &trc,
            [names[0].as_str(), names[1].as_str(), names[2].as_str()],
        )
        .map_err(crate::wording::flags)
    }

    /// The leg's force set from the GRF file, chosen by the ExternalLoads
    /// file or by column prefix.
    fn force_record(&self, leg: Leg) -> Result<Option<ForceRecord>> {
        let loads = self
            .external_loads
            .as_ref()
            .map(|p| ExternalLoads::read(p).map(|l| (p, l)))
            .transpose()?;
        let grf = match (&self.grf, &loads) {
            (Some(g), _) => g.clone(),
            (None, Some((path, l))) if l.datafile.is_some() => path
                .parent()
                .unwrap_or(Path::new("."))
                .join(l.datafile.as_ref().expect("checked")),
            (None, _) if self.grf_force.is_some() => {
                bail!("--grf-force needs --grf FILE.mot, the file the columns are in")
            }
            (None, _) => return Ok(None),
        };
        let storage = Storage::read(&grf)?;
        let (force, point, torque) = if let Some(prefix) = &self.grf_force {
            let set = ForceColumns::from_force_prefix(prefix).with_context(|| {
                format!("--grf-force {prefix}: OpenSim's force prefixes end in v (ground_force_v)")
            })?;
            let has_torque = storage
                .labels
                .iter()
                .any(|l| *l == format!("{}x", set.torque));
            (
                set.force,
                set.point,
                if has_torque {
                    set.torque
                } else {
                    String::new()
                },
            )
        } else if let Some((path, loads)) = &loads {
            let suffix = format!("_{}", leg.suffix());
            let on_leg: Vec<_> = loads
                .forces
                .iter()
                .filter(|f| f.applied_to_body.ends_with(&suffix))
                .collect();
            match on_leg.as_slice() {
                [f] => (
                    f.force_identifier.clone(),
                    f.point_identifier.clone(),
                    f.torque_identifier.clone(),
                ),
                _ => bail!(
                    "{}: {} force sets act on a body of the {leg} leg (ending in {suffix}); the forces act on {}: pass --grf-force PREFIX",
                    path.display(),
                    on_leg.len(),
                    loads
                        .forces
                        .iter()
                        .map(|f| format!("{} ({})", f.applied_to_body, f.force_identifier))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
        } else {
            let sets: Vec<String> = storage.force_sets().into_iter().map(|s| s.force).collect();
            bail!(
                "{}: which force set is the {leg} foot's? Pass --external-loads FILE.xml or --grf-force PREFIX (the file has {})",
                grf.display(),
                sets.join(", ")
            );
        };
        ForceRecord::from_storage(&grf, &storage, &force, &point, &torque)
            .map(Some)
            .map_err(crate::wording::flags)
    }

    /// The reference knee and hip moments at the frames (None outside the
    /// reference's time range), in the model's senses: the knee positive in
    /// extension, the hip in flexion. OpenSim's moment of a coordinate is
    /// positive where the coordinate grows, and models differ (gait2354's
    /// knee_angle_r grows in extension, Rajagopal2016's in flexion): the
    /// sense is read from the model given with --osim (its coordinate's
    /// range); either way a reference that runs against the model's torque
    /// (correlation below [`SIGN_ERROR_CORRELATION`]) is refused rather
    /// than compared.
    fn reference(
        &self,
        leg: Leg,
        trial: &Trial,
        osim: Option<&OsimModel>,
        model: [&[f64]; 2],
        notes: &mut Vec<String>,
    ) -> Result<Option<Reference>> {
        let Some(path) = &self.compare else {
            return Ok(None);
        };
        let storage = Storage::read(path)?;
        let time = storage.column(path, "time")?;
        let s = leg.suffix();
        let coordinates = [format!("knee_angle_{s}"), format!("hip_flexion_{s}")];
        let mut columns = Vec::new();
        for (k, coordinate) in coordinates.iter().enumerate() {
            let values = storage.column(path, &format!("{coordinate}_moment"))?;
            // The knee model is positive in extension, the hip in flexion.
            let flexion_positive_in_model = k == 1;
            let sign = match osim.and_then(|m| m.flexion(coordinate)) {
                Some(flexion) => {
                    let flexion_positive = flexion == Flexion::Positive;
                    if flexion_positive != flexion_positive_in_model {
                        notes.push(format!(
                            "{coordinate}_moment of {} is compared with the opposite sign: {coordinate} grows in {} in {}",
                            path.display(),
                            if flexion_positive { "flexion" } else { "extension" },
                            self.osim.as_ref().expect("a model").display()
                        ));
                        -1.0
                    } else {
                        1.0
                    }
                }
                None => 1.0,
            };
            columns.push(values.into_iter().map(|v| sign * v).collect::<Vec<f64>>());
        }
        let at = |values: &[f64]| -> Vec<Option<f64>> {
            trial
                .kinematics
                .time
                .iter()
                .map(|&t| {
                    (time[0]..=time[time.len() - 1])
                        .contains(&t)
                        .then(|| trial::interpolate(&time, values, t))
                })
                .collect()
        };
        let reference = (at(&columns[0]), at(&columns[1]));
        for ((coordinate, theirs), ours) in coordinates
            .iter()
            .zip([&reference.0, &reference.1])
            .zip(model)
        {
            let pairs: Vec<(f64, f64)> = (ours.iter().zip(theirs))
                .filter_map(|(a, b)| b.map(|b| (*a, b)))
                .collect();
            if let Some(r) = correlation(&pairs)
                && r < SIGN_ERROR_CORRELATION
            {
                bail!(
                    "--compare {}: {coordinate}_moment runs against the model's {} torque (correlation {r:.3} over {} frames): either the trial's walking direction is wrong (forward {} here; pass --forward if it is), or the coordinate is positive in the other sense ({}); pass the model it belongs to with --osim, whose coordinate range says which way it turns, or a reference in the model's senses (knee positive in extension, hip in flexion)",
                    path.display(),
                    if coordinate.starts_with("knee") {
                        "knee"
                    } else {
                        "hip"
                    },
                    pairs.len(),
                    trial.forward,
                    if coordinate.starts_with("knee") {
                        "Rajagopal2016's walker knee grows in flexion, gait2354's knee in extension"
                    } else {
                        "the hip of every OpenSim gait model grows in flexion"
                    }
                );
            }
        }
        Ok(Some(reference))
    }

    /// inputs.csv (what `knee evaluate --grf-point inputs` reads) and
    /// torques.csv (what it writes).
    fn write_frames(
        &self,
        trial: &Trial,
        inputs: &[transfemoral_knee::Inputs],
        outputs: &[Outputs],
    ) -> Result<(PathBuf, PathBuf)> {
        let path = self.output.join("inputs.csv");
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
        let names = transfemoral_knee::Inputs::NAMES;
        w.write_record(std::iter::once("time").chain(names))?;
        for (t, x) in trial.kinematics.time.iter().zip(inputs) {
            w.write_record(
                std::iter::once(*t)
                    .chain(x.to_array())
                    .map(|v| format!("{v:?}")),
            )?;
        }
        w.flush()?;
        let torques = self.output.join("torques.csv");
        let file = std::fs::File::create(&torques)
            .with_context(|| format!("cannot create {}", torques.display()))?;
        write_outputs(
            std::io::BufWriter::new(file),
            &trial.kinematics.time,
            outputs,
        )?;
        Ok((path, torques))
    }

    /// stride.csv and the stride figures.
    fn write_stride(
        &self,
        stride: &Stride,
        trial: &Trial,
        outputs: &[Outputs],
        reference: &Option<Reference>,
        body_mass: Option<f64>,
    ) -> Result<Vec<PathBuf>> {
        let time = &trial.kinematics.time;
        let scale = if self.per_kg {
            1.0 / body_mass
                .context("--per-kg needs the body mass: pass --mass KG or --osim FILE")?
        } else {
            1.0
        };
        let unit = if self.per_kg { "N.m/kg" } else { "N.m" };
        let series = |f: &dyn Fn(&Outputs) -> f64| -> Vec<f64> {
            let v: Vec<f64> = outputs.iter().map(f).collect();
            trial::normalise(stride, time, &v)
        };
        let knee: Vec<f64> = series(&|o| o.tau2 * scale);
        let hip: Vec<f64> = series(&|o| o.tau_hip * scale);
        let angle: Vec<f64> = series(&|o| o.knee_angle.to_degrees());
        let force = trial.force.as_ref().expect("a stride comes from the force");
        let f1 = trial::normalise(stride, time, &force.f1);
        let f2 = trial::normalise(stride, time, &force.f2);
        // The reference's stride, where it covers the frames.
        let reference_stride = |r: &[Option<f64>]| -> Option<Vec<f64>> {
            let (t, v): (Vec<f64>, Vec<f64>) = time
                .iter()
                .zip(r)
                .filter_map(|(t, v)| v.map(|v| (*t, v * scale)))
                .unzip();
            (t.len() >= 2
                && t[0] <= stride.heel_strike
                && t[t.len() - 1] >= stride.next_heel_strike)
                .then(|| trial::normalise(stride, &t, &v))
        };
        let (ref_knee, ref_hip) = match reference {
            Some((k, h)) => (reference_stride(k), reference_stride(h)),
            None => (None, None),
        };
        let path = self.output.join("stride.csv");
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        let per = if self.per_kg { "_per_kg" } else { "" };
        write!(
            w,
            "percent,knee_torque{per},hip_torque{per},knee_flexion_deg,F1,F2"
        )?;
        if ref_knee.is_some() {
            write!(w, ",opensim_knee_moment{per},opensim_hip_moment{per}")?;
        }
        writeln!(w)?;
        for p in 0..=100 {
            write!(
                w,
                "{p},{:?},{:?},{:?},{:?},{:?}",
                knee[p], hip[p], angle[p], f1[p], f2[p]
            )?;
            if let (Some(k), Some(h)) = (&ref_knee, &ref_hip) {
                write!(w, ",{:?},{:?}", k[p], h[p])?;
            }
            writeln!(w)?;
        }
        w.flush()?;
        let mut written = vec![path];
        let toe_off = 100.0 * stride.stance_fraction();
        for (name, model, reference, title) in [
            ("knee", knee, ref_knee, "Knee torque (tau2, on the shank)"),
            (
                "hip",
                hip,
                ref_hip,
                "Hip torque (tau_hip = tau1 + tau2, on the thigh)",
            ),
        ] {
            let mut lines = vec![figures::StrideLine {
                label: format!("knee model ({} leg)", Leg::from(self.leg)),
                values: model,
            }];
            if let Some(r) = reference {
                lines.push(figures::StrideLine {
                    label: "OpenSim inverse dynamics".into(),
                    values: r,
                });
            }
            let path = self.output.join(format!("{name}_stride.svg"));
            figures::stride_chart(&path, title, unit, &lines, toe_off)?;
            written.push(path);
        }
        Ok(written)
    }
}

/// RMSE over the frames of each phase where the reference has a value.
fn phase_rmse(
    time: &[f64],
    model: &[f64],
    reference: &[Option<f64>],
    stride: Option<&Stride>,
) -> Rmse {
    let over = |from: f64, to: f64| -> Option<f64> {
        let (mut sum, mut n) = (0.0, 0usize);
        for ((t, m), r) in time.iter().zip(model).zip(reference) {
            if let Some(r) = r
                && (from..=to).contains(t)
            {
                sum += (m - r) * (m - r);
                n += 1;
            }
        }
        (n > 0).then(|| (sum / n as f64).sqrt())
    };
    match stride {
        Some(s) => Rmse {
            stride: over(s.heel_strike, s.next_heel_strike),
            stance: over(s.heel_strike, s.toe_off),
            swing: over(s.toe_off, s.next_heel_strike),
            frames: over(f64::NEG_INFINITY, f64::INFINITY),
        },
        None => Rmse {
            frames: over(f64::NEG_INFINITY, f64::INFINITY),
            ..Rmse::default()
        },
    }
}

/// A reference correlating below this with the model's torque has the
/// other sign: a sign error gives about -0.98 on the OpenSim trials (a
/// mirrored trial, Rajagopal2016's walker knee), while a poor model of the
/// same sign stays above (the paper's foot point on subject01: -0.35 over
/// the trial, its stance error 77 N.m); a correlation in between is a poor
/// fit, which the RMSE shows.
const SIGN_ERROR_CORRELATION: f64 = -0.5;

/// Pearson's correlation of the pairs, or None for fewer than three pairs
/// or a constant series.
fn correlation(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let (ma, mb) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in pairs {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}
