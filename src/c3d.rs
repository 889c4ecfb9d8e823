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
    /// either format ([`residual_word_of_float`]).
    pub points: Vec<Vec<[f64; 3]>>,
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
        let (points, analog) = read_frames(&r, &layout, &scaling);
        let events = read_events(&parameters).map_err(&bad)?;
        Ok(C3dFile {
            file: path.to_owned(),
            processor: r.processor,
            parameters,
            point_rate: layout.point_rate,
            first_frame: layout.first_frame,
            point_labels,
            point_unit,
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

    pub fn point_index(&self, label: &str) -> Option<usize> {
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
    pub fn subject_values(&self) -> Vec<(String, f64)> {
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

/// The header's checks, the processor type and the parameter section: the
/// reader in the processor's number format, the parameter block, the
/// parameters.
fn read_parameter_section(bytes: &[u8]) -> Result<(Reader<'_>, usize, Parameters), String> {
    if bytes.len() < BLOCK {
        return Err(format!(
            "{} bytes: too short for the 512-byte header",
            bytes.len()
        ));
    }
    if bytes[1] != 0x50 {
        return Err(format!(
            "byte 2 is 0x{:02x}, not the C3D key 0x50: not a C3D file",
            bytes[1]
        ));
    }
    let parameter_block = bytes[0] as usize;
    let blocks = bytes.len().div_ceil(BLOCK);
    if parameter_block < 2 || parameter_block > blocks {
        return Err(format!(
            "the header puts the parameter section at block {parameter_block}, but the file has blocks 2 to {blocks} after the header"
        ));
    }
    let p0 = (parameter_block - 1) * BLOCK;
    let processor = match bytes.get(p0 + 3) {
        Some(84) => Processor::Intel,
        Some(85) => Processor::Dec,
        Some(86) => Processor::Sgi,
        other => {
            return Err(format!(
                "processor type {} at byte {} (in the parameter section at block {parameter_block}, where the header puts it): expected 84 (Intel), 85 (DEC) or 86 (SGI/MIPS)",
                other.map_or("(none)".into(), |b| b.to_string()),
                p0 + 4
            ));
        }
    };
    let r = Reader { bytes, processor };
    let parameter_blocks = bytes[p0 + 2] as usize;
    let section_end = (p0 + parameter_blocks.max(1) * BLOCK).min(bytes.len());
    let parameters = parse_parameters(&r, p0 + 4, section_end)?;
    Ok((r, parameter_block, parameters))
}

/// Where the frames are and what they hold, from the header and the
/// parameters, checked against each other and against the file's length
/// before anything is allocated.
struct Layout {
    points_used: usize,
    /// Floating-point data (POINT:SCALE < 0), else 16-bit integers.
    float: bool,
    point_scale: f64,
    point_rate: f64,
    first_frame: usize,
    frames: usize,
    analog_used: usize,
    analog_per_frame: usize,
    analog_rate: f64,
    /// Bytes per frame and the byte offset of the first.
    frame_bytes: usize,
    start: usize,
}

impl Layout {
    fn of(r: &Reader, parameter_block: usize, parameters: &Parameters) -> Result<Layout, String> {
        // The header, in the processor's format.
        let word = |w: usize| r.u16(2 * w).expect("inside the 512-byte header") as usize;
        let header_points = word(1);
        let header_analog_per_frame = word(2);
        let first_frame = word(3);
        let last_frame = word(4);
        let scale = r.f32(12).expect("header");
        let data_block = word(8);
        let header_rate = r.f32(20).expect("header") as f64;

        let points_used = parameters
            .number("POINT", "USED")
            .map(|v| v as u16 as usize)
            .unwrap_or(header_points);
        if points_used != header_points {
            return Err(format!(
                "the header has {header_points} points per frame and POINT:USED says {points_used}: the point count does not match"
            ));
        }
        let point_scale = parameters.number("POINT", "SCALE").unwrap_or(scale as f64);
        let float = point_scale < 0.0;
        let point_rate = parameters.number("POINT", "RATE").unwrap_or(header_rate);
        if !(point_rate.is_finite() && point_rate > 0.0) {
            return Err(format!("POINT:RATE {point_rate}: not a frame rate"));
        }
        let data_start = parameters
            .number("POINT", "DATA_START")
            .map(|v| v as u16 as usize)
            .unwrap_or(data_block);
        if data_start < 2 || data_start <= parameter_block {
            return Err(format!(
                "the data start at block {data_start}, before the parameter section ends"
            ));
        }
        let frames = frame_count(parameters, first_frame, last_frame)?;
        let analog_used = parameters
            .number("ANALOG", "USED")
            .map(|v| v as u16 as usize)
            .unwrap_or(0);
        let analog_per_frame = if analog_used == 0 {
            0
        } else {
            if header_analog_per_frame % analog_used != 0 {
                return Err(format!(
                    "the header has {header_analog_per_frame} analog samples per frame, not a multiple of ANALOG:USED {analog_used}"
                ));
            }
            header_analog_per_frame / analog_used
        };
        let analog_rate = parameters
            .number("ANALOG", "RATE")
            .unwrap_or(point_rate * analog_per_frame as f64);

        // The data must be in the file before anything is allocated.
        let width = if float { 4 } else { 2 };
        let frame_bytes = (points_used * 4 + analog_per_frame * analog_used) * width;
        let start = (data_start - 1) * BLOCK;
        let needed = frames
            .checked_mul(frame_bytes)
            .and_then(|n| n.checked_add(start))
            .ok_or_else(|| format!("{frames} frames of {frame_bytes} bytes: too large"))?;
        if needed > r.bytes.len() {
            return Err(format!(
                "truncated: {frames} frames of {frame_bytes} bytes from block {data_start} need {needed} bytes, the file has {}",
                r.bytes.len()
            ));
        }
        Ok(Layout {
            points_used,
            float,
            point_scale,
            point_rate,
            first_frame,
            frames,
            analog_used,
            analog_per_frame,
            analog_rate,
            frame_bytes,
            start,
        })
    }

    /// Bytes per stored number.
    fn width(&self) -> usize {
        if self.float { 4 } else { 2 }
    }
}

/// The number of frames: the header's range, or for long captures the
/// 32-bit range in TRIAL.
fn frame_count(
    parameters: &Parameters,
    first_frame: usize,
    last_frame: usize,
) -> Result<usize, String> {
    let frames = if last_frame >= first_frame && first_frame >= 1 {
        last_frame - first_frame + 1
    } else {
        return Err(format!(
            "frames {first_frame} to {last_frame} in the header: no frames"
        ));
    };
    Ok(match parameters.numbers("TRIAL", "ACTUAL_END_FIELD") {
        Some(end) if end.len() >= 2 && frames == 65535 => {
            let start = parameters
                .numbers("TRIAL", "ACTUAL_START_FIELD")
                .unwrap_or_default();
            let word32 = |v: &[f64]| v[0] as u16 as usize + ((v[1] as u16 as usize) << 16);
            let s = if start.len() >= 2 { word32(&start) } else { 1 };
            word32(&end).saturating_sub(s) + 1
        }
        _ => frames,
    })
}

/// `n` labels of `group`: LABELS, then LABELS2, LABELS3, ... for more than
/// 255; the missing ones named by their group and number.
fn labels(parameters: &Parameters, group: &str, base: &str, n: usize) -> Vec<String> {
    let mut all = parameters.strings(group, base).unwrap_or_default();
    for k in 2.. {
        match parameters.strings(group, &format!("{base}{k}")) {
            Some(more) if all.len() < n => all.extend(more),
            _ => break,
        }
    }
    all.truncate(n);
    let have = all.len();
    all.extend((have..n).map(|i| format!("{group}{}", i + 1)));
    all
}

/// How stored analog numbers become values, one scale and offset per channel.
struct AnalogScaling {
    scale: Vec<f64>,
    offset: Vec<f64>,
    unsigned: bool,
    gen_scale: f64,
}

impl AnalogScaling {
    fn of(parameters: &Parameters, analog_used: usize) -> Result<AnalogScaling, String> {
        let scale = match parameters.numbers("ANALOG", "SCALE") {
            Some(v) if v.len() >= analog_used => v[..analog_used].to_vec(),
            None if analog_used == 0 => Vec::new(),
            Some(v) => {
                return Err(format!(
                    "ANALOG:SCALE has {} values for {analog_used} channels",
                    v.len()
                ));
            }
            None => vec![1.0; analog_used],
        };
        let unsigned = parameters
            .strings("ANALOG", "FORMAT")
            .and_then(|f| f.first().cloned())
            .is_some_and(|f| f.eq_ignore_ascii_case("UNSIGNED"));
        let offset: Vec<f64> = match parameters.get("ANALOG", "OFFSET") {
            Some(p) if unsigned => match &p.values {
                Values::Integers(v) => v.iter().map(|&x| x as u16 as f64).collect(),
                _ => p.numbers(),
            },
            Some(p) => p.numbers(),
            None => vec![0.0; analog_used],
        };
        if offset.len() < analog_used {
            return Err(format!(
                "ANALOG:OFFSET has {} values for {analog_used} channels",
                offset.len()
            ));
        }
        let gen_scale = parameters.number("ANALOG", "GEN_SCALE").unwrap_or(1.0);
        Ok(AnalogScaling {
            scale,
            offset,
            unsigned,
            gen_scale,
        })
    }
}

/// Every frame's points (NaN where the residual word marks a point
/// invalid) and every analog channel's samples; the layout has checked that
/// they are in the file.
fn read_frames(
    r: &Reader,
    layout: &Layout,
    scaling: &AnalogScaling,
) -> (Vec<Vec<[f64; 3]>>, Vec<Vec<f64>>) {
    let (float, width) = (layout.float, layout.width());
    let (points_used, analog_used) = (layout.points_used, layout.analog_used);
    let mut points = Vec::with_capacity(layout.frames);
    let mut analog = vec![Vec::with_capacity(layout.frames * layout.analog_per_frame); analog_used];
    let value = |at: usize| -> f64 {
        if float {
            r.f32(at).expect("checked above") as f64
        } else {
            r.i16(at).expect("checked above") as f64
        }
    };
    for f in 0..layout.frames {
        let base = layout.start + f * layout.frame_bytes;
        let mut row = Vec::with_capacity(points_used);
        for p in 0..points_used {
            let at = base + p * 4 * width;
            let word = if float {
                residual_word_of_float(r.f32(at + 12).expect("checked above"))
            } else {
                r.i16(at + 6).expect("checked above")
            };
            if word < 0 {
                row.push([f64::NAN; 3]);
            } else {
                let s = if float { 1.0 } else { layout.point_scale };
                row.push([0, 1, 2].map(|k| value(at + k * width) * s));
            }
        }
        points.push(row);
        let analog_base = base + points_used * 4 * width;
        for s in 0..layout.analog_per_frame {
            for (c, channel) in analog.iter_mut().enumerate() {
                let at = analog_base + (s * analog_used + c) * width;
                let raw = if float {
                    r.f32(at).expect("checked above") as f64
                } else if scaling.unsigned {
                    r.u16(at).expect("checked above") as f64
                } else {
                    r.i16(at).expect("checked above") as f64
                };
                channel.push((raw - scaling.offset[c]) * scaling.scale[c] * scaling.gen_scale);
            }
        }
    }
    (points, analog)
}

/// The events of the EVENT group (label, context, time in seconds).
fn read_events(parameters: &Parameters) -> Result<Vec<C3dEvent>, String> {
    let mut events = Vec::new();
    if let (Some(times), Some(labels)) = (
        parameters.numbers("EVENT", "TIMES"),
        parameters.strings("EVENT", "LABELS"),
    ) {
        let used = parameters
            .number("EVENT", "USED")
            .map_or(labels.len(), |u| u as u16 as usize);
        let contexts = parameters.strings("EVENT", "CONTEXTS").unwrap_or_default();
        if times.len() < 2 * used || labels.len() < used {
            return Err(format!(
                "EVENT:USED is {used}, but EVENT:TIMES has {} values and EVENT:LABELS {} labels",
                times.len(),
                labels.len()
            ));
        }
        for i in 0..used {
            events.push(C3dEvent {
                label: labels[i].clone(),
                context: contexts.get(i).cloned().unwrap_or_default(),
                time: 60.0 * times[2 * i] + times[2 * i + 1],
            });
        }
    }
    Ok(events)
}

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
