//! GaitPlayback: a recorded trial played as time signals named like the
//! knee's inputs, for system models (GaitPlayback → TransfemoralKnee). The
//! second model behind the FMI layer ([`fmu`]).
//!
//! The record is a CSV with a `time` column and any of the knee's input
//! columns (the kinematics CSV that `knee inputs` writes, optionally with
//! `F1`, `F2`, `cop_dx`, `cop_dy`; `knee analyze` writes one as
//! `inputs.csv`); absent columns play 0, other columns are ignored. Between
//! samples the value is held, interpolated linearly, or by a natural cubic
//! spline; before the first and after the last sample the end value is
//! held.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

pub mod fmu;
pub mod variables;

use fmi_layer::instance::time_tolerance;
use std::path::Path;
use text_table::{read_numeric_table, read_text};

/// How values between samples are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// The last sample's value (zero-order hold).
    Hold,
    /// The straight line between the two samples.
    Linear,
    /// A natural cubic spline through all samples (continuous second
    /// derivative; zero curvature at both ends).
    Cubic,
}

impl Interpolation {
    /// The FMU's codes: 1 = hold, 2 = linear, 3 = cubic.
    pub(crate) fn from_code(code: i32) -> Option<Self> {
        match code {
            1 => Some(Interpolation::Hold),
            2 => Some(Interpolation::Linear),
            3 => Some(Interpolation::Cubic),
            _ => None,
        }
    }

    pub fn code(self) -> i32 {
        match self {
            Interpolation::Hold => 1,
            Interpolation::Linear => 2,
            Interpolation::Cubic => 3,
        }
    }
}

/// A record's samples and, per column, the spline's second derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub time: Vec<f64>,
    /// One column per played signal ([`variables::SIGNALS`] order).
    pub columns: Vec<Vec<f64>>,
    curvature: Vec<Vec<f64>>,
    /// A hash of every sample: what a saved state names the record by.
    fingerprint: u64,
}

/// Value, first and second time derivative.
pub(crate) type Sample = [f64; 3];

