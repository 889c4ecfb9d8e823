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

use crate::gait::{self, EventKind, GaitError, Markers, Trajectory, ZeroLagLowpass};
use crate::model::Inputs;
use crate::opensim::LengthUnit;
use crate::vec3::{cross, dot, sub};
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What is wrong with a trial, with the file and the column it is in.
#[derive(Debug, Error)]
pub enum TrialError {
    #[error("{file}: {column}: {message}")]
    Data {
        file: PathBuf,
        column: String,
        message: String,
    },
    #[error(transparent)]
    Gait(#[from] GaitError),
}

fn data_error(file: &Path, column: impl Into<String>, message: impl Into<String>) -> TrialError {
    TrialError::Data {
        file: file.to_owned(),
        column: column.into(),
        message: message.into(),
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
    fn unit(self) -> [f64; 3] {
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
            return Err(data_error(
                &self.file,
                "time",
                format!(
                    "time {} s is off the uniform grid of {dt} s: a non-uniform record cannot be low-passed (leave out --grf-lowpass)",
                    self.time[i]
                ),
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
    /// Low-pass the joint centres (6 Hz zero-lag Butterworth, as for
    /// Winter's data and as OpenSim's ID setup filters its coordinates).
    pub filter: bool,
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
            filter: true,
            grf_lowpass: None,
            force_threshold: 20.0,
            start: None,
            end: None,
            longest_window: false,
            events: None,
        }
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
    pub notes: Vec<String>,
}

impl Trial {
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

/// Fills the gaps of one coordinate series that are at most `max` samples
/// long and inside the record; returns the first gap it cannot fill as
/// (first index, length).
fn fill_gaps(x: &mut [f64], max: usize) -> Option<(usize, usize)> {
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

fn mean(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v;
        n += 1;
    }
    s / n as f64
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
                data_error(
                    file,
                    name,
                    format!(
                        "no such marker; the file has {} (name the joint centres with --hip, --knee, --ankle; a trial without joint-centre markers gets them from the model's pose: examples/opensim_joint_centres.py runs OpenSim's IK and writes them)",
                        trc.markers.join(", ")
                    ),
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

    fn len(&self) -> usize {
        self.hip.len()
    }

    /// Hip, knee or ankle (k = 0, 1, 2).
    fn series(&mut self, k: usize) -> &mut Vec<[f64; 3]> {
        match k {
            0 => &mut self.hip,
            1 => &mut self.knee,
            _ => &mut self.ankle,
        }
    }

    /// Keeps the frames from `start` to `end` (s).
    fn crop(&mut self, start: Option<f64>, end: Option<f64>) -> Result<(), TrialError> {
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
}

/// Builds the trial: checks, axes, sagittal projection, kinematics, the
/// force at the frames, events and strides.
pub fn build(
    mut centres: JointCentres,
    force: Option<ForceRecord>,
    options: &TrialOptions,
) -> Result<Trial, TrialError> {
    let mut notes = Vec::new();
    let file = centres.file.clone();
    centres.crop(options.start, options.end)?;
    if options.longest_window {
        let valid: Vec<bool> = (0..centres.len())
            .map(|i| {
                [&centres.hip, &centres.knee, &centres.ankle]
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
        if best.1 - best.0 < valid.len() {
            if best.1 - best.0 < 4 {
                return Err(data_error(
                    &file,
                    centres.names.join(", "),
                    "no 4 consecutive frames have all three joint centres",
                ));
            }
            let (t0, dt) = (centres.t0, centres.dt);
            centres.crop(
                Some(t0 + best.0 as f64 * dt),
                Some(t0 + (best.1 - 1) as f64 * dt),
            )?;
            notes.push(format!(
                "the joint centres have gaps: analysing the longest stretch without one, {:.4} to {:.4} s ({} of {} frames)",
                t0 + best.0 as f64 * dt,
                t0 + (best.1 - 1) as f64 * dt,
                best.1 - best.0,
                valid.len()
            ));
        }
    }

    // Gaps: filled when short and asked for, else an error with the range.
    let time_of = |i: usize, c: &JointCentres| c.t0 + i as f64 * c.dt;
    let mut filled = 0;
    for k in 0..3 {
        for a in 0..3 {
            let mut x: Vec<f64> = centres.series(k).iter().map(|v| v[a]).collect();
            let missing = x.iter().filter(|v| v.is_nan()).count();
            if let Some((start, len)) = fill_gaps(&mut x, options.fill_gaps) {
                let interior = start > 0 && start + len < x.len();
                return Err(data_error(
                    &file,
                    &centres.names[k],
                    format!(
                        "no value from {:.4} to {:.4} s ({len} frames); {}",
                        time_of(start, &centres),
                        time_of(start + len - 1, &centres),
                        if interior {
                            format!(
                                "pass --fill-gaps {len} to interpolate gaps of up to {len} frames, or --start/--end to analyse the frames around it"
                            )
                        } else {
                            "the record begins or ends in the gap: pass --start/--end to leave it out".into()
                        }
                    ),
                ));
            }
            filled += missing;
            for (v, y) in centres.series(k).iter_mut().zip(x) {
                v[a] = y;
            }
        }
    }
    if filled > 0 {
        notes.push(format!(
            "filled {filled} missing coordinate values by linear interpolation (gaps of up to {} frames)",
            options.fill_gaps
        ));
    }

    // Units: a thigh or shank far from 0.2–0.7 m means a wrong unit.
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
            // The file's numbers read in another unit.
            let raw = value / centres.unit_metres;
            let hint = [(1e-3, "mm"), (1e-2, "cm"), (1.0, "m")]
                .iter()
                .find(|(s, _)| (0.2..=0.7).contains(&(raw * s)))
                .map(|(s, u)| {
                    format!(
                        " ({:.3} m if the numbers were in {u}: pass --marker-unit {u})",
                        raw * s
                    )
                })
                .unwrap_or_default();
            return Err(data_error(
                &file,
                columns,
                format!(
                    "the {segment} is {value:.4} m long on average, far from 0.2–0.7 m: the file's unit ({}) looks wrong{hint}",
                    centres.unit
                ),
            ));
        }
    }

    // The vertical axis: the hip is highest above the ankle along it.
    let height = |a: usize| {
        mean(
            centres
                .hip
                .iter()
                .zip(&centres.ankle)
                .map(|(h, k)| h[a] - k[a]),
        )
    };
    let up = match options.up {
        Some(axis) => {
            let h = height(axis.index) * if axis.negative { -1.0 } else { 1.0 };
            if h < 0.3 {
                return Err(data_error(
                    &file,
                    &centres.names[0],
                    format!(
                        "with {axis} as the vertical axis the hip is {h:.3} m above the ankle on average: not a standing leg; leave out --vertical to detect it"
                    ),
                ));
            }
            axis
        }
        None => {
            let index = (0..3)
                .max_by(|&a, &b| height(a).abs().total_cmp(&height(b).abs()))
                .expect("three axes");
            let axis = Axis {
                index,
                negative: height(index) < 0.0,
            };
            if height(index).abs() < 0.3 {
                return Err(data_error(
                    &file,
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
                notes.push(format!(
                    "vertical axis: {axis} (detected; pass --vertical to choose)"
                ));
            }
            axis
        }
    };

    // Walking direction: the horizontal axis along which the ankle swings
    // relative to the hip; its sign from the swing, the fastest motion of
    // the ankle relative to the hip (forward, on a treadmill too).
    let relative = |a: usize| -> Vec<f64> {
        centres
            .ankle
            .iter()
            .zip(&centres.hip)
            .map(|(k, h)| k[a] - h[a])
            .collect()
    };
    let forward = match options.forward {
        Some(axis) if axis.index == up.index => {
            return Err(data_error(
                &file,
                &centres.names[2],
                format!("--forward {axis} is the vertical axis {up}: choose a horizontal one"),
            ));
        }
        Some(axis) => axis,
        None => {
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
            let r = relative(index);
            let v: Vec<f64> = r.windows(2).map(|w| (w[1] - w[0]) / centres.dt).collect();
            let fastest_forward = v.iter().cloned().fold(0.0, f64::max);
            let fastest_back = -v.iter().cloned().fold(0.0, f64::min);
            let by_swing = fastest_back > fastest_forward;
            // The force's braking and propulsion decide where there is a
            // force: the ankle's swing misleads on a short window (subject01
            // from 0.6 to 1.0 s) and on a treadmill at running speed.
            let by_force = force
                .as_ref()
                .and_then(|f| direction_from_force(f, index, up, options.force_threshold));
            let negative = by_force.unwrap_or(by_swing);
            let axis = Axis { index, negative };
            let cue = match by_force {
                Some(f) if f != by_swing => {
                    "detected from the braking and propulsion of the force in each stance, where the ankle's swing pointed the other way"
                }
                Some(_) => "detected from the braking and propulsion of the force in each stance",
                None => "detected from the swing of the ankle",
            };
            if axis
                != (Axis {
                    index: 0,
                    negative: false,
                })
                || by_force.is_some_and(|f| f != by_swing)
            {
                notes.push(format!(
                    "walking direction: {axis} ({cue}; pass --forward to choose){}",
                    if axis.negative {
                        ", mirrored so that the model's x points forward"
                    } else {
                        ""
                    }
                ));
            }
            axis
        }
    };
    let (e_f, e_u) = (forward.unit(), up.unit());
    let lateral = cross(e_f, e_u);

    let plane = |s: &[[f64; 3]]| Trajectory {
        x: s.iter().map(|p| dot(*p, e_f)).collect(),
        y: s.iter().map(|p| dot(*p, e_u)).collect(),
    };
    let markers = Markers {
        dt: centres.dt,
        t0: centres.t0,
        hip: plane(&centres.hip),
        knee: plane(&centres.knee),
        ankle: plane(&centres.ankle),
        heel: None,
        toe: None,
    };
    // Low-passed once: the kinematics, and the knee the force's point is
    // taken from.
    let smoothed = if options.filter {
        markers.lowpassed()?
    } else {
        markers.clone()
    };
    let mut kinematics = gait::Kinematics::from_markers(&smoothed, false)?;

    let mut events = Vec::new();
    let mut strides = Vec::new();
    let mut sagittal = None;
    let mut markers = markers;
    if let Some(mut record) = force {
        if let Some(cutoff) = options.grf_lowpass {
            record.lowpass(cutoff)?;
        }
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
            notes.push(format!(
                "the force record covers {g0} to {g1} s: analysing the frames from {} to {} s only",
                kinematics.time[a], kinematics.time[b]
            ));
            kinematics = kinematics.window(a..=b);
            let cut = |t: &Trajectory| Trajectory {
                x: t.x[a..=b].to_vec(),
                y: t.y[a..=b].to_vec(),
            };
            markers = Markers {
                t0: kinematics.time[0],
                hip: cut(&markers.hip),
                knee: cut(&markers.knee),
                ankle: cut(&markers.ankle),
                ..markers
            };
        }
        // The knee where the kinematics place it (after their low-pass).
        let (kx, ky) = (&smoothed.knee.x, &smoothed.knee.y);
        let offset = ((kinematics.time[0] - centres.t0) / centres.dt).round() as usize;
        let mut f = SagittalForce::default();
        let mut folded = false;
        for (i, &t) in kinematics.time.iter().enumerate() {
            let (force, point, torque) = record.at(t);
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
            notes.push(format!(
                "the free torque's component about the lateral axis ({}) is folded into the point where the force acts",
                record.columns[2]
            ));
        }
        sagittal = Some(f);

        // Events from the vertical force, on the record's own samples.
        let vertical: Vec<f64> = record.force.iter().map(|v| dot(*v, e_u)).collect();
        events = force_events(&record.time, &vertical, options.force_threshold);
    }
    if let Some(given) = &options.events {
        events = given.clone();
    }
    if let Some(force) = &sagittal {
        let (t_first, t_last) = (kinematics.time[0], kinematics.time[kinematics.len() - 1]);
        for w in events.windows(3) {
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
                match unloaded_in_stance(&stride, &kinematics.time, &force.f2, options.force_threshold) {
                    None => strides.push(stride),
                    Some(t) => notes.push(format!(
                        "the stride from {:.3} to {:.3} s is left out: its stance is not on the force record (vertical force below {} N at {t:.3} s, inside the stance from {:.3} to {:.3} s)",
                        stride.heel_strike,
                        stride.next_heel_strike,
                        options.force_threshold,
                        stride.heel_strike,
                        stride.toe_off
                    )),
                }
            }
        }
    }

    Ok(Trial {
        markers,
        kinematics,
        force: sagittal,
        events,
        strides,
        forward,
        up,
        thigh_length: thigh,
        shank_length: shank,
        notes,
    })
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
/// and divided by the sum of its magnitudes: a clear sign is beyond ±0.2.
/// None without a complete stance or with no clear sign.
fn direction_from_force(
    record: &ForceRecord,
    index: usize,
    up: Axis,
    threshold: f64,
) -> Option<bool> {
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
    let cue = signed / magnitude;
    (magnitude > 0.0 && cue.abs() > 0.2).then_some(cue < 0.0)
}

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

/// The C3D side of the reading layer: joint centres by name, the leg's
/// events from the EVENT group, and the force plates that carry the leg's
/// foot combined into one force record.
pub mod c3d {
    use super::{Event, ForceRecord, JointCentres, Leg, TrialError, data_error};
    use crate::c3d::C3dFile;
    use crate::forceplate::{self, PlateOptions, PlateRecord};
    use crate::gait::EventKind;
    use crate::vec3::{cross, dot, sub};

    /// Joint-centre names tried in order when none are given: Plug-in
    /// Gait's (or any model's) joint centres, Plug-in Gait's segment points
    /// (femur proximal = hip centre, femur origin = knee centre, tibia
    /// origin = ankle centre), Winter's names.
    pub fn default_names(c3d: &C3dFile, leg: Leg) -> Option<[String; 3]> {
        let s = match leg {
            Leg::Right => "R",
            Leg::Left => "L",
        };
        let candidates = [
            [format!("{s}HJC"), format!("{s}KJC"), format!("{s}AJC")],
            [format!("{s}FEP"), format!("{s}FEO"), format!("{s}TIO")],
            ["HIP", "KNEE", "ANKLE"].map(|j| format!("{} {j}", leg.word())),
        ];
        candidates
            .into_iter()
            .find(|names| names.iter().all(|n| c3d.point_index(n).is_some()))
    }

    /// The other leg's name for a joint-centre name (R… ↔ L…, RIGHT ↔ LEFT).
    pub fn other_side(name: &str) -> Option<String> {
        let (prefix, rest) = match name.rsplit_once(':') {
            Some((p, r)) => (format!("{p}:"), r),
            None => (String::new(), name),
        };
        let swapped = if let Some(r) = rest.strip_prefix("RIGHT") {
            format!("LEFT{r}")
        } else if let Some(r) = rest.strip_prefix("LEFT") {
            format!("RIGHT{r}")
        } else if let Some(r) = rest.strip_prefix('R') {
            format!("L{r}")
        } else if let Some(r) = rest.strip_prefix('L') {
            format!("R{r}")
        } else {
            return None;
        };
        Some(format!("{prefix}{swapped}"))
    }

    impl JointCentres {
        /// The joint centres `names` (hip, knee, ankle) of a C3D file, m.
        pub fn from_c3d(c3d: &C3dFile, names: [&str; 3]) -> Result<Self, TrialError> {
            let metres = c3d
                .point_metres()
                .map_err(|e| data_error(&c3d.file, "POINT:UNITS", e.to_string()))?;
            let mut series = Vec::new();
            for name in names {
                let p = c3d.point(name).ok_or_else(|| {
                    data_error(
                        &c3d.file,
                        name,
                        format!(
                            "no such point; the file has {} (name the joint centres with --hip, --knee, --ankle)",
                            c3d.point_labels.join(", ")
                        ),
                    )
                })?;
                series.push(
                    p.into_iter()
                        .map(|v| v.map(|x| x * metres))
                        .collect::<Vec<_>>(),
                );
            }
            if c3d.points.len() < 4 {
                return Err(data_error(
                    &c3d.file,
                    "POINT",
                    format!("{} frames: need at least 4", c3d.points.len()),
                ));
            }
            let mut it = series.into_iter();
            let mut next = || it.next().expect("three points");
            Ok(JointCentres {
                file: c3d.file.clone(),
                names: names.map(str::to_owned),
                t0: c3d.frame_time(0),
                dt: 1.0 / c3d.point_rate,
                hip: next(),
                knee: next(),
                ankle: next(),
                unit: c3d.point_unit.clone(),
                unit_metres: metres,
            })
        }
    }

    /// The leg's foot strikes and foot offs of the EVENT group, in time order.
    pub fn events(c3d: &C3dFile, leg: Leg) -> Vec<Event> {
        let side = leg.to_string();
        let mut out: Vec<Event> = c3d
            .events
            .iter()
            .filter(|e| e.context.eq_ignore_ascii_case(&side))
            .filter_map(|e| {
                let kind = match e.label.to_ascii_lowercase().as_str() {
                    "foot strike" | "heel strike" => EventKind::HeelStrike,
                    "foot off" | "toe off" => EventKind::ToeOff,
                    _ => return None,
                };
                Some(Event { kind, time: e.time })
            })
            .collect();
        out.sort_by(|a, b| a.time.total_cmp(&b.time));
        out
    }

    /// The force plates under the leg's foot, combined.
    #[derive(Debug, Clone)]
    pub struct LegForce {
        pub record: ForceRecord,
        /// The plates (1-based) assigned to the leg, and to the other foot.
        pub plates: Vec<usize>,
        pub other_plates: Vec<usize>,
        /// Body mass from the plates (kg), when one complete stance of each
        /// foot is on them: their vertical impulse / (g × stride time).
        pub impulses: Vec<(usize, f64)>,
        pub notes: Vec<String>,
    }

    fn horizontal_distance(a: [f64; 3], b: [f64; 3], up: [f64; 3]) -> f64 {
        let d = sub(a, b);
        let h = sub(d, up.map(|u| u * dot(d, up)));
        dot(h, h).sqrt()
    }

    fn median(mut v: Vec<f64>) -> Option<f64> {
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(v[v.len() / 2])
    }

    /// Each plate is the leg's when, while it is loaded, its centre of
    /// pressure is within 0.3 m (horizontally, median) of the leg's ankle
    /// and nearer to it than to the other ankle.
    pub fn leg_force(
        c3d: &C3dFile,
        ankle: &[[f64; 3]],
        other_ankle: Option<&[[f64; 3]]>,
        options: &PlateOptions,
    ) -> Result<Option<LegForce>, TrialError> {
        let plates = forceplate::plates(c3d)
            .map_err(|e| data_error(&c3d.file, "FORCE_PLATFORM", e.to_string()))?;
        if plates.is_empty() {
            return Ok(None);
        }
        let mut records: Vec<PlateRecord> = Vec::new();
        for p in &plates {
            records.push(forceplate::record(c3d, p, options).map_err(|e| {
                // The file is named once, here: a format error of this
                // file gives only its message.
                let why = match e {
                    crate::c3d::C3dError::Format { file, message } if file == c3d.file => message,
                    other => other.to_string(),
                };
                data_error(&c3d.file, format!("force plate {}", p.number), why)
            })?);
        }
        let frame_of = |t: f64| -> usize {
            (((t - c3d.frame_time(0)) * c3d.point_rate).round().max(0.0) as usize)
                .min(ankle.len() - 1)
        };
        let mut mine = Vec::new();
        let mut other = Vec::new();
        let mut notes = Vec::new();
        for r in &records {
            let distances = |a: &[[f64; 3]]| -> Vec<f64> {
                r.time
                    .iter()
                    .zip(&r.cop)
                    .filter(|(_, c)| c[0].is_finite())
                    .map(|(t, c)| (*c, a[frame_of(*t)]))
                    .filter(|(_, a)| a.iter().all(|v| v.is_finite()))
                    .map(|(c, a)| horizontal_distance(c, a, r.normal))
                    .collect()
            };
            let Some(d) = median(distances(ankle)) else {
                continue;
            };
            let d_other = other_ankle.and_then(|a| median(distances(a)));
            if d < 0.3 && d_other.is_none_or(|o| d < o) {
                mine.push(r.number);
            } else {
                other.push(r.number);
            }
            notes.push(format!(
                "force plate {}: centre of pressure {:.3} m from this ankle{} (median while loaded): {}",
                r.number,
                d,
                d_other.map_or(String::new(), |o| format!(", {o:.3} m from the other")),
                if mine.last() == Some(&r.number) { "under this foot" } else { "not this foot's" }
            ));
        }
        let n = records[0].time.len();
        let mut record = ForceRecord {
            file: c3d.file.clone(),
            columns: [
                "the plates' forces".into(),
                "the plates' centres of pressure".into(),
                "the plates' free moments".into(),
            ],
            time: records[0].time.clone(),
            force: vec![[0.0; 3]; n],
            point: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
        };
        // Where the leg's plates are loaded: the sum of their forces, at
        // the most loaded one's centre of pressure, with the others'
        // moments about it and every free moment as the torque.
        for i in 0..n {
            let loaded: Vec<&PlateRecord> = records
                .iter()
                .filter(|r| mine.contains(&r.number) && r.cop[i][0].is_finite())
                .collect();
            let Some(main) = loaded.iter().max_by(|a, b| {
                let up = |r: &PlateRecord| {
                    r.force[i]
                        .iter()
                        .zip(r.normal)
                        .map(|(f, n)| f * n)
                        .sum::<f64>()
                };
                up(a).total_cmp(&up(b))
            }) else {
                continue;
            };
            let p = main.cop[i];
            let mut f = [0.0; 3];
            let mut t = [0.0; 3];
            for r in &loaded {
                let (c, fr) = (r.cop[i], r.force[i]);
                let m = cross(sub(c, p), fr);
                for a in 0..3 {
                    f[a] += fr[a];
                    t[a] += m[a] + r.free_moment[i] * r.normal[a];
                }
            }
            record.force[i] = f;
            record.point[i] = p;
            record.torque[i] = t;
        }
        // One complete contact per plate (unloaded at both ends of the
        // record): its vertical impulse, for the body mass.
        let dt = 1.0 / c3d.analog_rate;
        let mut impulses = Vec::new();
        for r in &records {
            let loaded: Vec<bool> = r.cop.iter().map(|c| c[0].is_finite()).collect();
            let starts = loaded.windows(2).filter(|w| !w[0] && w[1]).count();
            if starts == 1 && !loaded[0] && !loaded[n - 1] {
                let impulse: f64 = r
                    .force
                    .iter()
                    .zip(&loaded)
                    .filter(|(_, l)| **l)
                    .map(|(f, _)| f.iter().zip(r.normal).map(|(a, b)| a * b).sum::<f64>() * dt)
                    .sum();
                impulses.push((r.number, impulse));
            }
        }
        if mine.is_empty() {
            notes.push("no force plate carries this foot: the force is zero".into());
        }
        notes.push(format!(
            "forces of plates carrying less than {} N are left out (their centre of pressure is undefined)",
            options.threshold
        ));
        Ok(Some(LegForce {
            record,
            plates: mine,
            other_plates: other,
            impulses,
            notes,
        }))
    }

    impl LegForce {
        /// Body mass from one complete stance of each foot on the plates
        /// and the leg's stride time: over a stride each foot has one
        /// stance, and the vertical impulse of the two equals m g T.
        pub fn body_mass(&self, stride_time: f64) -> Option<f64> {
            let of = |plates: &[usize]| -> Option<f64> {
                let found: Vec<f64> = self
                    .impulses
                    .iter()
                    .filter(|(p, _)| plates.contains(p))
                    .map(|(_, i)| *i)
                    .collect();
                (found.len() == 1).then(|| found[0])
            };
            let total = of(&self.plates)? + of(&self.other_plates)?;
            (stride_time > 0.0).then(|| total / (9.81 * stride_time))
        }
    }
}
