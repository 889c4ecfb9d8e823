//! The joint centres of a trial: read from a marker file, cropped to a
//! time window, and their gaps filled where short or refused with the time
//! range and what to change.

use super::{Hint, Note, TrialError, data_error, hinted};
use crate::opensim::LengthUnit;
use std::path::{Path, PathBuf};

/// Joint-centre trajectories of one leg in the lab frame, m, on a uniform
/// time grid; NaN where the file has a gap.
#[derive(Debug, Clone, PartialEq)]
pub struct JointCentres {
    pub file: PathBuf,
    /// Column names of the hip, knee and ankle centres in the file.
    pub names: [String; 3],
    pub t0: f64,
    pub dt: f64,
    pub hip: Vec<[f64; 3]>,
    pub knee: Vec<[f64; 3]>,
    pub ankle: Vec<[f64; 3]>,
    /// What the file says its unit is (for the messages) and its size, m.
    pub unit: String,
    pub unit_metres: f64,
    /// Where the file gives them, a point on the hip's and on the knee's
    /// flexion axis per frame (the axis runs through the joint centre and
    /// this point): the torques are then taken about these axes
    /// ([`with_axes`](Self::with_axes)).
    pub axes: Option<FlexionAxes>,
}

/// A second point on each joint's flexion axis, per frame, in the lab, m.
#[derive(Debug, Clone, PartialEq)]
pub struct FlexionAxes {
    /// The marker names in the file.
    pub names: [String; 2],
    pub hip: Vec<[f64; 3]>,
    pub knee: Vec<[f64; 3]>,
    /// Where the knee centre slides with flexion (a coupled knee, such as
    /// OpenSim's walker knee): the centre moved by its displacement per
    /// radian of flexion, with the marker's name.
    pub knee_slide: Option<(String, Vec<[f64; 3]>)>,
}

impl JointCentres {
    /// The joint centres `names` (hip, knee, ankle) of a marker file.
    pub fn from_trc(
        file: &Path,
        trc: &crate::opensim::TrcFile,
        names: [&str; 3],
    ) -> Result<Self, TrialError> {
        let mut series = Vec::new();
        for name in names {
            series.push(trc.marker(file, name).map_err(|_| {
                hinted(
                    file,
                    name,
                    format!("no such marker; the file has {}", trc.markers.join(", ")),
                    Hint::NameJointCentres { from_pose: true },
                )
            })?);
        }
        let n = trc.time.len();
        if n < 4 || trc.data_rate <= 0.0 {
            return Err(data_error(
                file,
                "DataRate",
                format!("{n} frames at {} Hz: need at least 4 frames", trc.data_rate),
            ));
        }
        let dt = 1.0 / trc.data_rate;
        let t0 = trc.time[0];
        // Marker files round their times (OpenSim's to the millisecond).
        let tolerance = 0.5e-3 + 1e-9 * t0.abs();
        if let Some(i) =
            (0..n).find(|&i| (trc.time[i] - (t0 + i as f64 * dt)).abs() > tolerance.max(0.01 * dt))
        {
            return Err(data_error(
                file,
                "Time",
                format!(
                    "frame {} at {} s is off the uniform grid of DataRate {} Hz (expected {} s)",
                    trc.frames.get(i).copied().unwrap_or(i as u64 + 1),
                    trc.time[i],
                    trc.data_rate,
                    t0 + i as f64 * dt
                ),
            ));
        }
        let mut it = series.into_iter();
        let mut next = || it.next().expect("three markers");
        Ok(JointCentres {
            file: file.to_owned(),
            names: names.map(str::to_owned),
            t0,
            dt,
            hip: next(),
            knee: next(),
            ankle: next(),
            unit: match trc.unit {
                LengthUnit::Millimetre => "mm",
                LengthUnit::Centimetre => "cm",
                LengthUnit::Metre => "m",
            }
            .into(),
            unit_metres: trc.unit.metres(),
            axes: None,
        })
    }

    /// The hip's and the knee's flexion axes from the markers `names` (a
    /// point on each axis besides the joint centre, e.g. an epicondyle, or
    /// what examples/opensim_joint_centres.py writes from the model's
    /// joints), on the centres' frames.
    pub fn with_axes(
        mut self,
        trc: &crate::opensim::TrcFile,
        names: [&str; 2],
    ) -> Result<Self, TrialError> {
        let mut series = Vec::new();
        for name in names {
            let points = trc.marker(&self.file, name).map_err(|_| {
                data_error(
                    &self.file,
                    name,
                    format!(
                        "no such marker for a flexion axis; the file has {}",
                        trc.markers.join(", ")
                    ),
                )
            })?;
            series.push(points);
        }
        let knee = series.pop().expect("two axes");
        let hip = series.pop().expect("two axes");
        self.axes = Some(FlexionAxes {
            names: names.map(str::to_owned),
            hip,
            knee,
            knee_slide: None,
        });
        Ok(self)
    }

