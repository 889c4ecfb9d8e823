//! C3D files, read directly: the header, the parameter section (every group
//! and parameter), the 3D points (integer or float, with their validity),
//! the analog channels (scale, offset and the general scale applied), the
//! EVENT group, and the three processor formats (Intel, DEC, SGI/MIPS).
//!
//! Written from the C3D format's documentation (C3D.org, "The C3D File
//! Format: A Technical User Guide") rather than on a crate: the one crate
//! that reads C3D (c3dio 0.8) panics on damaged files (integer overflow and
//! out-of-bounds indexing on a few per cent of randomly damaged copies of
//! the c3d.org samples) and its force-plate part had to be written anyway.
//! Every count read from the file is checked against the bytes that are
//! there before anything is allocated, and every error names the file and
//! what is wrong.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What is wrong with a C3D file.
#[derive(Debug, Error)]
pub enum C3dError {
    #[error("{file}: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: {message} (C3D file)")]
    Format { file: PathBuf, message: String },
}

const BLOCK: usize = 512;

/// How the file stores numbers (the parameter section's processor byte).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// 84: little-endian integers, IEEE floats.
    Intel,
    /// 85: little-endian integers, DEC (VAX F) floats.
    Dec,
    /// 86: big-endian integers and IEEE floats (SGI, MIPS).
    Sgi,
}

impl Processor {
    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Sgi => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Sgi => f32::from_be_bytes(b),
            // DEC F-floating: the 16-bit halves swapped relative to IEEE,
            // and an exponent bias 2 larger (a value 4 times the IEEE one).
            Processor::Dec => {
                let ieee = f32::from_le_bytes([b[2], b[3], b[0], b[1]]);
                if b[1] & 0x7f == 0 && b[0] & 0x80 == 0 {
                    0.0 // a DEC exponent of 0 is zero
                } else {
                    ieee / 4.0
                }
            }
        }
    }
}

/// A parameter's values, flattened in the file's order (first dimension
/// fastest); character data is split into strings along the first
/// dimension, trailing blanks removed.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Chars(Vec<String>),
    Bytes(Vec<u8>),
    Integers(Vec<i16>),
    Floats(Vec<f32>),
}

/// One parameter: its dimensions and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub dimensions: Vec<usize>,
    pub values: Values,
}

impl Parameter {
    /// The values as numbers (integers as signed, bytes as unsigned).
    pub fn numbers(&self) -> Vec<f64> {
        match &self.values {
            Values::Chars(_) => Vec::new(),
            Values::Bytes(v) => v.iter().map(|&x| x as f64).collect(),
            Values::Integers(v) => v.iter().map(|&x| x as f64).collect(),
            Values::Floats(v) => v.iter().map(|&x| x as f64).collect(),
        }
    }

    /// The values as strings (numbers are not strings).
    pub fn strings(&self) -> Vec<String> {
        match &self.values {
            Values::Chars(v) => v.clone(),
            _ => Vec::new(),
        }
    }
}

/// The parameter section: groups by upper-case name, each a map of
/// parameters by upper-case name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parameters {
    pub groups: BTreeMap<String, BTreeMap<String, Parameter>>,
}

impl Parameters {
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.groups.get(group)?.get(name)
    }

    pub fn numbers(&self, group: &str, name: &str) -> Option<Vec<f64>> {
        self.get(group, name).map(Parameter::numbers)
    }

    pub fn number(&self, group: &str, name: &str) -> Option<f64> {
        self.numbers(group, name)?.first().copied()
    }

    pub fn strings(&self, group: &str, name: &str) -> Option<Vec<String>> {
        self.get(group, name).map(Parameter::strings)
    }
}

/// One event of the EVENT group.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dEvent {
    /// e.g. "Foot Strike", "Foot Off".
    pub label: String,
    /// e.g. "Right", "Left", "General".
    pub context: String,
    /// s from the start of the capture (EVENT:TIMES minutes × 60 + seconds).
    pub time: f64,
}

