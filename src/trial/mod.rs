//! A gait lab's trial as the knee model's inputs: the one place that turns
//! recorded joint centres (a marker file) and a ground reaction force record
//! (one foot's force, point and torque) into per-frame model inputs in the
//! model's sagittal frame (x forward, y up).
//!
//! What it checks instead of computing nonsense: the length unit (segment
//! lengths far from 0.2–0.7 m), the vertical axis and the walking direction
//! (detected, overridable; a walk toward −x is mirrored and said so), gaps
//! (an error with the time range, or an opt-in fill of short gaps), and the
//! time overlap of the kinematics and the force. Every error names the file,
//! the column and what to pass instead.
//!
//! The force's application point is kept: `cop_dx`, `cop_dy` are the vector
//! from the knee joint centre (as the kinematics place it, after their
//! low-pass) to the point where the force acts, with the record's free
//! torque about the lateral axis folded in (the point where the sagittal
//! resultant acts). Events come from the force: heel strike where the
//! vertical force rises through a threshold, toe-off where it falls through
//! it.

pub mod c3d;
mod centres;
mod force;
mod frame;
mod hint;
mod pelvis;

pub use centres::{FlexionAxes, JointCentres};
pub use force::{AxisTerms, ForceRecord, SagittalForce, force_events, heel_strikes_from_motion};
pub use hint::{FROM_POSE, Hint, LibraryWords, Note, Wording};
pub(crate) use pelvis::PelvisMarkers;

use crate::gait::{self, EventKind, GaitError, Markers};
use crate::model::Inputs;
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What is wrong with a trial, with the file and the column it is in.
#[derive(Debug, Error)]
pub enum TrialError {
    #[error("{file}: {column}: {message}{}", hint::library_words(.hint))]
    Data {
        file: PathBuf,
        column: String,
        message: String,
        /// What to change, worded by whoever shows the error.
        hint: Option<Hint>,
    },
    #[error(transparent)]
    Gait(#[from] GaitError),
}

fn data_error(file: &Path, column: impl Into<String>, message: impl Into<String>) -> TrialError {
    TrialError::Data {
        file: file.to_owned(),
        column: column.into(),
        message: message.into(),
        hint: None,
    }
}

/// A data error with what to change.
fn hinted(
    file: &Path,
    column: impl Into<String>,
    message: impl Into<String>,
    hint: Hint,
) -> TrialError {
    TrialError::Data {
        file: file.to_owned(),
        column: column.into(),
        message: message.into(),
        hint: Some(hint),
    }
}

impl TrialError {
    /// The error in `wording`'s words.
    pub fn worded(&self, wording: &dyn Wording) -> String {
        match self {
            TrialError::Data {
                file,
                column,
                message,
                hint,
            } => format!(
                "{}: {column}: {message}{}",
                file.display(),
                hint.as_ref().map(|h| wording.hint(h)).unwrap_or_default()
            ),
            other => other.to_string(),
        }
    }
}

/// Which leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leg {
    Right,
    Left,
}

impl Leg {
    /// The side suffix of OpenSim's names (`hip_r`, `calcn_l`).
    pub fn suffix(self) -> &'static str {
        match self {
            Leg::Right => "r",
            Leg::Left => "l",
        }
    }

    /// Winter's marker name prefix (`RIGHT HIP`).
    pub fn word(self) -> &'static str {
        match self {
            Leg::Right => "RIGHT",
            Leg::Left => "LEFT",
        }
    }
}

impl fmt::Display for Leg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Leg::Right => "right",
            Leg::Left => "left",
        })
    }
}

/// A lab axis with a sign: `+x`, `-z`, ...
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axis {
    pub index: usize,
    pub negative: bool,
}

impl Axis {
    pub(crate) fn unit(self) -> [f64; 3] {
        let mut e = [0.0; 3];
        e[self.index] = if self.negative { -1.0 } else { 1.0 };
        e
    }
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (negative, name) = match s.as_bytes().first() {
            Some(b'-') => (true, &s[1..]),
            Some(b'+') => (false, &s[1..]),
            _ => (false, s),
        };
        let index = match name {
            "x" | "X" => 0,
            "y" | "Y" => 1,
            "z" | "Z" => 2,
            _ => return Err(format!("{s:?} is not an axis: use x, y, z, +x, -x, ...")),
        };
        Ok(Axis { index, negative })
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}",
            if self.negative { '-' } else { '+' },
            ['x', 'y', 'z'][self.index]
        )
    }
}

