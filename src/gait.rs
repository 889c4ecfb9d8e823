//! Normal-gait kinematics from marker data (MODEL.md §6): reading Winter's
//! Table A.1 and plain CSV, zero-lag Butterworth filtering, segment angles,
//! finite-difference derivatives, hip accelerations and gait events.

use crate::model::Inputs;
use std::f64::consts::PI;
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Winter's Table A.1, bundled (see data/README.md for its source).
pub const WINTER_TABLE_A1: &str = include_str!("../data/WinterTableA1.txt");

/// Winter's sampling interval: the TIME column is this grid rounded to 1 ms.
pub const WINTER_DT: f64 = 0.0143;
/// Cut-off of the zero-lag low-pass filter, Hz.
pub const CUTOFF_HZ: f64 = 6.0;
/// Samples of odd-reflection padding at each end (scipy's default 3·max(len a, len b)).
pub const PAD_LEN: usize = 9;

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

    /// Hip, knee and ankle low-passed as the kinematics are (6 Hz zero-lag
    /// Butterworth); heel and toe are kept raw (the events use them so).
    pub fn lowpassed(&self) -> Result<Markers, GaitError> {
        if self.len() < 4 {
            return Err(GaitError::TooShort {
                what: "marker record",
                samples: self.len(),
                needed: 4,
            });
        }
        let filter = ZeroLagLowpass::butterworth(CUTOFF_HZ, 1.0 / self.dt)?;
        let smooth = |t: &Trajectory| -> Result<Trajectory, GaitError> {
            Ok(Trajectory {
                x: filter.filtfilt(&t.x)?,
                y: filter.filtfilt(&t.y)?,
            })
        };
        Ok(Markers {
            hip: smooth(&self.hip)?,
            knee: smooth(&self.knee)?,
            ankle: smooth(&self.ankle)?,
            ..self.clone()
        })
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
        } else {
            parse_marker_csv(path, text)
        }
    }
}

/// The text of a file, or an error naming it.
pub fn read_text(path: &Path) -> Result<String, GaitError> {
    std::fs::read_to_string(path).map_err(|source| GaitError::Io {
        file: path.to_owned(),
        source,
    })
}

fn parse_error(file: &Path, line: u64, column: usize, message: impl Into<String>) -> GaitError {
    GaitError::Parse {
        file: file.to_owned(),
        line,
        column,
        message: message.into(),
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

/// A CSV of named numeric columns, as read by [`read_numeric_table`].
#[derive(Debug, Clone, PartialEq)]
pub struct NumericTable {
    /// Column names, trimmed.
    pub header: Vec<String>,
    /// The file's line of each data row (1-based).
    pub lines: Vec<u64>,
    /// The values, row after row.
    values: Vec<f64>,
}

impl NumericTable {
    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Data row `i`, one value per column.
    pub fn row(&self, i: usize) -> &[f64] {
        let width = self.header.len();
        &self.values[i * width..(i + 1) * width]
    }

    /// Column `j`, one value per row.
    pub fn column(&self, j: usize) -> Vec<f64> {
        let width = self.header.len();
        self.values.iter().skip(j).step_by(width).copied().collect()
    }
}

/// Reads a CSV of named numeric columns, with errors giving file, line and
/// column. Fields are trimmed; empty lines and lines starting with `#` are
/// skipped.
///
/// Plain files (no quotes, no byte-order mark, lines ending in `\n` or
/// `\r\n`) are parsed in blocks of lines, one per core. Anything the block
/// parser does not take as it is (quotes, other line ends, a field that is
/// not a number, a row of another width) is read again by the `csv` crate,
/// which gives the results and the messages.
pub fn read_numeric_table(file: &Path, text: &str) -> Result<NumericTable, GaitError> {
    match read_plain_numeric_table(text) {
        Some(table) => Ok(table),
        None => read_numeric_table_with_csv(file, text),
    }
}

/// The `csv` crate's reading of [`read_numeric_table`].
fn read_numeric_table_with_csv(file: &Path, text: &str) -> Result<NumericTable, GaitError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(file, e))?
        .iter()
        .map(str::to_owned)
        .collect();
    let (mut lines, mut values) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(file, e))?;
        let line = record.position().map_or(0, |p| p.line());
        for (col, field) in record.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                parse_error(
                    file,
                    line,
                    col + 1,
                    format!("column {}: not a number: {field:?}", header[col]),
                )
            })?;
            values.push(v);
        }
        lines.push(line);
    }
    Ok(NumericTable {
        header,
        lines,
        values,
    })
}

