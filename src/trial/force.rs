//! The force of a trial: the record (from a storage file or a C3D's
//! plates), its low-pass, the force at the kinematics frames with its point
//! and the free torque folded in, the events it gives, the walking
//! direction it gives, and the strides whose stance lies on it.

use super::{
    Axis, Event, Hint, JointCentres, Note, Stride, Trial, TrialError, TrialOptions, data_error,
    hinted,
};
use crate::gait::{EventKind, Markers, Trajectory, ZeroLagLowpass};
use crate::vec3::{cross, dot};
use std::path::{Path, PathBuf};

/// One foot's ground reaction force in the lab frame: force on the foot (N),
/// its point (m) and the free torque (N·m), at the record's own rate.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceRecord {
    pub file: PathBuf,
    /// What the force, point and torque columns are, for the messages.
    pub columns: [String; 3],
    pub time: Vec<f64>,
    pub force: Vec<[f64; 3]>,
    pub point: Vec<[f64; 3]>,
    pub torque: Vec<[f64; 3]>,
}

impl ForceRecord {
    /// The force set with the given column prefixes (`<prefix>x`, `y`, `z`)
    /// of a storage file; an empty torque prefix means no free torque.
    pub fn from_storage(
        file: &Path,
        storage: &crate::opensim::Storage,
        force: &str,
        point: &str,
        torque: &str,
    ) -> Result<Self, TrialError> {
        let column =
            |prefix: &str| -> Result<Vec<[f64; 3]>, TrialError> {
                let mut axes = Vec::new();
                for a in ["x", "y", "z"] {
                    let label = format!("{prefix}{a}");
                    let j = storage.labels.iter().position(|l| *l == label).ok_or_else(|| {
                    let sets: Vec<String> =
                        storage.force_sets().into_iter().map(|s| s.force).collect();
                    data_error(
                        file,
                        &label,
                        format!(
                            "no such column; the force sets of this file have the prefixes {}",
                            sets.join(", ")
                        ),
                    )
                })?;
                    axes.push(j);
                }
                let mut out = Vec::with_capacity(storage.rows.len());
                for row in &storage.rows {
                    let v = [row[axes[0]], row[axes[1]], row[axes[2]]];
                    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                        return Err(data_error(
                            file,
                            format!("{prefix}{}", ["x", "y", "z"][k]),
                            format!(
                                "no value at time {} s: the force record must be complete",
                                row[0]
                            ),
                        ));
                    }
                    out.push(v);
                }
                Ok(out)
            };
        let time: Vec<f64> = storage.rows.iter().map(|r| r[0]).collect();
        if time.len() < 2 || time.windows(2).any(|w| w[1] <= w[0]) {
            return Err(data_error(
                file,
                "time",
                "the force record needs at least two rows at increasing times",
            ));
        }
        Ok(ForceRecord {
            file: file.to_owned(),
            columns: [
                format!("{force}x/y/z"),
                format!("{point}x/y/z"),
                format!("{torque}x/y/z"),
            ],
            time,
            force: column(force)?,
            point: column(point)?,
            torque: if torque.is_empty() {
                vec![[0.0; 3]; storage.rows.len()]
            } else {
                column(torque)?
            },
        })
    }

    /// Low-passes force, point and torque with the zero-lag Butterworth
    /// filter (the record must be uniformly sampled).
    pub fn lowpass(&mut self, cutoff_hz: f64) -> Result<(), TrialError> {
        let n = self.time.len();
        let dt = (self.time[n - 1] - self.time[0]) / (n - 1) as f64;
        // Storage files round their times (subject01's to 0.1 ms at 600 Hz):
        // a missing or repeated sample is off by a whole interval.
        if let Some(i) =
            (1..n).find(|&i| ((self.time[i] - self.time[0]) / dt - i as f64).abs() > 0.25)
        {
            return Err(hinted(
                &self.file,
                "time",
                format!(
                    "time {} s is off the uniform grid of {dt} s: a non-uniform record cannot be low-passed",
                    self.time[i]
                ),
                Hint::NoForceLowpass,
            ));
        }
        let filter = ZeroLagLowpass::butterworth(cutoff_hz, 1.0 / dt)?;
        for series in [&mut self.force, &mut self.point, &mut self.torque] {
            for a in 0..3 {
                let x: Vec<f64> = series.iter().map(|v| v[a]).collect();
                for (v, y) in series.iter_mut().zip(filter.filtfilt(&x)?) {
                    v[a] = y;
                }
            }
        }
        Ok(())
    }

    /// The linear interpolation of every series at time `t` (inside the record).
    fn at(&self, t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let k = self
            .time
            .partition_point(|&s| s <= t)
            .clamp(1, self.time.len() - 1);
        let (t0, t1) = (self.time[k - 1], self.time[k]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let mix = |s: &[[f64; 3]]| {
            let (a, b) = (s[k - 1], s[k]);
            [0, 1, 2].map(|i| a[i] + w * (b[i] - a[i]))
        };
        (mix(&self.force), mix(&self.point), mix(&self.torque))
    }
}

