//! `knee analyze`: a gait lab's trial in one command: joint centres and the
//! measured ground reaction force in, per-frame torques, the stride
//! normalised to 0–100 %, figures and, when given, the comparison with
//! OpenSim's inverse dynamics out.

use super::{ParamArgs, figures};
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use transfemoral_knee::lab::{self, AxesChoice, Request, Segments};
use transfemoral_knee::opensim::LengthUnit;
use transfemoral_knee::trial::{Axis, Filtering, Leg, TrialOptions};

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

/// What the low-pass smooths (`--filter`).
#[derive(Clone, Copy, ValueEnum)]
enum FilterArg {
    /// The segment angles and the hip's position, as OpenSim's ID filters
    /// its coordinates.
    Segments,
    /// The joint centres.
    Centres,
    /// Nothing.
    None,
}

impl FilterArg {
    fn filtering(self) -> Filtering {
        match self {
            FilterArg::Segments => Filtering::SegmentAngles,
            FilterArg::Centres => Filtering::JointCentres,
            FilterArg::None => Filtering::None,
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
    /// What the 6 Hz zero-lag low-pass smooths: the segment angles and the
    /// hip's position (as OpenSim's inverse dynamics filters its
    /// coordinates), the joint centres (Winter's practice), or nothing.
    #[arg(long, value_enum, default_value = "segments")]
    filter: FilterArg,
    /// Use the joint centres unfiltered: `--filter none`.
    #[arg(long, conflicts_with = "filter")]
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
    /// Also close the loop around the trial (loop.csv, loop.json): its
    /// record moves the leg as a plant with the subject's segments and the
    /// record's force, KneeController's phase-based defaults (only the body
    /// mass set) drive its knee, beside the finite-state mode and a passive
    /// knee (beta2 = 1.5 N.m.s/rad), the same models as the FMUs.
    #[arg(long = "loop")]
    closed_loop: bool,
    /// With --loop: fit the phase-based mode to the trial (stiffness,
    /// damping, the reference knee's scale and shift) on its first
    /// stride(s), judge it on the others, and write the fit as
    /// controller-tuned.ssv (an SSP parameter set of KneeController).
    #[arg(long, requires = "closed_loop")]
    tune: bool,
    /// With --loop: also package the loop for a master in
    /// OUTPUT/loop-package: the record (loop-record.csv, the trial's
    /// inputs with the time 0 at its first heel strike), GaitPlayback.fmu
    /// with it embedded, TransfemoralLeg.fmu and KneeController.fmu,
    /// TransfemoralLegLoop.ssp with the trial's parameter sets bound (the
    /// plant's start, the subject's segments, the force at the CoP, the
    /// body mass; the passive knee as a variant), and the same loop's
    /// report run natively on that record.
    #[arg(long, requires = "closed_loop")]
    loop_package: bool,
    /// The folder of the FMUs --loop-package packages: build-fmu's FMI 2.0
    /// output (default: target/fmu beside this program, where `cargo run
    /// --release -p build-fmu` writes them).
    #[arg(long, requires = "loop_package")]
    fmus: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
}

mod closed_loop;
mod loop_package;
mod report;

impl AnalyzeArgs {
    /// The flags as the library's request.
    fn request(&self) -> Request {
        let axes = match (&self.hip_axis, &self.knee_axis) {
            _ if self.no_axes => AxesChoice::Lab,
            (Some(hip), Some(knee)) => AxesChoice::Named {
                hip: hip.clone(),
                knee: knee.clone(),
            },
            // clap has each of --hip-axis and --knee-axis require the other.
            _ => AxesChoice::ByConvention,
        };
        let segments = match (&self.osim, self.mass) {
            (Some(path), _) => Segments::Osim(path.clone()),
            (None, Some(kg)) => Segments::BodyMass(kg),
            (None, None) => Segments::FromTrial,
        };
        Request {
            markers: self.markers.clone(),
            leg: self.leg.into(),
            hip: self.hip.clone(),
            knee: self.knee.clone(),
            ankle: self.ankle.clone(),
            axes,
            marker_unit: self.marker_unit.map(|u| match u {
                UnitArg::Mm => LengthUnit::Millimetre,
                UnitArg::Cm => LengthUnit::Centimetre,
                UnitArg::M => LengthUnit::Metre,
            }),
            grf: self.grf.clone(),
            external_loads: self.external_loads.clone(),
            grf_force: self.grf_force.clone(),
            segments,
            overrides: self.params.overrides(),
            beta2: self.beta2,
            compare: self.compare.clone(),
            events_from_force: self.events_from_force,
            require_force: !self.no_force,
            stride: self.stride,
            per_kg: self.per_kg,
            trial: TrialOptions {
                up: self.vertical,
                forward: self.forward,
                fill_gaps: self.fill_gaps,
                filter: if self.no_filter {
                    Filtering::None
                } else {
                    self.filter.filtering()
                },
                grf_lowpass: self.grf_lowpass,
                force_threshold: self.force_threshold,
                start: self.start,
                end: self.end,
                ..TrialOptions::default()
            },
        }
    }

    /// flags → the library's analysis → the files and what the user reads.
    pub(crate) fn run(self) -> Result<()> {
        let analysis = lab::analyze(&self.request())
            .map_err(|e| anyhow::Error::msg(e.worded(&crate::wording::Flags)))?;
        self.report(&analysis)?;
        if self.closed_loop {
            closed_loop::write(&self.output, &analysis, self.tune)?;
        }
        if self.loop_package {
            let fmus = self.fmus.clone().or_else(loop_package::default_fmus).ok_or_else(|| {
                anyhow::anyhow!("--loop-package cannot tell where this program's FMUs are: name their folder with --fmus")
            })?;
            loop_package::write(&self.output, &analysis, &fmus, self.tune)?;
        }
        Ok(())
    }
}