/// A plain numeric CSV (no quotes, no byte-order mark, lines ending in `\n`
/// or `\r\n`): its header and the text of its data lines, for reading in
/// blocks of lines on every core. Its rows are what [`read_numeric_table`]
/// reads, or the `csv` crate decides ([`PlainText::new`] and
/// [`PlainText::visit_rows`] give None).
#[derive(Debug, Clone)]
pub struct PlainText<'a> {
    /// Column names, trimmed.
    pub header: Vec<String>,
    /// The text after the header line.
    body: &'a str,
    /// The header's line (1-based).
    header_line: u64,
}

impl<'a> PlainText<'a> {
    /// The header and data lines of a plain file, or None for the `csv` crate.
    pub fn new(text: &'a str) -> Option<Self> {
        if text.starts_with('\u{feff}') || !Self::is_plain(text) {
            return None;
        }
        // The header: the first line that is neither empty nor a comment.
        let mut offset = 0;
        let mut line = 0u64;
        loop {
            let end = text[offset..]
                .find('\n')
                .map_or(text.len(), |i| offset + i + 1);
            if offset == end {
                return None; // no header: the csv crate says what it says
            }
            let content = text[offset..end].trim_end_matches(['\n', '\r']);
            line += 1;
            offset = end;
            if !content.is_empty() && !content.starts_with('#') {
                return Some(PlainText {
                    header: content.split(',').map(|h| h.trim().to_owned()).collect(),
                    body: &text[offset..],
                    header_line: line,
                });
            }
        }
    }

    /// Whole lines of a plain file as text (valid UTF-8, no quotes, lines
    /// ending in `\n` or `\r\n`: a lone `\r` also ends a record for the
    /// csv crate), or None for the `csv` crate.
    pub fn lines(bytes: &[u8]) -> Option<&str> {
        std::str::from_utf8(bytes)
            .ok()
            .filter(|text| Self::is_plain(text))
    }

    /// No quotes, and every `\r` before a `\n`.
    fn is_plain(text: &str) -> bool {
        let bytes = text.as_bytes();
        let lone_cr = memchr::memchr_iter(b'\r', bytes).any(|i| bytes.get(i + 1) != Some(&b'\n'));
        memchr::memchr(b'"', bytes).is_none() && !lone_cr
    }

    /// The text after the header line.
    pub fn body(&self) -> &'a str {
        self.body
    }

    /// The data lines in blocks of whole lines: one per core, none smaller
    /// than `min_bytes` (so a small file is one block).
    pub fn blocks(&self, min_bytes: usize) -> Vec<&'a str> {
        let body = self.body;
        let n_blocks = crate::table::blocks(body.len(), min_bytes);
        let mut starts = vec![0];
        for k in 1..n_blocks {
            let at = (body.len() * k / n_blocks).max(*starts.last().expect("one start"));
            let start = body[at..].find('\n').map_or(body.len(), |i| at + i + 1);
            starts.push(start);
        }
        starts.push(body.len());
        starts.windows(2).map(|w| &body[w[0]..w[1]]).collect()
    }

    /// Calls `row` with each data row of `block` (whole lines of the file,
    /// as of [`PlainText::blocks`] or [`PlainText::lines`]),
    /// with the row's line counted from the block's start (1-based). Returns
    /// the block's number of lines; None where the `csv` crate must decide
    /// (a field that is not a plain number, a row of another width, a final
    /// comment without a line end) or where `row` returns false. Lines are
    /// found with `memchr`, fields where their numbers end.
    pub fn visit_rows(&self, block: &str, mut row: impl FnMut(u64, &[f64]) -> bool) -> Option<u64> {
        let width = self.header.len();
        let mut fields = Vec::with_capacity(width);
        let mut count = 0u64;
        let bytes = block.as_bytes();
        let mut start = 0;
        while start < bytes.len() {
            let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |i| start + i);
            count += 1;
            let mut line_end = end;
            if line_end > start && bytes[line_end - 1] == b'\r' {
                line_end -= 1;
            }
            let line_start = start;
            start = end + 1;
            if line_end == line_start {
                continue;
            }
            if bytes[line_start] == b'#' {
                // The csv crate reads a comment without a line end after it as
                // a record: it decides.
                if end == bytes.len() {
                    return None;
                }
                continue;
            }
            let line = &bytes[line_start..line_end];
            fields.clear();
            let mut at = 0;
            loop {
                let (value, end) = parse_plain_number(line, at)?;
                fields.push(value);
                match line.get(end) {
                    None => break,
                    Some(b',') => at = end + 1,
                    Some(_) => return None,
                }
            }
            if fields.len() != width || !row(count, &fields) {
                return None;
            }
        }
        Some(count)
    }
}