/// A C3D file's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct C3dFile {
    pub file: PathBuf,
    pub processor: Processor,
    pub parameters: Parameters,
    /// 3D frames per second.
    pub point_rate: f64,
    /// The first frame's number (1-based, as the header counts).
    pub first_frame: usize,
    pub point_labels: Vec<String>,
    /// POINT:UNITS (e.g. "mm").
    pub point_unit: String,
    /// [frame][point] = x, y, z in POINT:UNITS; NaN where the point is
    /// invalid: a negative residual word, read as a signed 16-bit word in
    /// either format ([`residual_word_of_float`]), or a sample at exactly
    /// (0, 0, 0) with a residual of 0 ([`PointGaps::origin`]).
    pub points: Vec<Vec<[f64; 3]>>,
    /// Per point, how many of its samples are gaps and why.
    pub gaps: Vec<PointGaps>,
    /// Analog samples per second.
    pub analog_rate: f64,
    /// Analog samples per channel per 3D frame.
    pub analog_per_frame: usize,
    pub analog_labels: Vec<String>,
    pub analog_units: Vec<String>,
    /// [channel][sample], in the channel's units: (raw − offset) × scale ×
    /// general scale.
    pub analog: Vec<Vec<f64>>,
    pub events: Vec<C3dEvent>,
}

/// The groups of POINT that list the points a model computed (angles,
/// forces, moments, powers, scalars) rather than markers a camera saw.
const MODELLED_POINT_GROUPS: [&str; 6] = [
    "ANGLES",
    "FORCES",
    "MOMENTS",
    "POWERS",
    "SCALARS",
    "REACTIONS",
];

/// Per point, whether the file lists it as a model's output: its zero is
/// a value, not a gap.
fn modelled_points(parameters: &Parameters, labels: &[String]) -> Vec<bool> {
    let listed: Vec<String> = MODELLED_POINT_GROUPS
        .iter()
        .filter_map(|g| parameters.strings("POINT", g))
        .flatten()
        .map(|l| l.trim().to_owned())
        .collect();
    labels
        .iter()
        .map(|l| listed.iter().any(|m| m == l.trim()))
        .collect()
}

/// A point's samples that are gaps, by why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PointGaps {
    /// Marked invalid by the file: a negative residual word (the C3D
    /// format's rule; a residual of 0 is a valid point).
    pub invalid: usize,
    /// At exactly (0, 0, 0) with a residual of 0, of a marker (a point the
    /// file does not list as a model's angle, force, moment, power or
    /// scalar, whose zero is a value): older writers mark a gap so, and a
    /// marker at the lab's origin to the last bit is not a measurement, so
    /// such a sample is read as a gap too (the rule this reader adds to
    /// the format's; `knee analyze` notes their number).
    pub origin: usize,
}

impl PointGaps {
    pub fn total(&self) -> usize {
        self.invalid + self.origin
    }
}

/// The fourth word of a floating-point point sample as the 16-bit word the
/// C3D specification defines: the float's integer value, whose low byte is
/// the residual and whose high byte the camera mask (cameras in bits 8 to
/// 14); the word is negative, and the point invalid, when its sign bit is
/// set. Writers store that word as -1.0 or as its unsigned value 65535.0
/// (Vicon's Plug-in Gait files, with (0, 0, 0) for the point), so the
/// value is taken modulo 2^16: a float's sign alone would read 65535.0 as a
/// valid point at the origin. ezc3d reads 65535.0 as valid (residual 255
/// times the scale); the specification is followed here.
pub fn residual_word_of_float(value: f32) -> i16 {
    if !value.is_finite() {
        return -1;
    }
    (value.round() as i64 as u16) as i16
}

/// A view of the file's bytes that reads numbers in its processor format
/// and reports reads past the end.
struct Reader<'a> {
    bytes: &'a [u8],
    processor: Processor,
}

impl Reader<'_> {
    fn slice(&self, at: usize, len: usize) -> Option<&[u8]> {
        self.bytes.get(at..at.checked_add(len)?)
    }
    fn u8(&self, at: usize) -> Option<u8> {
        self.bytes.get(at).copied()
    }
    fn i8(&self, at: usize) -> Option<i8> {
        self.u8(at).map(|b| b as i8)
    }
    fn i16(&self, at: usize) -> Option<i16> {
        let s = self.slice(at, 2)?;
        Some(self.processor.i16([s[0], s[1]]))
    }
    fn u16(&self, at: usize) -> Option<u16> {
        self.i16(at).map(|v| v as u16)
    }
    fn f32(&self, at: usize) -> Option<f32> {
        let s = self.slice(at, 4)?;
        Some(self.processor.f32([s[0], s[1], s[2], s[3]]))
    }
}