/// The force on the foot at the kinematics frames, in the sagittal frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SagittalForce {
    /// Forward force on the foot, N.
    pub f1: Vec<f64>,
    /// Upward force on the foot, N.
    pub f2: Vec<f64>,
    /// Knee joint centre → where the force acts, forward and up, m.
    pub cop_dx: Vec<f64>,
    pub cop_dy: Vec<f64>,
    /// Where the joint centres come with flexion axes: what taking the
    /// torques about those axes adds to the planar model's knee torque τ2
    /// and hip torque, per frame, N·m ([`axis_terms`]).
    pub about_axes: Option<AxisTerms>,
}

/// The ground reaction force's moment about a joint centre taken about
/// the joint's flexion axis instead of the lab's medio-lateral axis: what
/// that adds to the knee's and the hip's torque, N·m per frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AxisTerms {
    pub knee: Vec<f64>,
    pub hip: Vec<f64>,
    /// Where the knee centre slides with flexion: its displacement per
    /// radian of flexion in the sagittal plane (forward, up), m/rad.
    pub knee_slide: Option<Vec<[f64; 2]>>,
}

/// The terms of [`AxisTerms`] at one frame. With `a` the planar model's
/// positive rotation axis (forward × up: a thigh or shank turning its
/// distal end forward), knee flexion turns the shank about −a and hip
/// flexion the thigh about +a. The planar torques are the joint moments
/// about a; quasi-statically the joint moment is −M, M the force's moment
/// about the centre ((p − c) × F + T). About the flexion axes n_k (signed
/// so that n_k · a < 0) and n_h (n_h · a > 0): τ2 gains M · (n_k + a), the
/// hip torque −M_h · (n_h − a). The segments' own weight and inertia stay
/// planar: out of the plane they are small beside the force in stance.
/// An axis point within 1 mm of its centre gives no axis, and an axis more
/// than [`MAX_AXIS_TILT_DEG`] off the lab's medio-lateral axis is no
/// flexion axis of a walking leg (a wrong marker): both are refused, with
/// which joint (0 hip, 1 knee) and the tilt found.
fn axis_terms_at(
    a: [f64; 3],
    (force, point, torque): ([f64; 3], [f64; 3], [f64; 3]),
    (hip, hip_axis): ([f64; 3], [f64; 3]),
    (knee, knee_axis): ([f64; 3], [f64; 3]),
) -> Result<(f64, f64), (usize, f64)> {
    let unit = |from: [f64; 3], to: [f64; 3], sign_along: f64, joint: usize| {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let norm = dot(d, d).sqrt();
        if norm.is_nan() || norm < 1e-3 {
            return Err((joint, f64::NAN));
        }
        let along = dot(d, a) / norm;
        let tilt = along.abs().min(1.0).acos().to_degrees();
        if tilt > MAX_AXIS_TILT_DEG {
            return Err((joint, tilt));
        }
        let s = if along * sign_along >= 0.0 { 1.0 } else { -1.0 };
        Ok(d.map(|v| s * v / norm))
    };
    let moment = |c: [f64; 3]| {
        let r = [point[0] - c[0], point[1] - c[1], point[2] - c[2]];
        let m = cross(r, force);
        [m[0] + torque[0], m[1] + torque[1], m[2] + torque[2]]
    };
    let n_k = unit(knee, knee_axis, -1.0, 1)?;
    let n_h = unit(hip, hip_axis, 1.0, 0)?;
    let m_k = moment(knee);
    let m_h = moment(hip);
    let knee_term = dot(m_k, [n_k[0] + a[0], n_k[1] + a[1], n_k[2] + a[2]]);
    let hip_term = -dot(m_h, [n_h[0] - a[0], n_h[1] - a[1], n_h[2] - a[2]]);
    Ok((knee_term, hip_term))
}

/// A flexion axis given by markers may be this far off the lab's
/// medio-lateral axis, degrees (Rajagopal2016's walker knee: up to 20°).
pub(super) const MAX_AXIS_TILT_DEG: f64 = 45.0;