/// [`read_numeric_table`] of a plain file, or None for the `csv` crate.
fn read_plain_numeric_table(text: &str) -> Option<NumericTable> {
    let plain = PlainText::new(text)?;
    let parsed: Vec<Option<Block>> = std::thread::scope(|scope| {
        let plain = &plain;
        let workers: Vec<_> = (plain.blocks(1 << 20).into_iter())
            .map(|block| scope.spawn(move || parse_plain_block(plain, block)))
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().expect("parsing does not panic"))
            .collect()
    });
    let (mut lines, mut values) = (Vec::new(), Vec::new());
    let mut line = plain.header_line;
    for block in parsed {
        let (block_lines, block_values, line_count) = block?;
        lines.extend(block_lines.iter().map(|l| l + line));
        if values.is_empty() {
            values = block_values;
        } else {
            values.extend_from_slice(&block_values);
        }
        line += line_count;
    }
    Some(NumericTable {
        header: plain.header,
        lines,
        values,
    })
}

/// One block of rows: lines relative to the block's start, the values, the
/// number of lines.
type Block = (Vec<u64>, Vec<f64>, u64);

/// The rows of one block of whole lines, or None where the `csv` crate
/// must decide.
fn parse_plain_block(plain: &PlainText, block: &str) -> Option<Block> {
    let width = plain.header.len();
    let mut lines = Vec::with_capacity(block.len() / (20 * width.max(1)) + 1);
    let mut values = Vec::with_capacity(block.len() / 16 + 1);
    let count = plain.visit_rows(block, |line, row| {
        lines.push(line);
        values.extend_from_slice(row);
        true
    })?;
    Some((lines, values, count))
}

/// The number of the field that starts at `line[at]`, with optional ASCII
/// whitespace around it (what `str::trim_ascii` takes away), and where the
/// field ends (at a comma or the line's end); None where the field is not
/// one number, which Rust's `f64::from_str` takes exactly: `fast-float2`
/// accepts what it accepts and gives the same value (a differential test),
/// and it finds the number's end itself, so the line is read once.
#[inline]
fn parse_plain_number(line: &[u8], mut at: usize) -> Option<(f64, usize)> {
    let skip_blanks = |mut at: usize| {
        while line.get(at).is_some_and(u8::is_ascii_whitespace) {
            at += 1;
        }
        at
    };
    at = skip_blanks(at);
    let (value, used) = fast_float2::parse_partial::<f64, _>(&line[at..]).ok()?;
    let number = &line[at..at + used];
    // A NaN's sign bit as the standard library gives it.
    let value = if value.is_nan() {
        std::str::from_utf8(number).ok()?.parse().ok()?
    } else {
        value
    };
    Some((value, skip_blanks(at + used)))
}

fn csv_error(file: &Path, e: csv::Error) -> GaitError {
    let line = e.position().map_or(0, |p| p.line());
    parse_error(file, line, 1, e.to_string())
}

/// Finds a column by name in a CSV header.
pub fn column(file: &Path, header: &[String], name: &str) -> Result<Option<usize>, GaitError> {
    let mut found = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.as_str() == name);
    let first = found.next().map(|(i, _)| i);
    if let Some((i, _)) = found.next() {
        return Err(parse_error(
            file,
            1,
            i + 1,
            format!("column {name} appears twice"),
        ));
    }
    Ok(first)
}