/// What to do with a trial; every field has the default a gait lab expects.
#[derive(Debug, Clone)]
pub struct TrialOptions {
    /// The lab's vertical axis (default: detected, the one along which the
    /// hip is highest above the ankle).
    pub up: Option<Axis>,
    /// The walking direction (default: detected from the swing of the
    /// ankle relative to the hip).
    pub forward: Option<Axis>,
    /// Gaps of up to this many frames are filled by linear interpolation;
    /// longer ones are an error (default 0: none is filled).
    pub fill_gaps: usize,
    /// What the 6 Hz zero-lag low-pass smooths before differentiation.
    pub filter: Filtering,
    /// Low-pass the force record before resampling, Hz (default: none, as
    /// OpenSim's inverse dynamics).
    pub grf_lowpass: Option<f64>,
    /// Vertical-force threshold of the gait events, N.
    pub force_threshold: f64,
    /// Only frames in this time range, s.
    pub start: Option<f64>,
    pub end: Option<f64>,
    /// Where the joint centres have gaps, analyse the longest stretch of
    /// frames without one (instead of an error).
    pub longest_window: bool,
    /// Gait events of the leg given by the file (a C3D EVENT group),
    /// used instead of the events found in the force.
    pub events: Option<Vec<Event>>,
}

impl Default for TrialOptions {
    fn default() -> Self {
        Self {
            up: None,
            forward: None,
            fill_gaps: 0,
            filter: Filtering::default(),
            grf_lowpass: None,
            force_threshold: 20.0,
            start: None,
            end: None,
            longest_window: false,
            events: None,
        }
    }
}

/// What a trial low-passes (6 Hz zero-lag Butterworth) before its angles
/// are differentiated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filtering {
    /// The segment angles and the hip's position, the knee and ankle put
    /// back along the filtered angles at the segments' filtered lengths:
    /// what OpenSim's inverse dynamics filters (the model's coordinates).
    /// The default: on a fast motion the joint centres' filter lets the
    /// segments stretch and shrinks their rotation (docs/real-data.md).
    #[default]
    SegmentAngles,
    /// The joint centres, Winter's practice.
    JointCentres,
    /// Nothing: the joint centres as recorded.
    None,
}

/// One gait event of the leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    pub kind: EventKind,
    /// s
    pub time: f64,
}

/// One stride: heel strike to the next heel strike of the same foot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stride {
    pub heel_strike: f64,
    pub toe_off: f64,
    pub next_heel_strike: f64,
}

impl Stride {
    /// Stance as a fraction of the stride.
    pub fn stance_fraction(&self) -> f64 {
        (self.toe_off - self.heel_strike) / (self.next_heel_strike - self.heel_strike)
    }
}

/// A trial in the model's frame, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Trial {
    /// The joint centres in the sagittal frame (before the low-pass).
    pub markers: Markers,
    pub kinematics: gait::Kinematics,
    pub force: Option<SagittalForce>,
    pub events: Vec<Event>,
    pub strides: Vec<Stride>,
    /// The lab axes used as forward and up.
    pub forward: Axis,
    pub up: Axis,
    /// Mean thigh (hip–knee) and shank (knee–ankle) lengths, m.
    pub thigh_length: f64,
    pub shank_length: f64,
    /// What was detected or changed, one sentence each, for the user.
    pub notes: Vec<Note>,
}

impl Trial {
    /// Where the trial has flexion axes, the model's outputs taken about
    /// them ([`force::AxisTerms`]): the knee torque τ2 and its ground
    /// reaction part, the hip torque, τ1 = τ_hip − τ2 and the knee power
    /// follow. Without axes, unchanged.
    pub fn about_axes(&self, outputs: &mut [crate::Outputs]) {
        let Some(terms) = self.force.as_ref().and_then(|f| f.about_axes.as_ref()) else {
            return;
        };
        let k = &self.kinematics;
        for (i, y) in outputs.iter_mut().enumerate() {
            y.tau2 += terms.knee[i];
            y.tau2_components.grf += terms.knee[i];
            y.tau_hip += terms.hip[i];
            y.tau1 = y.tau_hip - y.tau2;
            y.knee_power = y.tau2 * (k.omega2[i] - k.omega1[i]);
        }
    }

    /// The model inputs per frame (β2 as given; the force, if any, at the
    /// point it acts).
    pub fn inputs(&self, beta2: f64) -> Vec<Inputs> {
        let mut x = self.kinematics.inputs(beta2, 0.0, 0.0, None);
        if let Some(f) = &self.force {
            for (i, x) in x.iter_mut().enumerate() {
                x.f1 = f.f1[i];
                x.f2 = f.f2[i];
                x.cop_dx = f.cop_dx[i];
                x.cop_dy = f.cop_dy[i];
            }
        }
        x
    }
}

