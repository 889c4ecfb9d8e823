//! What the user can change so that a trial reads, or reads otherwise: a
//! [`Hint`] carried by an error or a note, worded by the library in its own
//! terms ([`TrialOptions`](super::TrialOptions) and the readers'
//! arguments) and by a program in its own (the `knee` CLI as its flags):
//! the library never names a program's flag.

use std::fmt;
use std::ops::Deref;

/// What to change; each is worded as the end of the sentence it follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hint {
    /// Interpolate gaps of up to `frames` frames, or analyse the frames
    /// around the gap.
    FillGaps { frames: usize },
    /// The record begins or ends in the gap: leave it out with a time window.
    Window,
    /// The numbers read in `unit` give `metres` for the segment.
    MarkerUnit { unit: &'static str, metres: f64 },
    /// Let the vertical axis be detected instead of the one given.
    DetectVertical,
    /// The vertical axis was detected; it can be chosen.
    ChooseVertical,
    /// The walking direction was detected; it can be chosen.
    ChooseForward,
    /// The walking direction given is the vertical axis.
    HorizontalForward,
    /// The walking direction could not be told from the trial: give it.
    GiveForward,
    /// A flexion axis from markers is no axis: name other markers, or take
    /// the lab's medio-lateral axis.
    OtherAxes,
    /// Name the joint centres as the file names them; `from_pose`: a trial
    /// without joint-centre markers can get them from a model's pose.
    NameJointCentres { from_pose: bool },
    /// Do not low-pass the force record.
    NoForceLowpass,
    /// Use the joint centres unfiltered.
    NoFilter,
    /// A trial without a ground reaction force: give one, or analyse it
    /// without (the torques are then right in swing only).
    GiveForce,
    /// Force columns named by prefix need the file they are in.
    ForceFile,
    /// Name the foot's force columns by prefix.
    ForcePrefix,
    /// Say which force set is the foot's: an ExternalLoads file or a prefix.
    ChooseForceSet,
    /// The file's gait events are used; they can be found in the force
    /// instead.
    EventsFromForce,
    /// Give the body mass (or a scaled model, which has it).
    BodyMass,
    /// The paper's segments are used; give the subject's.
    SubjectSegments,
    /// A model's segments cannot be used: give the body mass or the
    /// segment values instead.
    SegmentsInstead,
    /// Ask for one of the trial's `strides` complete strides.
    StrideNumber { strides: usize },
    /// A reference against the model's sense: give the walking direction,
    /// the model the reference belongs to, or a reference in the model's
    /// senses.
    ReferenceSense,
}

/// How hints are worded for the user.
pub trait Wording {
    fn hint(&self, hint: &Hint) -> String;
}

/// The sentence that says where joint centres come from without markers.
pub const FROM_POSE: &str = "a trial without joint-centre markers gets them from the model's pose: examples/opensim_joint_centres.py runs OpenSim's IK and writes them";

/// The library's words: the fields of `TrialOptions` and the arguments of
/// the readers.
pub struct LibraryWords;

impl Wording for LibraryWords {
    fn hint(&self, hint: &Hint) -> String {
        match *hint {
            Hint::FillGaps { frames } => format!(
                "; set TrialOptions::fill_gaps to {frames} to interpolate gaps of up to {frames} frames, or TrialOptions::start/end to analyse the frames around it"
            ),
            Hint::Window => {
                "; the record begins or ends in the gap: set TrialOptions::start/end to leave it out".into()
            }
            Hint::MarkerUnit { unit, metres } => format!(
                " ({metres:.3} m if the numbers were in {unit}: read the marker file in {unit})"
            ),
            Hint::DetectVertical => "; leave TrialOptions::up unset to detect it".into(),
            Hint::ChooseVertical => "; TrialOptions::up chooses it".into(),
            Hint::ChooseForward => "; TrialOptions::forward chooses it".into(),
            Hint::HorizontalForward => " (TrialOptions::forward)".into(),
            Hint::GiveForward => {
                "; set TrialOptions::forward to the axis the subject walks towards (e.g. +x)".into()
            }
            Hint::OtherAxes => {
                "; give JointCentres::with_axes other markers, or read the centres without it (the lab's axis)".into()
            }
            Hint::NameJointCentres { from_pose } => format!(
                " (name the joint centres as the file names them{})",
                if from_pose { format!("; {FROM_POSE}") } else { String::new() }
            ),
            Hint::NoForceLowpass => " (leave TrialOptions::grf_lowpass unset)".into(),
            Hint::NoFilter => " (TrialOptions::filter = false uses them unfiltered)".into(),
            Hint::GiveForce => ": set Request::grf (an OpenSim .mot, with Request::external_loads), or Request::require_force to false to analyse without force (the torques are then right in swing only)".into(),
            Hint::ForceFile => "; set Request::grf to the .mot they are in".into(),
            Hint::ForcePrefix => "; set Request::grf_force to the foot's prefix".into(),
            Hint::ChooseForceSet => {
                " Set Request::external_loads (FILE.xml) or Request::grf_force (a prefix)".into()
            }
            Hint::EventsFromForce => {
                "; Request::events_from_force finds them in the force".into()
            }
            Hint::BodyMass => {
                "; set Request::segments to Segments::BodyMass(kg) or Segments::Osim(file)".into()
            }
            Hint::SubjectSegments => {
                "; Segments::Osim or Segments::BodyMass gives the subject's".into()
            }
            Hint::SegmentsInstead => "; give Segments::BodyMass (Winter's fractions of the body mass) or the segment values (ParamOverrides) instead".into(),
            Hint::StrideNumber { strides } => {
                format!("; set Request::stride between 1 and {strides}")
            }
            Hint::ReferenceSense => "; set TrialOptions::forward if the direction is wrong, or Segments::Osim to the model the reference belongs to (its coordinate range says which way it turns), or give a reference in the model's senses (knee positive in extension, hip in flexion)".into(),
        }
    }
}

/// A hint worded by the library, or nothing.
pub(super) fn library_words(hint: &Option<Hint>) -> String {
    hint.as_ref()
        .map(|h| LibraryWords.hint(h))
        .unwrap_or_default()
}

/// What was detected or changed, one sentence, with what can be changed.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    pub text: String,
    pub hint: Option<Hint>,
}

impl Note {
    /// The note in `wording`'s words.
    pub fn worded(&self, wording: &dyn Wording) -> String {
        match &self.hint {
            Some(h) => format!("{}{}", self.text, wording.hint(h)),
            None => self.text.clone(),
        }
    }

    /// A note with what can be changed.
    pub(crate) fn hinted(text: String, hint: Hint) -> Note {
        Note {
            text,
            hint: Some(hint),
        }
    }
}

impl From<String> for Note {
    fn from(text: String) -> Note {
        Note { text, hint: None }
    }
}

/// The note's sentence (without its hint), as text.
impl Deref for Note {
    type Target = str;
    fn deref(&self) -> &str {
        &self.text
    }
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.worded(&LibraryWords))
    }
}