/// Checks that `time` is uniform and returns (t0, dt).
pub fn uniform_grid(file: &Path, lines: &[u64], time: &[f64]) -> Result<(f64, f64), GaitError> {
    if time.len() < 2 {
        return Err(GaitError::TooShort {
            what: "time column",
            samples: time.len(),
            needed: 2,
        });
    }
    let t0 = time[0];
    let dt = (time[time.len() - 1] - t0) / (time.len() - 1) as f64;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(parse_error(
            file,
            lines[0],
            1,
            format!("time must increase (sampling interval {dt} s)"),
        ));
    }
    for (k, (&t, &line)) in time.iter().zip(lines).enumerate() {
        let expected = t0 + k as f64 * dt;
        if !t.is_finite() || (t - expected).abs() > 0.1 * dt {
            return Err(GaitError::NonUniformSampling {
                file: file.to_owned(),
                line,
                time: t,
                expected,
            });
        }
    }
    Ok((t0, dt))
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

/// A low-pass Butterworth filter run forward and backward (zero lag).
///
/// Designed and applied with sci-rs (`butter` as second-order sections,
/// `sosfiltfilt`): for one section its odd padding of 3·3 = 9 samples and
/// steady-state initial conditions are those of `scipy.signal.filtfilt` with
/// `butter(2, …)` in b/a form; tests/python/test_gait_scipy.py checks the
/// result against scipy to 1e-9.
#[derive(Debug, Clone)]
pub struct ZeroLagLowpass {
    sections: Vec<sci_rs::signal::filter::design::Sos<f64>>,
}

impl ZeroLagLowpass {
    /// A 2nd-order Butterworth design (4th order after the two passes),
    /// bilinear transform with pre-warping.
    pub fn butterworth(cutoff_hz: f64, sample_hz: f64) -> Result<Self, GaitError> {
        use sci_rs::signal::filter::design::{
            DigitalFilter, FilterBandType, FilterOutputType, butter_dyn,
        };
        if !(cutoff_hz > 0.0 && cutoff_hz < sample_hz / 2.0 && sample_hz.is_finite()) {
            return Err(GaitError::Filter {
                reason: format!(
                    "cut-off {cutoff_hz} Hz must lie between 0 and the Nyquist frequency {} Hz",
                    sample_hz / 2.0
                ),
            });
        }
        let design = butter_dyn(
            2,
            vec![cutoff_hz],
            Some(FilterBandType::Lowpass),
            Some(false),
            Some(FilterOutputType::Sos),
            Some(sample_hz),
        );
        let DigitalFilter::Sos(sos) = design else {
            return Err(GaitError::Filter {
                reason: "the filter design did not return second-order sections".into(),
            });
        };
        Ok(ZeroLagLowpass { sections: sos.sos })
    }

    /// The numerator and denominator of the single section (b0, b1, b2; a1, a2).
    pub fn coefficients(&self) -> ([f64; 3], [f64; 2]) {
        let s = &self.sections[0];
        (s.b, [s.a[1], s.a[2]])
    }

    /// Filters `x`, which needs more than [`PAD_LEN`] samples.
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, GaitError> {
        if x.len() <= PAD_LEN {
            return Err(GaitError::TooShort {
                what: "signal to filter",
                samples: x.len(),
                needed: PAD_LEN + 1,
            });
        }
        Ok(sci_rs::signal::filter::sosfiltfilt_dyn(
            x.iter(),
            &self.sections,
        ))
    }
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

/// Absolute angle of the segment from proximal P to distal D (MODEL.md §1).
pub fn segment_angle(px: f64, py: f64, dx: f64, dy: f64) -> f64 {
    (dx - px).atan2(py - dy)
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
        let n = m.len();
        if n < 4 {
            return Err(GaitError::TooShort {
                what: "marker record",
                samples: n,
                needed: 4,
            });
        }
        let (hx, hy) = (&m.hip.x, &m.hip.y);
        let (kx, ky) = (&m.knee.x, &m.knee.y);
        let (ax, ay) = (&m.ankle.x, &m.ankle.y);
        let mut theta1: Vec<f64> = (0..n)
            .map(|i| segment_angle(hx[i], hy[i], kx[i], ky[i]))
            .collect();
        let mut theta2: Vec<f64> = (0..n)
            .map(|i| segment_angle(kx[i], ky[i], ax[i], ay[i]))
            .collect();
        unwrap(&mut theta1);
        unwrap(&mut theta2);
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
        let mut columns =
            (kinematics_columns(path, &table.header)?.into_iter()).map(|i| table.column(i));
        let mut next = || columns.next().expect("nine columns");
        Ok(Kinematics {
            time: next(),
            theta1: next(),
            theta2: next(),
            omega1: next(),
            omega2: next(),
            alpha1: next(),
            alpha2: next(),
            hip_ax: next(),
            hip_ay: next(),
        })
    }
}

