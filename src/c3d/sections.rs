//! The sections of a C3D file after its parameters are read: the header
//! checked against them, the layout of the frames, and the points, analog
//! samples and events read from it.

use super::*;

/// The header's checks, the processor type and the parameter section: the
/// reader in the processor's number format, the parameter block, the
/// parameters.
pub(super) fn read_parameter_section(
    bytes: &[u8],
) -> Result<(Reader<'_>, usize, Parameters), String> {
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
pub(super) struct Layout {
    pub(super) points_used: usize,
    /// Floating-point data (POINT:SCALE < 0), else 16-bit integers.
    pub(super) float: bool,
    pub(super) point_scale: f64,
    pub(super) point_rate: f64,
    pub(super) first_frame: usize,
    pub(super) frames: usize,
    pub(super) analog_used: usize,
    pub(super) analog_per_frame: usize,
    pub(super) analog_rate: f64,
    /// Bytes per frame and the byte offset of the first.
    pub(super) frame_bytes: usize,
    pub(super) start: usize,
}

impl Layout {
    pub(super) fn of(
        r: &Reader,
        parameter_block: usize,
        parameters: &Parameters,
    ) -> Result<Layout, String> {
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
    pub(super) fn width(&self) -> usize {
        if self.float { 4 } else { 2 }
    }
}

/// The number of frames: the header's range, or for long captures the
/// 32-bit range in TRIAL.
pub(super) fn frame_count(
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
pub(super) fn labels(parameters: &Parameters, group: &str, base: &str, n: usize) -> Vec<String> {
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
pub(super) struct AnalogScaling {
    scale: Vec<f64>,
    offset: Vec<f64>,
    unsigned: bool,
    gen_scale: f64,
}

impl AnalogScaling {
    pub(super) fn of(parameters: &Parameters, analog_used: usize) -> Result<AnalogScaling, String> {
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

/// What the data section holds: [frame][point] positions, each point's
/// gaps, [channel][sample] analog values.
pub(super) type Frames = (Vec<Vec<[f64; 3]>>, Vec<PointGaps>, Vec<Vec<f64>>);

/// Every frame's points (NaN where the residual word marks a point
/// invalid, or at exactly the origin with a residual of 0), each point's
/// gaps counted, and every analog channel's samples; the layout has
/// checked that they are in the file.
pub(super) fn read_frames(
    r: &Reader,
    layout: &Layout,
    scaling: &AnalogScaling,
    modelled: &[bool],
) -> Frames {
    let (float, width) = (layout.float, layout.width());
    let (points_used, analog_used) = (layout.points_used, layout.analog_used);
    let mut points = Vec::with_capacity(layout.frames);
    let mut gaps = vec![PointGaps::default(); points_used];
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
        for (p, gap) in gaps.iter_mut().enumerate() {
            let at = base + p * 4 * width;
            let word = if float {
                residual_word_of_float(r.f32(at + 12).expect("checked above"))
            } else {
                r.i16(at + 6).expect("checked above")
            };
            if word < 0 {
                gap.invalid += 1;
                row.push([f64::NAN; 3]);
                continue;
            }
            let s = if float { 1.0 } else { layout.point_scale };
            let xyz = [0, 1, 2].map(|k| value(at + k * width) * s);
            if word & 0xff == 0 && xyz == [0.0; 3] && !modelled.get(p).copied().unwrap_or(false) {
                gap.origin += 1;
                row.push([f64::NAN; 3]);
            } else {
                row.push(xyz);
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
    (points, gaps, analog)
}

/// The events of the EVENT group (label, context, time in seconds).
pub(super) fn read_events(parameters: &Parameters) -> Result<Vec<C3dEvent>, String> {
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
