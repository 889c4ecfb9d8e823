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
pub(crate) struct AnalyzeArgs {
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
    /// A marker on the hip's flexion axis besides the hip centre, and one on
    /// the knee's (e.g. the medial epicondyle): the torques are taken about
    /// these axes, the ground reaction force's moment out of the sagittal
    /// plane included. Default: the markers named as the hip and knee
    /// centres with " AXIS" where the file has them
    /// (examples/opensim_joint_centres.py writes them from the model's
    /// joints), else the lab's medio-lateral axis.
    #[arg(long, requires = "knee_axis")]
    hip_axis: Option<String>,
    #[arg(long, requires = "hip_axis")]
    knee_axis: Option<String>,
    /// Take the torques about the lab's medio-lateral axis even where the
    /// file gives the flexion axes.
    #[arg(long, conflicts_with_all = ["hip_axis", "knee_axis"])]
    no_axes: bool,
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

mod load;
mod report;
mod subject;

use report::Evaluated;

/// flags → the trial (`load.rs`) and the subject (`subject.rs`) → the
/// model on every frame → the results (`report.rs`).
impl AnalyzeArgs {
    pub(crate) fn run(self) -> Result<()> {
        let leg = Leg::from(self.leg);
        let loaded = self.load(leg)?;
        let mut notes = loaded.notes.clone();
        let osim = self.osim(leg)?;
        let (params, body_mass) = self.subject(&loaded, &osim, &mut notes)?;
        let trial = &loaded.trial;
        let inputs = trial.inputs(self.beta2);
        let mut outputs = Vec::with_capacity(inputs.len());
        for (x, t) in inputs.iter().zip(&trial.kinematics.time) {
            outputs.push(
                params
                    .evaluate(x)
                    .with_context(|| format!("{}: frame at {t} s", self.markers.display()))?,
            );
        }
        trial.about_axes(&mut outputs);
        let evaluated = Evaluated {
            params,
            body_mass,
            inputs,
            outputs,
        };
        let model = osim.as_ref().map(|(_, model, _)| model);
        self.report(leg, trial, model, &evaluated, notes)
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