    /// The knee centre's slide with flexion from the marker `name` (the
    /// centre moved by its displacement per radian of flexion), beside the
    /// axes.
    pub(crate) fn with_knee_slide(
        mut self,
        trc: &crate::opensim::TrcFile,
        name: &str,
    ) -> Result<Self, TrialError> {
        let points = trc.marker(&self.file, name).map_err(|_| {
            data_error(
                &self.file,
                name,
                format!(
                    "no such marker for the knee's slide; the file has {}",
                    trc.markers.join(", ")
                ),
            )
        })?;
        if let Some(axes) = &mut self.axes {
            axes.knee_slide = Some((name.to_owned(), points));
        }
        Ok(self)
    }

    /// Every track: the three centres and, where given, the axis points.
    fn tracks(&mut self) -> Vec<&mut Vec<[f64; 3]>> {
        let mut tracks = vec![&mut self.hip, &mut self.knee, &mut self.ankle];
        if let Some(axes) = &mut self.axes {
            tracks.push(&mut axes.hip);
            tracks.push(&mut axes.knee);
            if let Some((_, slide)) = &mut axes.knee_slide {
                tracks.push(slide);
            }
        }
        tracks
    }

    pub(super) fn len(&self) -> usize {
        self.hip.len()
    }

    /// Hip, knee or ankle (k = 0, 1, 2), the hip's or the knee's axis
    /// point (3, 4: with axes).
    pub(super) fn series(&mut self, k: usize) -> &mut Vec<[f64; 3]> {
        let mut tracks = self.tracks();
        let k = k.min(tracks.len() - 1);
        tracks.swap_remove(k)
    }

    /// Keeps the frames from `start` to `end` (s).
    pub(super) fn crop(&mut self, start: Option<f64>, end: Option<f64>) -> Result<(), TrialError> {
        let n = self.len();
        let first = start.map_or(0, |s| {
            ((s - self.t0) / self.dt - 1e-9).ceil().max(0.0) as usize
        });
        let last = end.map_or(n.saturating_sub(1), |e| {
            (((e - self.t0) / self.dt + 1e-9).floor().max(-1.0) as isize).min(n as isize - 1)
                as usize
        });
        if first >= n || last < first + 3 {
            return Err(data_error(
                &self.file,
                "Time",
                format!(
                    "the range {:?} to {:?} s leaves fewer than 4 frames of {} to {} s",
                    start,
                    end,
                    self.t0,
                    self.t0 + (n - 1) as f64 * self.dt
                ),
            ));
        }
        for s in self.tracks() {
            *s = s[first..=last].to_vec();
        }
        self.t0 += first as f64 * self.dt;
        Ok(())
    }

    /// Where the joint centres have gaps, keeps the longest stretch of
    /// frames without one (and says so); an error if it is under 4 frames.
    pub(super) fn keep_longest_window(&mut self, notes: &mut Vec<Note>) -> Result<(), TrialError> {
        let n = self.len();
        let tracks = self.tracks();
        let valid: Vec<bool> = (0..n)
            .map(|i| tracks.iter().all(|s| s[i].iter().all(|v| v.is_finite())))
            .collect();
        let (mut best, mut run_start) = ((0, 0), 0);
        for i in 0..=valid.len() {
            if i == valid.len() || !valid[i] {
                if i - run_start > best.1 - best.0 {
                    best = (run_start, i);
                }
                run_start = i + 1;
            }
        }
        if best.1 - best.0 == valid.len() {
            return Ok(());
        }
        if best.1 - best.0 < 4 {
            // Which centres are missing, and how often: a file whose
            // points all read invalid says so, rather than only that no
            // window is left.
            let missing: Vec<String> = self
                .names
                .iter()
                .zip([&self.hip, &self.knee, &self.ankle])
                .map(|(name, series)| {
                    let gaps = series
                        .iter()
                        .filter(|v| !v.iter().all(|x| x.is_finite()))
                        .count();
                    format!("{name} missing in {gaps} of {n} frames")
                })
                .collect();
            return Err(data_error(
                &self.file,
                self.names.join(", "),
                format!(
                    "no 4 consecutive frames have all three joint centres (the longest stretch has {}): {}; a missing sample is one the file leaves empty or marks invalid (in a C3D file, a negative residual word)",
                    best.1 - best.0,
                    missing.join(", ")
                ),
            ));
        }
        let (t0, dt) = (self.t0, self.dt);
        self.crop(
            Some(t0 + best.0 as f64 * dt),
            Some(t0 + (best.1 - 1) as f64 * dt),
        )?;
        notes.push(Note::from(format!(
            "the joint centres have gaps: analysing the longest stretch without one, {:.4} to {:.4} s ({} of {} frames)",
            t0 + best.0 as f64 * dt,
            t0 + (best.1 - 1) as f64 * dt,
            best.1 - best.0,
            valid.len()
        )));
        Ok(())
    }