impl Record {
    /// Reads a record file: `time` and the signals it has.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = read_text(path).map_err(|e| e.to_string())?;
        Self::parse(path, &text)
    }

    /// Parses the text of a record file (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, String> {
        let table = read_numeric_table(path, text).map_err(|e| e.to_string())?;
        let header = &table.header;
        let time_col = header.iter().position(|h| h == "time").ok_or_else(|| {
            format!(
                "{}: no column time (the columns are {})",
                path.display(),
                header.join(", ")
            )
        })?;
        let time: Vec<f64> = table.column(time_col);
        let columns = variables::SIGNALS
            .iter()
            .map(|s| match header.iter().position(|h| h == s.name) {
                Some(j) => table.column(j),
                None => vec![0.0; table.len()],
            })
            .collect();
        let found = variables::SIGNALS
            .iter()
            .filter(|s| header.iter().any(|h| h == s.name))
            .count();
        if found == 0 {
            return Err(format!(
                "{}: none of the played signals ({}) is a column",
                path.display(),
                variables::SIGNALS
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let file = path.display();
        if time.len() < 2 {
            return Err(format!(
                "{file}: {} samples: a record needs at least 2",
                time.len()
            ));
        }
        Self::checked(time, columns, |row| format!("{file}:{}", table.lines[row]))
    }

    /// A record of samples: time strictly increasing, every value finite.
    pub fn new(time: Vec<f64>, columns: Vec<Vec<f64>>) -> Result<Self, String> {
        if time.len() < 2 {
            return Err(format!("{} samples: a record needs at least 2", time.len()));
        }
        Self::checked(time, columns, |row| format!("row {}", row + 1))
    }

    /// [`Record::new`] of at least 2 samples, a refusal naming the sample by
    /// `place` (a file's line, or a row).
    fn checked(
        time: Vec<f64>,
        columns: Vec<Vec<f64>>,
        place: impl Fn(usize) -> String,
    ) -> Result<Self, String> {
        if let Some(i) = time.iter().position(|t| !t.is_finite()) {
            return Err(format!(
                "{}: time {}: every time must be finite",
                place(i),
                time[i]
            ));
        }
        if let Some(i) = (1..time.len()).find(|&i| time[i] <= time[i - 1]) {
            return Err(format!(
                "{}: time {} s after {} s: the times must increase",
                place(i),
                time[i],
                time[i - 1]
            ));
        }
        for (c, column) in columns.iter().enumerate() {
            if let Some(i) = column.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{}: {} is {} at time {} s: every value must be finite",
                    place(i),
                    variables::SIGNALS.get(c).map_or("a column", |s| s.name),
                    column[i],
                    time[i]
                ));
            }
        }
        let curvature = columns.iter().map(|y| natural_spline(&time, y)).collect();
        let fingerprint = fnv1a(
            time.iter()
                .chain(columns.iter().flatten())
                .flat_map(|v| v.to_bits().to_le_bytes()),
        );
        Ok(Record {
            time,
            columns,
            curvature,
            fingerprint,
        })
    }

    /// A 64-bit FNV-1a hash of every time and value: equal records have
    /// equal fingerprints, and another record almost surely not.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    pub fn start(&self) -> f64 {
        self.time[0]
    }

    pub fn end(&self) -> f64 {
        self.time[self.time.len() - 1]
    }

    /// Column `c` at time `t`: value and its first two derivatives.
    ///
    /// A time within [`time_tolerance`] of a sample is that sample's time: a
    /// master's time grid adds up steps and lands an ulp or a few below the
    /// sample it means, which `hold` would turn into the previous row. At a
    /// sample the derivatives are those of the interval after it (from the
    /// right), the first sample included; before the first and from the
    /// last sample on the record is held, derivatives 0.
    pub fn at(&self, c: usize, t: f64, how: Interpolation) -> Sample {
        let (time, y) = (&self.time, &self.columns[c]);
        let n = time.len();
        // The samples up to t, one more when t is the next one's instant
        // (then t becomes that sample's time).
        let mut up_to = time.partition_point(|&s| s <= t);
        let t = match time.get(up_to) {
            Some(&s) if s - t <= time_tolerance(s, t) => {
                up_to += 1;
                s
            }
            _ => t,
        };
        if up_to == 0 {
            return [y[0], 0.0, 0.0];
        }
        if up_to == n {
            return [y[n - 1], 0.0, 0.0];
        }
        // time[k] <= t < time[k + 1]
        let k = up_to - 1;
        let h = time[k + 1] - time[k];
        match how {
            Interpolation::Hold => [y[k], 0.0, 0.0],
            Interpolation::Linear => {
                let slope = (y[k + 1] - y[k]) / h;
                [y[k] + slope * (t - time[k]), slope, 0.0]
            }
            Interpolation::Cubic => {
                let m = &self.curvature[c];
                let a = (time[k + 1] - t) / h;
                let b = (t - time[k]) / h;
                let value = a * y[k]
                    + b * y[k + 1]
                    + ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * h * h / 6.0;
                let slope = (y[k + 1] - y[k]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[k]
                    + (3.0 * b * b - 1.0) / 6.0 * h * m[k + 1];
                [value, slope, a * m[k] + b * m[k + 1]]
            }
        }
    }
}

