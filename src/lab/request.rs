//! What a program asks of an analysis: the trial's files and the user's
//! choices ([`Request`]), and what is wrong with them ([`LabError`]), the
//! floor every other part of `lab` stands on.

use crate::c3d::C3dError;
use crate::gait::GaitError;
use crate::model::{FrictionModel, GrfPoint, ModelError, Params};
use crate::opensim::{LengthUnit, OpenSimError};
use crate::osim::OsimError;
use crate::trial::{Hint, Leg, LibraryWords, TrialError, TrialOptions, Wording};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where the flexion axes come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AxesChoice {
    /// The markers named as the hip and knee centres with " AXIS", where the
    /// file has both (`examples/opensim_joint_centres.py` writes them from
    /// the model's joints); else the lab's medio-lateral axis.
    #[default]
    ByConvention,
    /// A marker on the hip's flexion axis besides the hip centre, and one on
    /// the knee's.
    Named { hip: String, knee: String },
    /// The lab's medio-lateral axis, even where the file gives the axes.
    Lab,
}

/// Where the segments' masses, centres of mass and inertias come from (the
/// lengths are always the markers').
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Segments {
    /// A C3D's body mass (its own, else estimated from its plates) with
    /// Winter's fractions; otherwise the paper's Table 1 (a prosthesis).
    #[default]
    FromTrial,
    /// This body mass, kg, with Winter's fractions.
    BodyMass(f64),
    /// A scaled OpenSim model's bodies.
    Osim(PathBuf),
}

/// Model parameters given one by one over those of the subject.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParamOverrides {
    pub m1: Option<f64>,
    pub r1: Option<f64>,
    pub i1: Option<f64>,
    pub l1: Option<f64>,
    pub m2: Option<f64>,
    pub r2: Option<f64>,
    pub i2: Option<f64>,
    pub l2: Option<f64>,
    pub g: Option<f64>,
    pub beta1: Option<f64>,
    pub friction_model: Option<FrictionModel>,
    pub grf_point: Option<GrfPoint>,
}

impl ParamOverrides {
    /// Whether every segment mass, centre-of-mass distance and inertia is
    /// given.
    pub(crate) fn all_segments_given(&self) -> bool {
        [self.m1, self.r1, self.i1, self.m2, self.r2, self.i2]
            .iter()
            .all(Option::is_some)
    }

    /// The parameters given, the others from `base`, and `grf_point` where
    /// none is given; checked.
    pub fn over(&self, base: Params, grf_point: GrfPoint) -> Result<Params, ModelError> {
        let p = Params {
            m1: self.m1.unwrap_or(base.m1),
            r1: self.r1.unwrap_or(base.r1),
            i1: self.i1.unwrap_or(base.i1),
            l1: self.l1.unwrap_or(base.l1),
            m2: self.m2.unwrap_or(base.m2),
            r2: self.r2.unwrap_or(base.r2),
            i2: self.i2.unwrap_or(base.i2),
            l2: self.l2.unwrap_or(base.l2),
            g: self.g.unwrap_or(base.g),
            beta1: self.beta1.unwrap_or(base.beta1),
            friction_model: self.friction_model.unwrap_or(base.friction_model),
            grf_point: self.grf_point.unwrap_or(grf_point),
        };
        p.validate()?;
        Ok(p)
    }
}

