//! The library's hints worded as this program's flags: the library says
//! what to change in its own terms (`transfemoral_knee::trial::Hint`), and
//! `knee` names the flag that changes it.

use transfemoral_knee::trial::{FROM_POSE, Hint, Note, TrialError, Wording};

/// `knee analyze`'s flags.
pub(crate) struct Flags;

impl Wording for Flags {
    fn hint(&self, hint: &Hint) -> String {
        match *hint {
            Hint::FillGaps { frames } => format!(
                "; pass --fill-gaps {frames} to interpolate gaps of up to {frames} frames, or --start/--end to analyse the frames around it"
            ),
            Hint::Window => {
                "; the record begins or ends in the gap: pass --start/--end to leave it out".into()
            }
            Hint::MarkerUnit { unit, metres } => {
                format!(" ({metres:.3} m if the numbers were in {unit}: pass --marker-unit {unit})")
            }
            Hint::DetectVertical => "; leave out --vertical to detect it".into(),
            Hint::ChooseVertical => "; pass --vertical to choose".into(),
            Hint::ChooseForward => "; pass --forward to choose".into(),
            Hint::HorizontalForward => " (--forward)".into(),
            Hint::GiveForward => {
                "; pass --forward with the axis the subject walks towards (e.g. --forward +x)"
                    .into()
            }
            Hint::OtherAxes => {
                "; name other markers with --hip-axis and --knee-axis, or pass --no-axes for the lab's axis".into()
            }
            Hint::NameJointCentres { from_pose } => format!(
                " (name the joint centres with --hip, --knee, --ankle{})",
                if from_pose {
                    format!("; {FROM_POSE}")
                } else {
                    String::new()
                }
            ),
            Hint::NoForceLowpass => " (leave out --grf-lowpass)".into(),
        }
    }
}

/// A trial error in the flags' words.
pub(crate) fn flags(e: TrialError) -> anyhow::Error {
    anyhow::Error::msg(e.worded(&Flags))
}

/// A note in the flags' words.
pub(crate) fn note(n: &Note) -> String {
    n.worded(&Flags)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every hint the library gives is worded as a flag of `knee analyze`
    /// (the library's own words name no flag).
    #[test]
    fn every_hint_names_the_flag_that_changes_it() {
        let cases = [
            (Hint::FillGaps { frames: 5 }, "--fill-gaps 5"),
            (Hint::Window, "--start/--end"),
            (
                Hint::MarkerUnit {
                    unit: "mm",
                    metres: 0.4,
                },
                "--marker-unit mm",
            ),
            (Hint::DetectVertical, "leave out --vertical"),
            (Hint::ChooseVertical, "--vertical"),
            (Hint::ChooseForward, "--forward"),
            (Hint::HorizontalForward, "--forward"),
            (Hint::GiveForward, "--forward +x"),
            (Hint::OtherAxes, "--no-axes"),
            (
                Hint::NameJointCentres { from_pose: true },
                "--hip, --knee, --ankle",
            ),
            (Hint::NoForceLowpass, "--grf-lowpass"),
        ];
        for (hint, flag) in cases {
            assert!(Flags.hint(&hint).contains(flag), "{hint:?}");
            let library = transfemoral_knee::trial::LibraryWords.hint(&hint);
            assert!(!library.contains("--"), "{library}");
        }
    }
}
