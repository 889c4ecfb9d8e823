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
        })
    }

    pub(super) fn len(&self) -> usize {
        self.hip.len()
    }

    /// Hip, knee or ankle (k = 0, 1, 2).
    pub(super) fn series(&mut self, k: usize) -> &mut Vec<[f64; 3]> {
        match k {
            0 => &mut self.hip,
            1 => &mut self.knee,
            _ => &mut self.ankle,
        }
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
        for s in [&mut self.hip, &mut self.knee, &mut self.ankle] {
            *s = s[first..=last].to_vec();
        }
        self.t0 += first as f64 * self.dt;
        Ok(())
    }

    /// Where the joint centres have gaps, keeps the longest stretch of
    /// frames without one (and says so); an error if it is under 4 frames.
    pub(super) fn keep_longest_window(&mut self, notes: &mut Vec<Note>) -> Result<(), TrialError> {
        let valid: Vec<bool> = (0..self.len())
            .map(|i| {
                [&self.hip, &self.knee, &self.ankle]
                    .iter()
                    .all(|s| s[i].iter().all(|v| v.is_finite()))
            })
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
            return Err(data_error(
                &self.file,
                self.names.join(", "),
                "no 4 consecutive frames have all three joint centres",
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
        for k in 0..3 {
            for a in 0..3 {
                let mut x: Vec<f64> = self.series(k).iter().map(|v| v[a]).collect();
                let missing = x.iter().filter(|v| v.is_nan()).count();
                if let Some((start, len)) = fill_gaps(&mut x, max) {
                    let interior = start > 0 && start + len < x.len();
                    return Err(hinted(
                        &self.file,
                        &self.names[k],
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