/// A trial to analyse: its files and the choices the user can make. Every
/// field but `markers` has the default of `knee analyze`.
#[derive(Debug, Clone)]
pub struct Request {
    /// Joint centres: an OpenSim .trc with the leg's hip, knee and ankle
    /// centres, a C3D, or sagittal markers (Winter's Table A.1 or CSV with
    /// hip_x, hip_y, …); the format is the extension's, in any case.
    pub markers: PathBuf,
    pub leg: Leg,
    /// The joint-centre markers (default: Winter's names, "RIGHT HIP" …, or
    /// a C3D's usual ones).
    pub hip: Option<String>,
    pub knee: Option<String>,
    pub ankle: Option<String>,
    pub axes: AxesChoice,
    /// The markers' length unit, over the file's header.
    pub marker_unit: Option<LengthUnit>,
    /// Ground reaction forces, an OpenSim .mot/.sto (default: the
    /// ExternalLoads file's datafile).
    pub grf: Option<PathBuf>,
    /// OpenSim ExternalLoads .xml: its force set on the leg's foot (a body
    /// ending in _r or _l) is used.
    pub external_loads: Option<PathBuf>,
    /// The foot's force columns by prefix instead (e.g. ground_force_v).
    pub grf_force: Option<String>,
    pub segments: Segments,
    pub overrides: ParamOverrides,
    /// Knee friction β2, N·m·s/rad (0: the limb's own joint, as inverse
    /// dynamics sees it).
    pub beta2: f64,
    /// OpenSim inverse-dynamics result (.sto) to compare with.
    pub compare: Option<PathBuf>,
    /// Find the gait events in the force even where the file has them.
    pub events_from_force: bool,
    /// A trial without force for the leg's foot is an error; without it,
    /// it is analysed with F1 = F2 = 0 (right in swing only).
    pub require_force: bool,
    /// Which complete stride to normalise (1 = the first).
    pub stride: usize,
    /// The stride table's torques per kg of body mass.
    pub per_kg: bool,
    /// The trial's frame, filters, events and window (`longest_window` and
    /// `events` are set from a C3D).
    pub trial: TrialOptions,
}

impl Request {
    /// The defaults of `knee analyze` for this marker file.
    pub fn new(markers: impl Into<PathBuf>) -> Request {
        Request {
            markers: markers.into(),
            leg: Leg::Right,
            hip: None,
            knee: None,
            ankle: None,
            axes: AxesChoice::default(),
            marker_unit: None,
            grf: None,
            external_loads: None,
            grf_force: None,
            segments: Segments::default(),
            overrides: ParamOverrides::default(),
            beta2: 0.0,
            compare: None,
            events_from_force: false,
            require_force: true,
            stride: 1,
            per_kg: false,
            trial: TrialOptions::default(),
        }
    }
}

/// What is wrong with a request or its files.
#[derive(Debug, Error)]
pub enum LabError {
    #[error(transparent)]
    Trial(#[from] TrialError),
    #[error(transparent)]
    OpenSim(#[from] OpenSimError),
    #[error(transparent)]
    C3d(#[from] C3dError),
    #[error(transparent)]
    Gait(#[from] GaitError),
    #[error(transparent)]
    Params(#[from] ModelError),
    /// `source` names the file.
    #[error("cannot take the {leg} leg's segments from a model: {source}{}", LibraryWords.hint(&Hint::SegmentsInstead))]
    Segments {
        file: PathBuf,
        leg: Leg,
        source: OsimError,
    },
    #[error("{}: frame at {time} s: {source}", .file.display())]
    Frame {
        file: PathBuf,
        time: f64,
        source: ModelError,
    },
    #[error("{message}{}", .hint.as_ref().map(|h| LibraryWords.hint(h)).unwrap_or_default())]
    Request {
        message: String,
        /// What to change, worded by whoever shows the error.
        hint: Option<Hint>,
    },
}

impl LabError {
    pub(super) fn hinted(message: String, hint: Hint) -> LabError {
        LabError::Request {
            message,
            hint: Some(hint),
        }
    }

    /// The error in `wording`'s words.
    pub fn worded(&self, wording: &dyn Wording) -> String {
        match self {
            LabError::Trial(e) => e.worded(wording),
            LabError::Segments { leg, source, .. } => format!(
                "cannot take the {leg} leg's segments from a model: {source}{}",
                wording.hint(&Hint::SegmentsInstead)
            ),
            LabError::Request { message, hint } => format!(
                "{message}{}",
                hint.as_ref().map(|h| wording.hint(h)).unwrap_or_default()
            ),
            other => other.to_string(),
        }
    }
}

/// A file's extension in lower case, which says its format: extensions are
/// matched in any case (c3d.org's samples are named `.C3D`, Windows tools
/// write `.TRC`); "" when it has none.
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}