/// FNV-1a, 64 bits: a record's fingerprint needs no cryptographic hash (a
/// saved state's integrity is its checksum's), only one that changes with
/// any sample.
fn fnv1a(bytes: impl Iterator<Item = u8>) -> u64 {
    bytes.fold(0xcbf2_9ce4_8422_2325, |hash, b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The second derivatives of the natural cubic spline through (t, y): the
/// tridiagonal system of the spline's continuity, ends at zero curvature.
fn natural_spline(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Thomas algorithm on rows 1..n-1.
    let mut c_prime = vec![0.0; n];
    let mut d_prime = vec![0.0; n];
    for i in 1..n - 1 {
        let h0 = t[i] - t[i - 1];
        let h1 = t[i + 1] - t[i];
        let a = h0 / 6.0;
        let b = (h0 + h1) / 3.0;
        let c = h1 / 6.0;
        let d = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denominator = b - a * c_prime[i - 1];
        c_prime[i] = c / denominator;
        d_prime[i] = (d - a * d_prime[i - 1]) / denominator;
    }
    for i in (1..n - 1).rev() {
        m[i] = d_prime[i] - c_prime[i] * m[i + 1];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(t: Vec<f64>, y: Vec<f64>) -> Record {
        let n = variables::SIGNALS.len();
        let mut columns = vec![vec![0.0; t.len()]; n];
        columns[0] = y;
        Record::new(t, columns).unwrap()
    }

    #[test]
    fn each_interpolation_between_and_beyond_the_samples() {
        let r = record(vec![0.0, 1.0, 3.0], vec![1.0, 3.0, -1.0]);
        assert_eq!(r.at(0, 0.5, Interpolation::Hold), [1.0, 0.0, 0.0]);
        assert_eq!(r.at(0, 1.0, Interpolation::Hold), [3.0, 0.0, 0.0]);
        assert_eq!(r.at(0, 2.0, Interpolation::Linear), [1.0, -2.0, 0.0]);
        assert_eq!(r.at(0, -5.0, Interpolation::Cubic), [1.0, 0.0, 0.0]);
        assert_eq!(r.at(0, 9.0, Interpolation::Linear), [-1.0, 0.0, 0.0]);
        // The spline passes through every sample.
        for (t, y) in [(0.0, 1.0), (1.0, 3.0)] {
            assert!((r.at(0, t, Interpolation::Cubic)[0] - y).abs() < 1e-15);
        }
    }

    /// The spline against a hand solution: through (0, 0), (1, 1), (2, 0)
    /// with zero end curvature, the middle curvature M1 solves
    /// (h0 + h1)/3 M1 = (y2 − y1)/h1 − (y1 − y0)/h0, i.e. 2/3 M1 = −2.
    /// A master's time an ulp or a few below a sample's is that sample; the
    /// first sample's slope is its interval's, as every other sample's.
    #[test]
    fn a_time_at_a_sample_to_rounding_is_the_sample() {
        let dt = 0.0143;
        let t: Vec<f64> = (0..106).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = (0..106).map(|k| k as f64).collect();
        let r = record(t.clone(), y);
        let mut accumulated = 0.0;
        for (k, &sample) in t.iter().enumerate() {
            for time in [
                sample,
                f64::from_bits(sample.to_bits().saturating_sub(3)),
                accumulated,
            ] {
                assert_eq!(r.at(0, time, Interpolation::Hold)[0], k as f64, "{time:?}");
            }
            accumulated += dt;
        }
        // Halfway between samples is not a sample.
        assert_eq!(r.at(0, 0.5 * dt, Interpolation::Hold)[0], 0.0);
        let first = r.at(0, 0.0, Interpolation::Linear);
        let later = r.at(0, dt, Interpolation::Linear);
        assert_eq!(first[1], later[1]);
        assert!((first[1] - 1.0 / dt).abs() < 1e-9);
        // Before the record and from its last sample on: held.
        assert_eq!(r.at(0, -1.0, Interpolation::Linear), [0.0, 0.0, 0.0]);
        assert_eq!(r.at(0, t[105], Interpolation::Linear), [105.0, 0.0, 0.0]);
    }

    #[test]
    fn the_natural_spline_by_hand() {
        let r = record(vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.0]);
        let [v, d, dd] = r.at(0, 0.5, Interpolation::Cubic);
        // On [0, 1]: S = t + (t³ − t)(−3)/6 → S(½) = ½ + (⅛ − ½)(−½) = 0.6875.
        assert!((v - 0.6875).abs() < 1e-15, "{v}");
        // S' = 1 − (3t² − 1)/2 → 1 − (¾ − 1)/2 = 1.125; S'' = −3t = −1.5.
        assert!((d - 1.125).abs() < 1e-15, "{d}");
        assert!((dd + 1.5).abs() < 1e-15, "{dd}");
    }

    #[test]
    fn bad_records_say_why() {
        let n = variables::SIGNALS.len();
        let err = Record::new(vec![0.0, 0.0], vec![vec![0.0; 2]; n]).unwrap_err();
        assert!(err.contains("must increase"), "{err}");
        let mut c = vec![vec![0.0; 2]; n];
        c[1][1] = f64::NAN;
        let err = Record::new(vec![0.0, 1.0], c).unwrap_err();
        assert!(err.contains("theta2 is NaN at time 1 s"), "{err}");
    }
}