/// Builds the trial: checks, axes, sagittal projection, kinematics, the
/// force at the frames, events and strides, one stage each.
pub fn build(
    mut centres: JointCentres,
    force: Option<ForceRecord>,
    options: &TrialOptions,
) -> Result<Trial, TrialError> {
    let mut notes = Vec::new();
    centres.crop(options.start, options.end)?;
    if options.longest_window {
        centres.keep_longest_window(&mut notes)?;
    }
    centres.fill_gaps_or_refuse(options.fill_gaps, &mut notes)?;
    let (thigh_length, shank_length) = frame::segment_lengths(&centres)?;
    let up = frame::vertical_axis(&centres, options.up, &mut notes)?;
    let forward = frame::walking_direction(&centres, up, force.as_ref(), options, &mut notes)?;
    let markers = frame::sagittal(&centres, forward, up);
    // Low-passed once: the kinematics, and the knee the force's point is
    // taken from.
    // Their errors name no file (a record too short, say): the centres'.
    let in_centres = |e: GaitError, hint: Option<Hint>| TrialError::Data {
        file: centres.file.clone(),
        column: centres.names.join(", "),
        message: format!("{} frames: {e}", markers.hip.x.len()),
        hint,
    };
    let smoothed = match options.filter {
        Filtering::JointCentres => markers.lowpassed(),
        Filtering::SegmentAngles => markers.lowpassed_segments(),
        Filtering::None => Ok(markers.clone()),
    }
    .map_err(|e| in_centres(e, Some(Hint::NoFilter)))?;
    let kinematics =
        gait::Kinematics::from_markers(&smoothed, false).map_err(|e| in_centres(e, None))?;
    let mut trial = Trial {
        markers,
        kinematics,
        force: None,
        events: Vec::new(),
        strides: Vec::new(),
        forward,
        up,
        thigh_length,
        shank_length,
        notes,
    };
    if let Some(record) = force {
        force::add_force(&mut trial, record, &centres, &smoothed, options)?;
    }
    if let Some(given) = &options.events {
        trial.events = given.clone();
    }
    force::find_strides(&mut trial, options.force_threshold);
    Ok(trial)
}

/// Values at 0, 1, ..., 100 % of a stride, by linear interpolation in time
/// of a per-frame series (`time` increasing).
pub fn normalise(stride: &Stride, time: &[f64], values: &[f64]) -> Vec<f64> {
    (0..=100)
        .map(|p| {
            let t = stride.heel_strike
                + p as f64 / 100.0 * (stride.next_heel_strike - stride.heel_strike);
            interpolate(time, values, t)
        })
        .collect()
}

/// Linear interpolation of (time, values) at `t`, clamped at the ends.
pub fn interpolate(time: &[f64], values: &[f64], t: f64) -> f64 {
    let k = time.partition_point(|&s| s <= t).clamp(1, time.len() - 1);
    let w = ((t - time[k - 1]) / (time[k] - time[k - 1])).clamp(0.0, 1.0);
    values[k - 1] + w * (values[k] - values[k - 1])
}

#[cfg(test)]
mod tests {
    use super::centres::fill_gaps;
    use super::*;

    #[test]
    fn gaps_fill_only_when_short_and_inside() {
        let mut x = [1.0, f64::NAN, f64::NAN, 4.0];
        assert_eq!(fill_gaps(&mut x, 2), None);
        assert_eq!(x, [1.0, 2.0, 3.0, 4.0]);
        let mut x = [1.0, f64::NAN, f64::NAN, 4.0];
        assert_eq!(fill_gaps(&mut x, 1), Some((1, 2)));
        let mut x = [f64::NAN, 2.0];
        assert_eq!(fill_gaps(&mut x, 5), Some((0, 1)));
    }

    #[test]
    fn events_at_the_threshold_crossings_without_blips() {
        let time: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        // Up through 20 N halfway from 0.1 to 0.2 s, down halfway from 0.6
        // to 0.7 s, up again two thirds of the way from 0.8 to 0.9 s.
        let f = [
            0.0, 10.0, 30.0, 500.0, 600.0, 500.0, 40.0, 0.0, 0.0, 30.0, 30.0,
        ];
        let e = force_events(&time, &f, 20.0);
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].kind, EventKind::HeelStrike);
        assert!((e[0].time - 0.15).abs() < 1e-12);
        assert_eq!(e[1].kind, EventKind::ToeOff);
        assert!((e[1].time - 0.65).abs() < 1e-12);
        assert!((e[2].time - (0.8 + 0.2 / 3.0)).abs() < 1e-12);
        // A contact of 20 ms is noise.
        let fine: Vec<f64> = (0..6).map(|i| i as f64 * 0.01).collect();
        assert!(force_events(&fine, &[0.0, 30.0, 30.0, 0.0, 0.0, 0.0], 20.0).is_empty());
    }

    #[test]
    fn axes_parse_and_print() {
        let a: Axis = "-z".parse().unwrap();
        assert_eq!(
            a,
            Axis {
                index: 2,
                negative: true
            }
        );
        assert_eq!(a.to_string(), "-z");
        assert!("w".parse::<Axis>().unwrap_err().contains("not an axis"));
    }
}
