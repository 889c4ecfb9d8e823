//! The trial's frame: the segment lengths checked against the length unit,
//! the vertical axis and the walking direction (detected or given, said
//! when detected), and the projection of the joint centres onto the
//! sagittal plane (x forward, y up).

use super::force::{CLEAR_FORCE_CUE, direction_from_force};
use super::{
    Axis, ForceRecord, Hint, JointCentres, Note, TrialError, TrialOptions, data_error, hinted,
};
use crate::gait::{Markers, Trajectory};
use crate::vec3::{dot, sub};

fn mean(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v;
        n += 1;
    }
    s / n as f64
}

/// The mean thigh and shank lengths, m; an error naming the unit to pass
/// when one is far from 0.2–0.7 m (the file's numbers read in another unit).
pub(super) fn segment_lengths(centres: &JointCentres) -> Result<(f64, f64), TrialError> {
    let length = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        mean(a.iter().zip(b).map(|(p, q)| {
            let d = sub(*p, *q);
            dot(d, d).sqrt()
        }))
    };
    let thigh = length(&centres.hip, &centres.knee);
    let shank = length(&centres.knee, &centres.ankle);
    for (segment, value, columns) in [
        (
            "thigh",
            thigh,
            format!("{} → {}", centres.names[0], centres.names[1]),
        ),
        (
            "shank",
            shank,
            format!("{} → {}", centres.names[1], centres.names[2]),
        ),
    ] {
        if !(0.2..=0.7).contains(&value) {
            let raw = value / centres.unit_metres;
            let message = format!(
                "the {segment} is {value:.4} m long on average, far from 0.2–0.7 m: the file's unit ({}) looks wrong",
                centres.unit
            );
            let unit = [(1e-3, "mm"), (1e-2, "cm"), (1.0, "m")]
                .into_iter()
                .find(|(s, _)| (0.2..=0.7).contains(&(raw * s)));
            return Err(match unit {
                Some((s, unit)) => hinted(
                    &centres.file,
                    columns,
                    message,
                    Hint::MarkerUnit {
                        unit,
                        metres: raw * s,
                    },
                ),
                None => data_error(&centres.file, columns, message),
            });
        }
    }
    Ok((thigh, shank))
}

/// The vertical axis: the given one, checked, or the one along which the
/// hip is highest above the ankle.
pub(super) fn vertical_axis(
    centres: &JointCentres,
    given: Option<Axis>,
    notes: &mut Vec<Note>,
) -> Result<Axis, TrialError> {
    let height = |a: usize| {
        mean(
            centres
                .hip
                .iter()
                .zip(&centres.ankle)
                .map(|(h, k)| h[a] - k[a]),
        )
    };
    if let Some(axis) = given {
        let h = height(axis.index) * if axis.negative { -1.0 } else { 1.0 };
        if h < 0.3 {
            return Err(hinted(
                &centres.file,
                &centres.names[0],
                format!(
                    "with {axis} as the vertical axis the hip is {h:.3} m above the ankle on average: not a standing leg"
                ),
                Hint::DetectVertical,
            ));
        }
        return Ok(axis);
    }
    let index = (0..3)
        .max_by(|&a, &b| height(a).abs().total_cmp(&height(b).abs()))
        .expect("three axes");
    let axis = Axis {
        index,
        negative: height(index) < 0.0,
    };
    if height(index).abs() < 0.3 {
        return Err(data_error(
            &centres.file,
            &centres.names[0],
            format!(
                "the hip is never more than 0.3 m above the ankle along any axis (at most {:.3} m): are these the hip and ankle joint centres?",
                height(index).abs()
            ),
        ));
    }
    if axis
        != (Axis {
            index: 1,
            negative: false,
        })
    {
        notes.push(Note::hinted(
            format!("vertical axis: {axis} (detected)"),
            Hint::ChooseVertical,
        ));
    }
    Ok(axis)
}

