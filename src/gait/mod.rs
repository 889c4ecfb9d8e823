//! Normal-gait kinematics from marker data (docs/model.md §6): reading Winter's
//! Table A.1 and plain CSV, zero-lag Butterworth filtering, segment angles,
//! finite-difference derivatives, hip accelerations and gait events.

use crate::model::Inputs;
use crate::text::{
    self, NumericTable, TextError, column, read_numeric_table, read_text, uniform_grid,
};
use std::f64::consts::PI;
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Winter's Table A.1, bundled (see data/README.md for its source).
pub(crate) const WINTER_TABLE_A1: &str = include_str!("../../data/WinterTableA1.txt");

/// Winter's sampling interval: the TIME column is this grid rounded to 1 ms.
pub const WINTER_DT: f64 = 0.0143;
/// Cut-off of the zero-lag low-pass filter, Hz.
pub(crate) const CUTOFF_HZ: f64 = 6.0;
/// Samples of odd-reflection padding at each end (scipy's default 3·max(len a, len b)).
pub(crate) const PAD_LEN: usize = 9;

/// Errors of reading and processing gait data.
#[derive(Debug, Error)]
pub enum GaitError {
    #[error("{file}: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        file: PathBuf,
        line: u64,
        column: usize,
        message: String,
    },
    #[error("{file}: no marker {marker} (need {needed})")]
    MissingMarker {
        file: PathBuf,
        marker: String,
        needed: &'static str,
    },
    #[error("{file}:{line}: time {time} s is off the uniform grid (expected {expected} s)")]
    NonUniformSampling {
        file: PathBuf,
        line: u64,
        time: f64,
        expected: f64,
    },
    #[error("{what}: {samples} samples, need at least {needed}")]
    TooShort {
        what: &'static str,
        samples: usize,
        needed: usize,
    },
    #[error("cannot filter: {reason}")]
    Filter { reason: String },
}

/// A text table's error as the gait toolkit's (the same variants).
impl From<TextError> for GaitError {
    fn from(e: TextError) -> Self {
        match e {
            TextError::Io { file, source } => GaitError::Io { file, source },
            TextError::Parse {
                file,
                line,
                column,
                message,
            } => GaitError::Parse {
                file,
                line,
                column,
                message,
            },
            TextError::NonUniformSampling {
                file,
                line,
                time,
                expected,
            } => GaitError::NonUniformSampling {
                file,
                line,
                time,
                expected,
            },
            TextError::TooShort {
                what,
                samples,
                needed,
            } => GaitError::TooShort {
                what,
                samples,
                needed,
            },
        }
    }
}

fn parse_error(file: &Path, line: u64, column: usize, message: impl Into<String>) -> GaitError {
    text::parse_error(file, line, column, message).into()
}

/// One marker's trajectory, m.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// The markers the model needs, uniformly sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct Markers {
    /// Sampling interval, s.
    pub dt: f64,
    /// Time of the first sample, s.
    pub t0: f64,
    /// Greater trochanter.
    pub hip: Trajectory,
    /// Lateral femoral condyle.
    pub knee: Trajectory,
    /// Lateral malleolus.
    pub ankle: Trajectory,
    /// Heel and toe, for gait events (optional in CSV input).
    pub heel: Option<Trajectory>,
    pub toe: Option<Trajectory>,
}

impl Markers {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.hip.x.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Enough samples to filter and differentiate (4), or why not.
    pub(crate) fn long_enough(&self) -> Result<(), GaitError> {
        if self.len() < 4 {
            return Err(GaitError::TooShort {
                what: "marker record",
                samples: self.len(),
                needed: 4,
            });
        }
        Ok(())
    }

    /// Reads Winter's Table A.1 format (quoted header, cm) or a CSV with a
    /// header `time, hip_x, hip_y, knee_x, knee_y, ankle_x, ankle_y` and
    /// optionally `heel_x, heel_y, toe_x, toe_y` (s and m), by content.
    pub fn read(path: &Path) -> Result<Self, GaitError> {
        Self::parse(path, &read_text(path)?)
    }