/// The force at the trial's frames (cropping the trial to the record's
/// time, said), and the events of its vertical force. `smoothed` are the
/// low-passed sagittal joint centres the kinematics come from, from the
/// first frame of `centres`.
pub(super) fn add_force(
    trial: &mut Trial,
    mut record: ForceRecord,
    centres: &JointCentres,
    smoothed: &Markers,
    options: &TrialOptions,
) -> Result<(), TrialError> {
    if let Some(cutoff) = options.grf_lowpass {
        record.lowpass(cutoff)?;
    }
    crop_to_record(trial, &record, &centres.file)?;
    let (e_f, e_u) = (trial.forward.unit(), trial.up.unit());
    let lateral = cross(e_f, e_u);
    // The knee where the kinematics place it (after their low-pass).
    let (kx, ky) = (&smoothed.knee.x, &smoothed.knee.y);
    let kinematics = &trial.kinematics;
    let offset = ((kinematics.time[0] - centres.t0) / centres.dt).round() as usize;
    let mut f = SagittalForce::default();
    let mut terms = centres.axes.as_ref().map(|_| AxisTerms::default());
    let mut folded = false;
    for (i, &t) in kinematics.time.iter().enumerate() {
        let (force, point, torque) = record.at(t);
        if let (Some(terms), Some(axes)) = (&mut terms, &centres.axes) {
            let j = offset + i;
            let (knee_term, hip_term) = axis_terms_at(
                lateral,
                (force, point, torque),
                (centres.hip[j], axes.hip[j]),
                (centres.knee[j], axes.knee[j]),
            )
            .map_err(|(joint, tilt)| {
                let (marker, centre) = (&axes.names[joint], &centres.names[joint]);
                hinted(
                    &centres.file,
                    marker,
                    if tilt.is_nan() {
                        format!(
                            "at t = {t} s the point is within 1 mm of {centre}: it gives no flexion axis"
                        )
                    } else {
                        format!(
                            "at t = {t} s the axis through {centre} and this marker is {tilt:.1}° off the lab's medio-lateral axis (at most {MAX_AXIS_TILT_DEG}° for a flexion axis): is it the right marker?"
                        )
                    },
                    Hint::OtherAxes,
                )
            })?;
            terms.knee.push(knee_term);
            terms.hip.push(hip_term);
            if let Some((_, slide)) = &axes.knee_slide {
                let d = [
                    slide[j][0] - centres.knee[j][0],
                    slide[j][1] - centres.knee[j][1],
                    slide[j][2] - centres.knee[j][2],
                ];
                terms
                    .knee_slide
                    .get_or_insert_with(Vec::new)
                    .push([dot(d, e_f), dot(d, e_u)]);
            }
        }
        let (f1, f2) = (dot(force, e_f), dot(force, e_u));
        let mut dx = dot(point, e_f) - kx[offset + i];
        let dy = dot(point, e_u) - ky[offset + i];
        let t_lateral = dot(torque, lateral);
        if f2.abs() >= 1.0 && t_lateral != 0.0 {
            // d_x F2 − d_y F1 + T = (d_x + T/F2) F2 − d_y F1
            dx += t_lateral / f2;
            folded = true;
        }
        f.f1.push(f1);
        f.f2.push(f2);
        f.cop_dx.push(dx);
        f.cop_dy.push(dy);
    }
    if folded {
        trial.notes.push(Note::from(format!(
            "the free torque's component about the lateral axis ({}) is folded into the point where the force acts",
            record.columns[2]
        )));
    }
    if let (Some(_), Some(axes)) = (&terms, &centres.axes) {
        trial.notes.push(Note::from(format!(
            "the knee and hip torques are taken about their flexion axes (through the joint centres and {} and {}), the ground reaction force's moment out of the sagittal plane included",
            axes.names[1], axes.names[0]
        )));
    }
    f.about_axes = terms;
    trial.force = Some(f);
    // Events from the vertical force, on the record's own samples.
    let vertical: Vec<f64> = record.force.iter().map(|v| dot(*v, e_u)).collect();
    trial.events = force_events(&record.time, &vertical, options.force_threshold);
    Ok(())
}