/// Which foot event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    HeelStrike,
    ToeOff,
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EventKind::HeelStrike => "heel strike",
            EventKind::ToeOff => "toe-off",
        })
    }
}

/// One gait event at a sample index (0-based; the file's frame is index + 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaitEvent {
    pub kind: EventKind,
    pub index: usize,
}

/// Frames a speed must stay below (after heel strike) or have stayed below
/// (before toe-off) the threshold.
pub const EVENT_HOLD_FRAMES: usize = 5;
/// The threshold as a fraction of the peak forward speed.
pub const EVENT_SPEED_FRACTION: f64 = 0.10;

/// Gait events of the right foot, in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GaitEvents {
    pub events: Vec<GaitEvent>,
}

impl GaitEvents {
    /// Heel strike: the heel's forward speed falls below 10 % of its peak and
    /// stays there for 5 frames. Toe-off: the toe's forward speed rises above
    /// 10 % of its peak after 5 frames below. From raw (unfiltered) markers.
    pub fn detect(m: &Markers) -> Result<Self, GaitError> {
        let (Some(heel), Some(toe)) = (&m.heel, &m.toe) else {
            return Err(GaitError::TooShort {
                what: "heel and toe markers (needed for gait events)",
                samples: 0,
                needed: 1,
            });
        };
        if m.len() < 4 {
            return Err(GaitError::TooShort {
                what: "marker record",
                samples: m.len(),
                needed: 4,
            });
        }
        let below = |v: &[f64]| {
            let peak = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            v.iter()
                .map(|s| *s < EVENT_SPEED_FRACTION * peak)
                .collect::<Vec<bool>>()
        };
        let heel_low = below(&first_derivative(&heel.x, m.dt));
        let toe_low = below(&first_derivative(&toe.x, m.dt));
        let hold = EVENT_HOLD_FRAMES;
        let mut events = Vec::new();
        for i in 1..m.len() {
            if !heel_low[i - 1] && i + hold <= m.len() && heel_low[i..i + hold].iter().all(|&b| b) {
                events.push(GaitEvent {
                    kind: EventKind::HeelStrike,
                    index: i,
                });
            }
            if i >= hold && !toe_low[i] && toe_low[i - hold..i].iter().all(|&b| b) {
                events.push(GaitEvent {
                    kind: EventKind::ToeOff,
                    index: i,
                });
            }
        }
        events.sort_by_key(|e| e.index);
        Ok(GaitEvents { events })
    }

    /// Indices of the heel strikes.
    pub fn heel_strikes(&self) -> Vec<usize> {
        self.of(EventKind::HeelStrike)
    }

    /// Indices of the toe-offs.
    pub fn toe_offs(&self) -> Vec<usize> {
        self.of(EventKind::ToeOff)
    }

    fn of(&self, kind: EventKind) -> Vec<usize> {
        self.events
            .iter()
            .filter(|e| e.kind == kind)
            .map(|e| e.index)
            .collect()
    }

    /// The first stride: from a heel strike to the next, both included.
    pub fn first_stride(&self) -> Option<std::ops::RangeInclusive<usize>> {
        let hs = self.heel_strikes();
        (hs.len() >= 2).then(|| hs[0]..=hs[1])
    }