impl C3dFile {
    pub fn read(path: &Path) -> Result<Self, C3dError> {
        let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
            file: path.to_owned(),
            source,
        })?;
        Self::parse(path, &bytes)
    }

    pub fn parse(path: &Path, bytes: &[u8]) -> Result<Self, C3dError> {
        let bad = |message: String| C3dError::Format {
            file: path.to_owned(),
            message,
        };
        let (r, parameter_block, parameters) = read_parameter_section(bytes).map_err(&bad)?;
        let layout = Layout::of(&r, parameter_block, &parameters).map_err(&bad)?;
        let point_labels = labels(&parameters, "POINT", "LABELS", layout.points_used);
        let analog_labels = labels(&parameters, "ANALOG", "LABELS", layout.analog_used);
        let analog_units = labels(&parameters, "ANALOG", "UNITS", layout.analog_used);
        let point_unit = parameters
            .strings("POINT", "UNITS")
            .and_then(|u| u.first().cloned())
            .unwrap_or_else(|| "mm".into());
        let scaling = AnalogScaling::of(&parameters, layout.analog_used).map_err(&bad)?;
        let modelled = modelled_points(&parameters, &point_labels);
        let (points, gaps, analog) = read_frames(&r, &layout, &scaling, &modelled);
        let events = read_events(&parameters).map_err(&bad)?;
        Ok(C3dFile {
            file: path.to_owned(),
            processor: r.processor,
            parameters,
            point_rate: layout.point_rate,
            first_frame: layout.first_frame,
            point_labels,
            point_unit,
            gaps,
            points,
            analog_rate: layout.analog_rate,
            analog_per_frame: layout.analog_per_frame,
            analog_labels,
            analog_units,
            analog,
            events,
        })
    }

    /// Metres per POINT:UNITS unit.
    pub fn point_metres(&self) -> Result<f64, C3dError> {
        match self.point_unit.trim().to_ascii_lowercase().as_str() {
            "mm" => Ok(1e-3),
            "cm" => Ok(1e-2),
            "m" => Ok(1.0),
            other => Err(C3dError::Format {
                file: self.file.clone(),
                message: format!("POINT:UNITS {other:?}: expected mm, cm or m"),
            }),
        }
    }

    /// A point's trajectory by label (also without a subject prefix such
    /// as "A22:"), in the file's units.
    pub fn point(&self, label: &str) -> Option<Vec<[f64; 3]>> {
        let i = self.point_index(label)?;
        Some(self.points.iter().map(|row| row[i]).collect())
    }

    pub(crate) fn point_index(&self, label: &str) -> Option<usize> {
        self.point_labels
            .iter()
            .position(|l| l == label)
            .or_else(|| {
                self.point_labels
                    .iter()
                    .position(|l| l.rsplit(':').next() == Some(label))
            })
    }

    /// The time of frame `i` (0-based), s, from the capture's start.
    pub fn frame_time(&self, i: usize) -> f64 {
        (self.first_frame - 1 + i) as f64 / self.point_rate
    }

    /// The subject's values the file has (Vicon writes them to PROCESSING):
    /// body mass (kg), height and leg lengths (mm), by name.
    pub(crate) fn subject_values(&self) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for group in ["PROCESSING", "SUBJECTS", "SUBJECT"] {
            for name in [
                "BODYMASS",
                "MASS",
                "HEIGHT",
                "LEFTLEGLENGTH",
                "RIGHTLEGLENGTH",
            ] {
                if let Some(v) = self
                    .parameters
                    .number(group, name)
                    .filter(|v| v.is_finite() && *v > 0.0)
                {
                    out.push((format!("{group}:{name}"), v));
                }
            }
        }
        out
    }

    /// Body mass in kg, when the file has it (PROCESSING:Bodymass, as Vicon
    /// writes it, or SUBJECTS:MASS / SUBJECT:MASS).
    pub fn body_mass(&self) -> Option<f64> {
        [
            "PROCESSING:BODYMASS",
            "SUBJECTS:MASS",
            "SUBJECT:MASS",
            "SUBJECT:WEIGHT",
        ]
        .iter()
        .filter_map(|k| {
            let (g, p) = k.split_once(':')?;
            self.parameters.number(g, p)
        })
        .find(|m| m.is_finite() && *m > 0.0)
    }
}