    /// Gaps: filled when at most `max` frames long and inside the record
    /// (and said), else an error with the time range and what to change.
    pub(super) fn fill_gaps_or_refuse(
        &mut self,
        max: usize,
        notes: &mut Vec<Note>,
    ) -> Result<(), TrialError> {
        let mut filled = 0;
        let tracks = self.tracks().len();
        for k in 0..tracks {
            for a in 0..3 {
                let mut x: Vec<f64> = self.series(k).iter().map(|v| v[a]).collect();
                let missing = x.iter().filter(|v| v.is_nan()).count();
                if let Some((start, len)) = fill_gaps(&mut x, max) {
                    let interior = start > 0 && start + len < x.len();
                    let name = match (&self.axes, k) {
                        (Some(axes), 3 | 4) => axes.names[k - 3].clone(),
                        (Some(axes), _) if k > 4 => axes
                            .knee_slide
                            .as_ref()
                            .map_or(String::new(), |(n, _)| n.clone()),
                        _ => self.names[k].clone(),
                    };
                    return Err(hinted(
                        &self.file,
                        &name,
                        format!(
                            "no value from {:.4} to {:.4} s ({len} frames)",
                            self.time_of(start),
                            self.time_of(start + len - 1),
                        ),
                        if interior {
                            Hint::FillGaps { frames: len }
                        } else {
                            Hint::Window
                        },
                    ));
                }
                filled += missing;
                for (v, y) in self.series(k).iter_mut().zip(x) {
                    v[a] = y;
                }
            }
        }
        if filled > 0 {
            notes.push(Note::from(format!(
                "filled {filled} missing coordinate values by linear interpolation (gaps of up to {max} frames)"
            )));
        }
        Ok(())
    }

    fn time_of(&self, i: usize) -> f64 {
        self.t0 + i as f64 * self.dt
    }
}

/// Fills the gaps of one coordinate series that are at most `max` samples
/// long and inside the record; returns the first gap it cannot fill as
/// (first index, length).
pub(super) fn fill_gaps(x: &mut [f64], max: usize) -> Option<(usize, usize)> {
    let n = x.len();
    let mut i = 0;
    while i < n {
        if x[i].is_finite() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && !x[i].is_finite() {
            i += 1;
        }
        let len = i - start;
        if start == 0 || i == n || len > max {
            return Some((start, len));
        }
        let (a, b) = (x[start - 1], x[i]);
        for k in 0..len {
            x[start + k] = a + (b - a) * (k + 1) as f64 / (len + 1) as f64;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file whose hip reads invalid everywhere (a C3D writer whose
    /// residual words the reader took for gaps, say) names the centre and
    /// how many of its frames are missing, not only that no window is left.
    #[test]
    fn too_few_complete_frames_says_which_centres_are_missing_and_how_often() {
        let n = 10;
        let point = |k: usize| [0.1 * k as f64, 1.0, 0.0];
        let mut centres = JointCentres {
            file: PathBuf::from("trial.c3d"),
            names: ["RHJC", "RKJC", "RAJC"].map(str::to_owned),
            t0: 0.0,
            dt: 0.01,
            hip: vec![[f64::NAN; 3]; n],
            knee: (0..n).map(point).collect(),
            ankle: (0..n)
                .map(|k| if k == 4 { [f64::NAN; 3] } else { point(k) })
                .collect(),
            unit: "m".into(),
            unit_metres: 1.0,
            axes: None,
        };
        let why = centres
            .keep_longest_window(&mut Vec::new())
            .unwrap_err()
            .to_string();
        assert!(why.contains("the longest stretch has 0"), "{why}");
        assert!(why.contains("RHJC missing in 10 of 10 frames"), "{why}");
        assert!(why.contains("RKJC missing in 0 of 10 frames"), "{why}");
        assert!(why.contains("RAJC missing in 1 of 10 frames"), "{why}");
        assert!(why.contains("negative residual word"), "{why}");
    }
}