    /// 1.0 in stance (from heel strike up to, not including, toe-off) and 0.0
    /// in swing, for `n` samples. Before the first event the phase is the one
    /// that the first event ends.
    pub fn stance_mask(&self, n: usize) -> Vec<f64> {
        let mut stance = match self.events.first() {
            Some(e) => e.kind == EventKind::ToeOff,
            None => true,
        };
        let mut events = self.events.iter().peekable();
        (0..n)
            .map(|i| {
                while let Some(e) = events.next_if(|e| e.index <= i) {
                    stance = e.kind == EventKind::HeelStrike;
                }
                if stance { 1.0 } else { 0.0 }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    /// A small CSV with the irregularities files have: spaces and tabs
    /// around fields, CRLF or lone CR line ends, comments, empty lines,
    /// quotes, fields that are not numbers, rows of another width, a
    /// byte-order mark, no final line end.
    fn random_csv(rng: &mut StdRng) -> String {
        let width = rng.random_range(1..5);
        let newline = ["\n", "\n", "\r\n", "\r"][rng.random_range(0..4)];
        let mut text = String::new();
        if rng.random_range(0..20) == 0 {
            text.push('\u{feff}');
        }
        let names: Vec<String> = (0..width).map(|j| format!(" c{j}\t")).collect();
        text += &names.join(",");
        text += newline;
        for _ in 0..rng.random_range(0..6) {
            match rng.random_range(0..12) {
                0 => text += "# a comment, with a comma",
                1 => {}
                _ => {
                    let n = if rng.random_range(0..10) == 0 {
                        width + 1
                    } else {
                        width
                    };
                    let fields: Vec<String> = (0..n)
                        .map(|_| match rng.random_range(0..30) {
                            0 => "x".into(),
                            1 => "\"1.5\"".into(),
                            2 => " ".into(),
                            3 => "inf".into(),
                            4 => "\u{a0}2".into(),
                            5 => float_like(rng),
                            _ => format!(" {:?} ", rng.random_range(-1e3..1e3)),
                        })
                        .collect();
                    text += &fields.join(",");
                }
            }
            text += newline;
        }
        if rng.random_range(0..4) == 0 {
            text.truncate(text.trim_end_matches(['\r', '\n']).len());
        }
        text
    }

    /// Up to 9 characters of those numbers are written with, spaces among them.
    fn float_like(rng: &mut StdRng) -> String {
        let alphabet = b"0123456789.-+eEinfatyINFATY \t";
        (0..rng.random_range(0..10))
            .map(|_| alphabet[rng.random_range(0..alphabet.len())] as char)
            .collect()
    }

    /// A field's number is what the standard library's `f64::from_str`
    /// reads in it, spaces around it trimmed, or None where it reads none.
    #[test]
    fn fields_are_read_as_the_standard_library_reads_them() {
        let mut rng = StdRng::seed_from_u64(12);
        let mut read = 0;
        for _ in 0..300_000 {
            let field = float_like(&mut rng);
            let expected: Option<f64> = field.trim_ascii().parse().ok();
            // The field alone, and before another field.
            for line in [field.clone(), field.clone() + ",1"] {
                let got = parse_plain_number(line.as_bytes(), 0)
                    .filter(|&(_, end)| end == field.len())
                    .map(|(v, _)| v);
                assert_eq!(
                    got.map(f64::to_bits),
                    expected.map(f64::to_bits),
                    "{line:?}"
                );
            }
            read += usize::from(expected.is_some());
        }
        assert!(read > 15_000, "{read} numbers");
    }

    /// The block reader gives what the `csv` crate gives: the same table,
    /// or the same error; and each row's own line, where the `csv` crate
    /// numbers a record after a comment or a CRLF line end from an earlier
    /// line (its line count skips comments and is taken between CR and LF).
    #[test]
    fn the_block_reader_reads_as_the_csv_crate() {
        let mut rng = StdRng::seed_from_u64(11);
        let file = Path::new("t.csv");
        for _ in 0..5_000 {
            let text = random_csv(&mut rng);
            let got = read_numeric_table(file, &text).map_err(|e| e.to_string());
            let mut expected = read_numeric_table_with_csv(file, &text).map_err(|e| e.to_string());
            if let (Ok(got), Ok(expected)) = (&got, &mut expected)
                && read_plain_numeric_table(&text).is_some()
            {
                // The true line of each row: count the lines up to it.
                let line_of_row: Vec<u64> = text
                    .split_inclusive('\n')
                    .enumerate()
                    .filter(|(i, l)| *i > 0 && !l.trim_end().is_empty() && !l.starts_with('#'))
                    .map(|(i, _)| i as u64 + 1)
                    .collect();
                assert_eq!(got.lines, line_of_row, "{text:?}");
                expected.lines = got.lines.clone();
            }
            assert_eq!(got, expected, "{text:?}");
        }
        // A large plain file goes through the block reader, in blocks.
        let mut text = String::from("a,b\n");
        for i in 0..120_000 {
            text += &format!("{:?},{:?}\n", i as f64 * 0.1, -(i as f64));
        }
        let plain = read_plain_numeric_table(&text).expect("a plain file");
        assert_eq!(plain, read_numeric_table_with_csv(file, &text).unwrap());
    }
}