    /// Parses marker text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, GaitError> {
        if text.trim_start().starts_with('\'') {
            parse_winter(path, text)
        } else if text.starts_with("PathFileType") {
            // An OpenSim marker file read as CSV would fail on its header
            // with "not a number"; say what it is instead.
            Err(parse_error(
                path,
                1,
                1,
                "an OpenSim .trc marker file (its first line is PathFileType): this reader takes Winter's Table A.1 or a CSV with the columns time, hip_x, hip_y, knee_x, knee_y, ankle_x, ankle_y (heel_x, heel_y, toe_x, toe_y for the events); read the .trc through the trial reader, which names its markers, or convert it to such a CSV",
            ))
        } else {
            parse_marker_csv(path, text)
        }
    }
}

/// Marker names in Winter's file for the hip, knee, ankle, heel and toe.
const WINTER_MARKERS: [&str; 5] = [
    "RIGHT HIP",
    "RIGHT KNEE",
    "RIGHT ANKLE",
    "RIGHT HEEL",
    "RIGHT TOE",
];

fn parse_winter(file: &Path, text: &str) -> Result<Markers, GaitError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i as u64 + 1, l));
    let (_, header) = lines
        .next()
        .ok_or_else(|| parse_error(file, 1, 1, "empty file"))?;
    let names: Vec<&str> = header.split('\'').skip(1).step_by(2).collect();
    if names.len() < 2 || names[0] != "FRAME" || names[1] != "TIME" {
        return Err(parse_error(
            file,
            1,
            1,
            "expected a header 'FRAME' 'TIME' then marker names",
        ));
    }
    let markers = &names[2..];
    let mut index = [0usize; 5];
    for (slot, wanted) in index.iter_mut().zip(WINTER_MARKERS) {
        *slot =
            markers
                .iter()
                .position(|m| *m == wanted)
                .ok_or_else(|| GaitError::MissingMarker {
                    file: file.to_owned(),
                    marker: wanted.to_owned(),
                    needed: "the hip, knee, ankle, heel and toe markers",
                })?;
    }
    // The second line holds units.
    lines.next();
    let columns = 2 + 2 * markers.len();
    let mut rows: Vec<(u64, Vec<f64>)> = Vec::new();
    for (line_no, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let mut values = Vec::with_capacity(columns);
        for (col, field) in line.split_whitespace().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                parse_error(file, line_no, col + 1, format!("not a number: {field:?}"))
            })?;
            if !v.is_finite() {
                return Err(parse_error(file, line_no, col + 1, "value is not finite"));
            }
            values.push(v);
        }
        if values.len() != columns {
            return Err(parse_error(
                file,
                line_no,
                values.len().min(columns) + 1,
                format!("expected {columns} columns, found {}", values.len()),
            ));
        }
        rows.push((line_no, values));
    }
    for (k, (line_no, row)) in rows.iter().enumerate() {
        let expected = k as f64 * WINTER_DT;
        if (row[1] - expected).abs() > 0.5e-3 + 1e-9 {
            return Err(GaitError::NonUniformSampling {
                file: file.to_owned(),
                line: *line_no,
                time: row[1],
                expected,
            });
        }
    }
    // cm → m, divided so that the result is the correctly rounded value
    let traj = |m: usize| Trajectory {
        x: rows.iter().map(|(_, r)| r[2 + 2 * m] / 100.0).collect(),
        y: rows.iter().map(|(_, r)| r[3 + 2 * m] / 100.0).collect(),
    };
    Ok(Markers {
        dt: WINTER_DT,
        t0: 0.0,
        hip: traj(index[0]),
        knee: traj(index[1]),
        ankle: traj(index[2]),
        heel: Some(traj(index[3])),
        toe: Some(traj(index[4])),
    })
}

fn parse_marker_csv(file: &Path, text: &str) -> Result<Markers, GaitError> {
    let table = read_numeric_table(file, text)?;
    let header = &table.header;
    let lines = &table.lines;
    let need = |name: &str| -> Result<Vec<f64>, GaitError> {
        let i = column(file, header, name)?.ok_or_else(|| GaitError::MissingMarker {
            file: file.to_owned(),
            marker: name.to_owned(),
            needed: "columns time, hip_x, hip_y, knee_x, knee_y, ankle_x, ankle_y",
        })?;
        Ok(table.column(i))
    };
    let optional = |marker: &str| -> Result<Option<Trajectory>, GaitError> {
        let (x, y) = (format!("{marker}_x"), format!("{marker}_y"));
        match (column(file, header, &x)?, column(file, header, &y)?) {
            (Some(ix), Some(iy)) => Ok(Some(Trajectory {
                x: table.column(ix),
                y: table.column(iy),
            })),
            _ => Ok(None),
        }
    };
    let time = need("time")?;
    let (t0, dt) = uniform_grid(file, lines, &time)?;
    let markers = Markers {
        dt,
        t0,
        hip: Trajectory {
            x: need("hip_x")?,
            y: need("hip_y")?,
        },
        knee: Trajectory {
            x: need("knee_x")?,
            y: need("knee_y")?,
        },
        ankle: Trajectory {
            x: need("ankle_x")?,
            y: need("ankle_y")?,
        },
        heel: optional("heel")?,
        toe: optional("toe")?,
    };
    for (row, &line) in lines.iter().enumerate() {
        if let Some(col) = table.row(row).iter().position(|v| !v.is_finite()) {
            return Err(parse_error(
                file,
                line,
                col + 1,
                format!("row {}: column {} is not finite", row + 1, header[col]),
            ));
        }
    }
    Ok(markers)
}