/// Keeps the frames the force record covers (said); an error when fewer
/// than 4 do.
fn crop_to_record(trial: &mut Trial, record: &ForceRecord, file: &Path) -> Result<(), TrialError> {
    let kinematics = &trial.kinematics;
    let (g0, g1) = (record.time[0], record.time[record.time.len() - 1]);
    let (k0, k1) = (kinematics.time[0], kinematics.time[kinematics.len() - 1]);
    let inside: Vec<usize> = (0..kinematics.len())
        .filter(|&i| (g0 - 1e-9..=g1 + 1e-9).contains(&kinematics.time[i]))
        .collect();
    if inside.len() < 4 {
        return Err(data_error(
            &record.file,
            "time",
            format!(
                "the force record covers {g0} to {g1} s and the joint centres of {} cover {k0} to {k1} s: they do not overlap (by at least 4 frames)",
                file.display()
            ),
        ));
    }
    if inside.len() < kinematics.len() {
        let (a, b) = (inside[0], inside[inside.len() - 1]);
        trial.notes.push(Note::from(format!(
            "the force record covers {g0} to {g1} s: analysing the frames from {} to {} s only",
            kinematics.time[a], kinematics.time[b]
        )));
        trial.kinematics = kinematics.window(a..=b);
        let cut = |t: &Trajectory| Trajectory {
            x: t.x[a..=b].to_vec(),
            y: t.y[a..=b].to_vec(),
        };
        let markers = &trial.markers;
        trial.markers = Markers {
            t0: trial.kinematics.time[0],
            hip: cut(&markers.hip),
            knee: cut(&markers.knee),
            ankle: cut(&markers.ankle),
            ..markers.clone()
        };
    }
    Ok(())
}

/// The strides (heel strike, toe-off, heel strike) inside the frames whose
/// stance lies on the force record; one whose stance does not is left out,
/// and said. Without a force, no strides.
pub(super) fn find_strides(trial: &mut Trial, threshold: f64) {
    let Some(force) = &trial.force else {
        return;
    };
    let time = &trial.kinematics.time;
    let (t_first, t_last) = (time[0], time[time.len() - 1]);
    for w in trial.events.windows(3) {
        if let [a, b, c] = w
            && a.kind == EventKind::HeelStrike
            && b.kind == EventKind::ToeOff
            && c.kind == EventKind::HeelStrike
            && a.time >= t_first
            && c.time <= t_last
        {
            let stride = Stride {
                heel_strike: a.time,
                toe_off: b.time,
                next_heel_strike: c.time,
            };
            match unloaded_in_stance(&stride, time, &force.f2, threshold) {
                None => trial.strides.push(stride),
                Some(t) => trial.notes.push(Note::from(format!(
                    "the stride from {:.3} to {:.3} s is left out: its stance is not on the force record (vertical force below {threshold} N at {t:.3} s, inside the stance from {:.3} to {:.3} s)",
                    stride.heel_strike,
                    stride.next_heel_strike,
                    stride.heel_strike,
                    stride.toe_off
                ))),
            }
        }
    }
    if trial.strides.is_empty() {
        close_a_stride_by_the_motion(trial, threshold);
    }
}

/// Where the force gives a stance (heel strike and toe-off) but the next
/// heel strike misses the plates, the stride is closed by the motion: the
/// heel strike where the ankle is farthest ahead of the hip (Zeni et al.
/// 2008 take the heel marker and the sacrum; the joint centres are what
/// every trial has). On the project's trials with force it comes 12 to 29
/// ms before the force's heel strike (the swinging foot is drawn back
/// before it lands); the note says so. The stance is the force's, the
/// swing needs none.
fn close_a_stride_by_the_motion(trial: &mut Trial, threshold: f64) {
    let Some(force) = &trial.force else {
        return;
    };
    let time = &trial.kinematics.time;
    let last = time[time.len() - 1];
    let stance = trial.events.windows(2).rev().find_map(|w| match w {
        [a, b]
            if a.kind == EventKind::HeelStrike
                && b.kind == EventKind::ToeOff
                && a.time >= time[0] =>
        {
            Some((a.time, b.time))
        }
        _ => None,
    });
    let Some((heel_strike, toe_off)) = stance else {
        return;
    };
    let Some(next) = heel_strikes_from_motion(&trial.markers)
        .into_iter()
        .find(|&t| t > toe_off && t < last)
    else {
        return;
    };
    let stride = Stride {
        heel_strike,
        toe_off,
        next_heel_strike: next,
    };
    if unloaded_in_stance(&stride, time, &force.f2, threshold).is_some() {
        return;
    }
    trial.events.push(Event {
        kind: EventKind::HeelStrike,
        time: next,
    });
    trial.strides.push(stride);
    trial.notes.push(Note::from(format!(
        "the stride's closing heel strike, {next:.4} s, is the motion's (the ankle farthest ahead of the hip; on the project's trials 12 to 29 ms before the plates' or the file's): the foot misses the force plates there"
    )));
}