/// Walking direction: the horizontal axis along which the ankle swings
/// relative to the hip; its sign from the force's braking and propulsion
/// where there is a force, else from the swing, the fastest motion of the
/// ankle relative to the hip.
pub(super) fn walking_direction(
    centres: &JointCentres,
    up: Axis,
    force: Option<&ForceRecord>,
    options: &TrialOptions,
    notes: &mut Vec<Note>,
) -> Result<Axis, TrialError> {
    let relative = |a: usize| -> Vec<f64> {
        centres
            .ankle
            .iter()
            .zip(&centres.hip)
            .map(|(k, h)| k[a] - h[a])
            .collect()
    };
    match options.forward {
        Some(axis) if axis.index == up.index => {
            return Err(hinted(
                &centres.file,
                &centres.names[2],
                format!(
                    "the walking direction {axis} is the vertical axis {up}: choose a horizontal one"
                ),
                Hint::HorizontalForward,
            ));
        }
        Some(axis) => return Ok(axis),
        None => {}
    }
    let horizontal: Vec<usize> = (0..3).filter(|&a| a != up.index).collect();
    let range = |a: usize| {
        let r = relative(a);
        r.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - r.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let index = if range(horizontal[0]) >= range(horizontal[1]) {
        horizontal[0]
    } else {
        horizontal[1]
    };
    let MotionCues {
        fastest_forward,
        fastest_back,
        by_swing,
        swing_is_clear,
        progression,
        by_progression,
    } = motion_cues(centres, &relative(index), index);
    // The force's braking and propulsion decide where they are clear: the
    // ankle's swing misleads on a short window (subject01 from 0.6 to
    // 1.0 s) and on a treadmill at running speed.
    let force_cue = force.and_then(|f| direction_from_force(f, index, up, options.force_threshold));
    let by_force = force_cue
        .filter(|c| c.abs() > CLEAR_FORCE_CUE)
        .map(|c| c < 0.0);
    let along = Axis {
        index,
        negative: false,
    };
    let force_words = match (force, force_cue) {
        (None, _) => "there is no force record".to_string(),
        (Some(_), None) => "the force record has no complete stance".to_string(),
        (Some(_), Some(c)) => format!(
            "the force's braking and propulsion give no clear sign (their cue is {c:.2}; a clear one is beyond ±{CLEAR_FORCE_CUE})"
        ),
    };
    let negative = match (by_force.or(by_progression), swing_is_clear) {
        (Some(f), _) => f,
        (None, true) => by_swing,
        (None, false) => {
            return Err(hinted(
                &centres.file,
                &centres.names[2],
                format!(
                    "the walking direction along {along} cannot be told: {force_words}; the hip progresses by {progression:.2} m/s (a cue beyond ±{CLEAR_PROGRESSION} m/s: not on a treadmill); and the ankle's fastest motion relative to the hip, {fastest_forward:.2} m/s towards {along} and {fastest_back:.2} m/s away, is no clear swing (a swing is {CLEAR_SWING} to 5 times the other way's)"
                ),
                Hint::GiveForward,
            ));
        }
    };
    let axis = Axis { index, negative };
    let cue = match by_force {
        Some(f) if f != by_swing => {
            "detected from the braking and propulsion of the force in each stance, where the ankle's swing pointed the other way".to_string()
        }
        Some(_) => "detected from the braking and propulsion of the force in each stance".to_string(),
        None => match by_progression {
            Some(p) if swing_is_clear && p != by_swing => format!(
                "detected from the hip's progression, {progression:.2} m/s, where the ankle's swing pointed the other way; {force_words}"
            ),
            Some(_) => format!(
                "detected from the hip's progression, {progression:.2} m/s; {force_words}"
            ),
            None => format!("detected from the swing of the ankle; {force_words}"),
        },
    };
    if axis
        != (Axis {
            index: 0,
            negative: false,
        })
        || by_force.is_some_and(|f| f != by_swing)
        || (by_force.is_none() && by_progression.is_some_and(|p| swing_is_clear && p != by_swing))
    {
        notes.push(Note::hinted(
            format!(
                "walking direction: {axis} ({cue}){}",
                if axis.negative {
                    ", mirrored so that the model's x points forward"
                } else {
                    ""
                }
            ),
            Hint::ChooseForward,
        ));
    }
    Ok(axis)
}

/// The cues of the joint centres' own motion along the axis `index`:
/// the ankle's swing relative to the hip (`relative`) and the hip's
/// progression.
struct MotionCues {
    fastest_forward: f64,
    fastest_back: f64,
    /// The swing says the negative end.
    by_swing: bool,
    swing_is_clear: bool,
    progression: f64,
    /// The progression says: the negative end (Some(true)), the positive
    /// (Some(false)), nothing clear (None).
    by_progression: Option<bool>,
}

fn motion_cues(centres: &JointCentres, relative: &[f64], index: usize) -> MotionCues {
    let v: Vec<f64> = relative
        .windows(2)
        .map(|w| (w[1] - w[0]) / centres.dt)
        .collect();
    let fastest_forward = v.iter().cloned().fold(0.0, f64::max);
    let fastest_back = -v.iter().cloned().fold(0.0, f64::min);
    let by_swing = fastest_back > fastest_forward;
    // A swing is the fastest motion of the ankle relative to the hip, well
    // above the stance's sweep; on a treadmill at running speed the two
    // come close, and the swing's sign is no cue.
    let (faster, slower) = (
        fastest_back.max(fastest_forward),
        fastest_back.min(fastest_forward),
    );
    // The swing is a cue only where the window holds a swing and a stance
    // (both motions): in a window of stance alone the stance's sweep is
    // the fastest motion.
    let swing_is_clear = faster > 0.0 && faster >= CLEAR_SWING * slower && slower >= 0.2 * faster;
    // Overground, the hip progresses: its mean velocity along the axis over
    // the window. On a treadmill it stays, and this is no cue.
    let n = centres.hip.len();
    let progression =
        (centres.hip[n - 1][index] - centres.hip[0][index]) / (centres.dt * (n.max(2) - 1) as f64);
    let by_progression = (progression.abs() > CLEAR_PROGRESSION).then_some(progression < 0.0);
    MotionCues {
        fastest_forward,
        fastest_back,
        by_swing,
        swing_is_clear,
        progression,
        by_progression,
    }
}

/// The ankle's fastest motion relative to the hip one way is a swing when
/// it is at least this many times its fastest the other way (walking:
/// about 3).
const CLEAR_SWING: f64 = 1.5;

/// The hip's mean velocity along the axis beyond ±this (m/s) tells the
/// walking direction overground (slow walking is 0.5 m/s and more; on a
/// treadmill the hip stays within a few cm/s).
const CLEAR_PROGRESSION: f64 = 0.3;

/// The joint centres in the sagittal plane of `forward` and `up`.
pub(super) fn sagittal(centres: &JointCentres, forward: Axis, up: Axis) -> Markers {
    let (e_f, e_u) = (forward.unit(), up.unit());
    let plane = |s: &[[f64; 3]]| Trajectory {
        x: s.iter().map(|p| dot(*p, e_f)).collect(),
        y: s.iter().map(|p| dot(*p, e_u)).collect(),
    };
    Markers {
        dt: centres.dt,
        t0: centres.t0,
        hip: plane(&centres.hip),
        knee: plane(&centres.knee),
        ankle: plane(&centres.ankle),
        heel: None,
        toe: None,
    }
}