/// First derivative: central differences inside, second-order one-sided at the ends.
pub fn first_derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| {
            if i == 0 {
                (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt)
            } else if i == n - 1 {
                (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt)
            } else {
                (x[i + 1] - x[i - 1]) / (2.0 * dt)
            }
        })
        .collect()
}

/// Second derivative: central differences inside, second-order one-sided at the ends.
pub fn second_derivative(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    let dt2 = dt * dt;
    (0..n)
        .map(|i| {
            if i == 0 {
                (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) / dt2
            } else if i == n - 1 {
                (2.0 * x[n - 1] - 5.0 * x[n - 2] + 4.0 * x[n - 3] - x[n - 4]) / dt2
            } else {
                (x[i + 1] - 2.0 * x[i] + x[i - 1]) / dt2
            }
        })
        .collect()
}

/// Removes 2π jumps between consecutive samples (as numpy's `unwrap`).
pub fn unwrap(angles: &mut [f64]) {
    let mut correction = 0.0;
    let mut previous = angles.first().copied().unwrap_or(0.0);
    for a in angles.iter_mut().skip(1) {
        let raw = *a;
        let jump = raw - previous;
        if jump.abs() > PI {
            correction -= 2.0 * PI * (jump / (2.0 * PI)).round();
        }
        previous = raw;
        *a = raw + correction;
    }
}

/// Absolute angle of the segment from proximal P to distal D (docs/model.md §1).
pub fn segment_angle(px: f64, py: f64, dx: f64, dy: f64) -> f64 {
    (dx - px).atan2(py - dy)
}

/// A segment's angle at every sample, from its proximal to its distal
/// point, unwrapped.
pub(crate) fn segment_angles(proximal: &Trajectory, distal: &Trajectory) -> Vec<f64> {
    let mut theta: Vec<f64> = (0..proximal.x.len())
        .map(|i| segment_angle(proximal.x[i], proximal.y[i], distal.x[i], distal.y[i]))
        .collect();
    unwrap(&mut theta);
    theta
}

/// Kinematics of the leg, one entry per sample, in SI units.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematics {
    pub time: Vec<f64>,
    pub theta1: Vec<f64>,
    pub theta2: Vec<f64>,
    pub omega1: Vec<f64>,
    pub omega2: Vec<f64>,
    pub alpha1: Vec<f64>,
    pub alpha2: Vec<f64>,
    pub hip_ax: Vec<f64>,
    pub hip_ay: Vec<f64>,
}

/// The kinematics CSV's columns, named like the FMU's inputs.
pub const KINEMATICS_COLUMNS: [&str; 9] = [
    "time", "theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay",
];

/// The columns of [`KINEMATICS_COLUMNS`] in a header, in that order: the
/// kinematics format's one check that they are there, once each.
pub fn kinematics_columns(
    path: &Path,
    header: &[String],
) -> Result<[usize; KINEMATICS_COLUMNS.len()], GaitError> {
    let mut found = [0; KINEMATICS_COLUMNS.len()];
    for (slot, name) in found.iter_mut().zip(KINEMATICS_COLUMNS) {
        *slot = column(path, header, name)?.ok_or_else(|| GaitError::MissingMarker {
            file: path.to_owned(),
            marker: name.to_owned(),
            needed: "the kinematics columns time, theta1, theta2, omega1, omega2, alpha1, alpha2, hip_ax, hip_ay",
        })?;
    }
    Ok(found)
}