/// The parameter records from `at` to `end`.
fn parse_parameters(r: &Reader, mut at: usize, end: usize) -> Result<Parameters, String> {
    // Groups by the magnitude of their (negative) id: -128 has no i8
    // negation, and no parameter (ids 1 to 127) can belong to it.
    let mut groups: BTreeMap<u8, String> = BTreeMap::new();
    let mut pending: Vec<(i8, String, Parameter)> = Vec::new();
    let short =
        |what: &str, at: usize| format!("the parameter section ends inside {what} at byte {at}");
    while at + 2 <= end {
        let name_len = r.i8(at).ok_or_else(|| short("a record", at))?;
        let id = r.i8(at + 1).ok_or_else(|| short("a record", at))?;
        if name_len == 0 || id == 0 {
            break;
        }
        let n = name_len.unsigned_abs() as usize;
        let name_bytes = r.slice(at + 2, n).ok_or_else(|| short("a name", at))?;
        let name = String::from_utf8_lossy(name_bytes)
            .trim()
            .to_ascii_uppercase();
        let offset_at = at + 2 + n;
        let offset = r
            .u16(offset_at)
            .ok_or_else(|| short("a record", offset_at))? as usize;
        let body = offset_at + 2;
        if id < 0 {
            groups.insert(id.unsigned_abs(), name);
        } else {
            let kind = r.i8(body).ok_or_else(|| short(&name, body))?;
            let dims = r.u8(body + 1).ok_or_else(|| short(&name, body))? as usize;
            let dimensions: Vec<usize> = (0..dims)
                .map(|k| r.u8(body + 2 + k).map(|d| d as usize))
                .collect::<Option<_>>()
                .ok_or_else(|| short(&name, body))?;
            let count = dimensions
                .iter()
                .try_fold(1usize, |n, &d| n.checked_mul(d))
                .filter(|&n| n <= end)
                .ok_or_else(|| format!("parameter {name} at byte {at} has dimensions {dimensions:?}: more values than the file holds"))?;
            let width = kind.unsigned_abs() as usize;
            if !matches!(kind, -1 | 1 | 2 | 4) {
                return Err(format!(
                    "parameter {name} at byte {at} has data type {kind} (expected -1, 1, 2 or 4)"
                ));
            }
            let data_at = body + 2 + dims;
            let data = r
                .slice(data_at, count * width)
                .filter(|_| data_at + count * width <= end)
                .ok_or_else(|| short(&format!("the data of {name} ({count} values)"), data_at))?;
            let values = match kind {
                -1 => {
                    let (len, rest) = match dimensions.first() {
                        Some(&l) if l > 0 => (l, count / l),
                        _ => (count.max(1), 1),
                    };
                    let text: Vec<String> = (0..rest)
                        .map(|k| {
                            let s =
                                &data[(k * len).min(data.len())..((k + 1) * len).min(data.len())];
                            String::from_utf8_lossy(s)
                                .trim_end_matches([' ', '\0'])
                                .to_owned()
                        })
                        .collect();
                    Values::Chars(if dimensions.is_empty() && count == 0 {
                        Vec::new()
                    } else {
                        text
                    })
                }
                1 => Values::Bytes(data.to_vec()),
                2 => Values::Integers(
                    data.chunks_exact(2)
                        .map(|c| r.processor.i16([c[0], c[1]]))
                        .collect(),
                ),
                _ => Values::Floats(
                    data.chunks_exact(4)
                        .map(|c| r.processor.f32([c[0], c[1], c[2], c[3]]))
                        .collect(),
                ),
            };
            pending.push((id, name, Parameter { dimensions, values }));
        }
        if offset == 0 {
            break;
        }
        at = offset_at + offset;
    }
    let mut parameters = Parameters::default();
    for name in groups.values() {
        parameters.groups.entry(name.clone()).or_default();
    }
    for (id, name, p) in pending {
        let group = groups
            .get(&id.unsigned_abs())
            .cloned()
            .unwrap_or_else(|| format!("GROUP{id}"));
        parameters.groups.entry(group).or_default().insert(name, p);
    }
    Ok(parameters)
}

mod sections;

use sections::{AnalogScaling, Layout, labels, read_events, read_frames, read_parameter_section};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_floats_are_ieee_with_swapped_halves_over_four() {
        // 1.0 in DEC F-floating: sign 0, exponent 129, fraction 0.
        assert_eq!(Processor::Dec.f32([0x80, 0x40, 0x00, 0x00]), 1.0);
        // −2.5 = −0.625 × 2²: exponent 130, fraction .25 → 0xC120 0x0000.
        assert_eq!(Processor::Dec.f32([0x20, 0xC1, 0x00, 0x00]), -2.5);
        assert_eq!(Processor::Dec.f32([0, 0, 0, 0]), 0.0);
        assert_eq!(Processor::Sgi.f32(1.5f32.to_be_bytes()), 1.5);
        assert_eq!(Processor::Sgi.i16([0x01, 0x02]), 0x0102);
        assert_eq!(Processor::Intel.i16([0x01, 0x02]), 0x0201);
    }
}