/// Heel strikes from the motion: the times where the ankle is farthest
/// ahead of the hip (local maxima of their forward distance above its
/// median), refined by the parabola through the peak and its neighbours.
pub fn heel_strikes_from_motion(markers: &Markers) -> Vec<f64> {
    let ahead: Vec<f64> = markers
        .ankle
        .x
        .iter()
        .zip(&markers.hip.x)
        .map(|(a, h)| a - h)
        .collect();
    let mut sorted = ahead.clone();
    sorted.sort_by(f64::total_cmp);
    let Some(&median) = sorted.get(sorted.len() / 2) else {
        return Vec::new(); // no frames, no heel strike
    };
    (1..ahead.len().saturating_sub(1))
        .filter(|&i| ahead[i] >= ahead[i - 1] && ahead[i] > ahead[i + 1] && ahead[i] > median)
        .map(|i| {
            let (a, b, c) = (ahead[i - 1], ahead[i], ahead[i + 1]);
            let offset = 0.5 * (a - c) / (a - 2.0 * b + c);
            markers.t0 + (i as f64 + offset) * markers.dt
        })
        .collect()
}

/// The first frame time in the middle of a stride's stance where the
/// vertical force is below `threshold`, if any: a stride whose stance is
/// not on a force plate (the events came from the file, not the force)
/// would be normalised with no force in stance, a silent wrong result. The
/// tenth of the stance at each end is left out: a file's events and the
/// force's threshold crossings differ by a frame or two.
fn unloaded_in_stance(
    stride: &Stride,
    time: &[f64],
    vertical: &[f64],
    threshold: f64,
) -> Option<f64> {
    let margin = 0.1 * (stride.toe_off - stride.heel_strike);
    let (from, to) = (stride.heel_strike + margin, stride.toe_off - margin);
    time.iter()
        .zip(vertical)
        .find(|(t, f)| (from..=to).contains(*t) && **f < threshold)
        .map(|(t, _)| *t)
}

/// Whether the walking direction is the negative end of the horizontal lab
/// axis `index`, from the force: in every stance the ground pushes the
/// foot back first (braking) and forward last (propulsion), in walking and
/// running, overground and on a treadmill. The force along the axis,
/// weighted by the time from the stance's middle (−1 at heel strike, +1 at
/// toe-off), summed over the record's complete stances ([`force_events`])
/// and divided by the sum of its magnitudes: −1 for a pure
/// braking-then-propulsion pattern towards the negative end, +1 towards
/// the positive end ([`CLEAR_FORCE_CUE`] is a clear sign). None without a
/// complete stance.
pub(super) fn direction_from_force(
    record: &ForceRecord,
    index: usize,
    up: Axis,
    threshold: f64,
) -> Option<f64> {
    let e_u = up.unit();
    let vertical: Vec<f64> = record.force.iter().map(|f| dot(*f, e_u)).collect();
    let (mut signed, mut magnitude) = (0.0, 0.0);
    for pair in force_events(&record.time, &vertical, threshold).windows(2) {
        let [strike, off] = pair else { continue };
        if strike.kind != EventKind::HeelStrike || off.kind != EventKind::ToeOff {
            continue;
        }
        let (mid, half) = (
            0.5 * (strike.time + off.time),
            0.5 * (off.time - strike.time),
        );
        let from = record.time.partition_point(|&t| t < strike.time);
        let to = record.time.partition_point(|&t| t <= off.time);
        for k in from..to {
            let weighted = (record.time[k] - mid) / half * record.force[k][index];
            signed += weighted;
            magnitude += weighted.abs();
        }
    }
    (magnitude > 0.0).then_some(signed / magnitude)
}

/// A force cue beyond ±this tells the walking direction.
pub(super) const CLEAR_FORCE_CUE: f64 = 0.2;

/// Heel strikes (the vertical force rises through `threshold`) and toe-offs
/// (it falls through it), at the linearly interpolated crossing times.
/// A contact or a swing shorter than 50 ms is noise and is left out.
pub fn force_events(time: &[f64], vertical: &[f64], threshold: f64) -> Vec<Event> {
    let mut raw = Vec::new();
    for i in 1..time.len() {
        let (a, b) = (vertical[i - 1], vertical[i]);
        let kind = if a < threshold && b >= threshold {
            EventKind::HeelStrike
        } else if a >= threshold && b < threshold {
            EventKind::ToeOff
        } else {
            continue;
        };
        let w = (threshold - a) / (b - a);
        raw.push(Event {
            kind,
            time: time[i - 1] + w * (time[i] - time[i - 1]),
        });
    }
    // Drop blips: an event pair closer than 50 ms cancels out.
    let mut events: Vec<Event> = Vec::new();
    for e in raw {
        match events.last() {
            Some(last) if last.kind != e.kind && e.time - last.time < 0.05 => {
                events.pop();
            }
            _ => events.push(e),
        }
    }
    events
}