impl Kinematics {
    /// Angles, rates and hip accelerations from markers, low-passed first
    /// unless `filter` is false.
    pub fn from_markers(m: &Markers, filter: bool) -> Result<Self, GaitError> {
        if filter {
            Self::from_markers(&m.lowpassed()?, false)
        } else {
            Self::from_smoothed(m)
        }
    }

    /// Angles, rates and hip accelerations from markers as they are.
    fn from_smoothed(m: &Markers) -> Result<Self, GaitError> {
        m.long_enough()?;
        let n = m.len();
        let (hx, hy) = (&m.hip.x, &m.hip.y);
        let theta1 = segment_angles(&m.hip, &m.knee);
        let theta2 = segment_angles(&m.knee, &m.ankle);
        Ok(Kinematics {
            time: (0..n).map(|i| m.t0 + i as f64 * m.dt).collect(),
            omega1: first_derivative(&theta1, m.dt),
            omega2: first_derivative(&theta2, m.dt),
            alpha1: second_derivative(&theta1, m.dt),
            alpha2: second_derivative(&theta2, m.dt),
            hip_ax: second_derivative(hx, m.dt),
            hip_ay: second_derivative(hy, m.dt),
            theta1,
            theta2,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    fn columns(&self) -> [&Vec<f64>; 9] {
        [
            &self.time,
            &self.theta1,
            &self.theta2,
            &self.omega1,
            &self.omega2,
            &self.alpha1,
            &self.alpha2,
            &self.hip_ax,
            &self.hip_ay,
        ]
    }

    /// The samples as model inputs with the given β2 and forces; `grf_scale`
    /// multiplies the forces per sample (None: constant forces).
    pub fn inputs(&self, beta2: f64, f1: f64, f2: f64, grf_scale: Option<&[f64]>) -> Vec<Inputs> {
        (0..self.len())
            .map(|i| {
                let s = grf_scale.map_or(1.0, |g| g[i]);
                Inputs {
                    theta1: self.theta1[i],
                    theta2: self.theta2[i],
                    omega1: self.omega1[i],
                    omega2: self.omega2[i],
                    alpha1: self.alpha1[i],
                    alpha2: self.alpha2[i],
                    hip_ax: self.hip_ax[i],
                    hip_ay: self.hip_ay[i],
                    beta2,
                    f1: f1 * s,
                    f2: f2 * s,
                    ..Inputs::default()
                }
            })
            .collect()
    }

    /// A sub-range of samples.
    pub fn window(&self, range: std::ops::RangeInclusive<usize>) -> Kinematics {
        let cut = |v: &Vec<f64>| v[range.clone()].to_vec();
        Kinematics {
            time: cut(&self.time),
            theta1: cut(&self.theta1),
            theta2: cut(&self.theta2),
            omega1: cut(&self.omega1),
            omega2: cut(&self.omega2),
            alpha1: cut(&self.alpha1),
            alpha2: cut(&self.alpha2),
            hip_ax: cut(&self.hip_ax),
            hip_ay: cut(&self.hip_ay),
        }
    }

    /// Writes the CSV with [`KINEMATICS_COLUMNS`]; values in Rust's shortest
    /// round-trip form, so reading it back is exact.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> Result<(), csv::Error> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(KINEMATICS_COLUMNS)?;
        let cols = self.columns();
        for i in 0..self.len() {
            w.write_record(cols.iter().map(|c| format!("{:?}", c[i])))?;
        }
        w.flush()?;
        Ok(())
    }

    /// The kinematics columns of a table read by [`read_numeric_table`].
    pub fn from_table(path: &Path, table: &NumericTable) -> Result<Self, GaitError> {
        let found = kinematics_columns(path, &table.header)?;
        Ok(Self::from_columns(found.map(|i| table.column(i))))
    }

    /// The kinematics of columns in [`KINEMATICS_COLUMNS`] order (of one
    /// length: the caller's to check).
    pub fn from_columns(columns: [Vec<f64>; KINEMATICS_COLUMNS.len()]) -> Self {
        let [
            time,
            theta1,
            theta2,
            omega1,
            omega2,
            alpha1,
            alpha2,
            hip_ax,
            hip_ay,
        ] = columns;
        Kinematics {
            time,
            theta1,
            theta2,
            omega1,
            omega2,
            alpha1,
            alpha2,
            hip_ax,
            hip_ay,
        }
    }
}

mod events;
mod lowpass;

pub use events::{EventKind, GaitEvent, GaitEvents};
pub use lowpass::ZeroLagLowpass;
