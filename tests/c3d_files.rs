//! The C3D reader on files written here byte by byte in each processor
//! format (values known by construction), and on damaged copies of the
//! c3d.org samples: a clear error naming the file and what is wrong, never a
//! panic.

use proptest::prelude::*;
use std::path::Path;
use transfemoral_knee::c3d::{C3dFile, Processor};
use transfemoral_knee::forceplate;

const SAMPLES: [&str; 4] = [
    "data/c3d-samples/sample_03_gait-pig.c3d",
    "data/c3d-samples/sample_03_gait-raw.c3d",
    "data/c3d-samples/sample_06_newwalk.c3d",
    "data/c3d-samples/sample_26_Walking_Hybrid_1_1.c3d",
];

/// Numbers in a processor's byte order.
struct Encoder(Processor);

impl Encoder {
    fn i16(&self, v: i16) -> [u8; 2] {
        match self.0 {
            Processor::Sgi => v.to_be_bytes(),
            _ => v.to_le_bytes(),
        }
    }
    fn f32(&self, v: f32) -> [u8; 4] {
        match self.0 {
            Processor::Intel => v.to_le_bytes(),
            Processor::Sgi => v.to_be_bytes(),
            // DEC F-floating: four times the IEEE bits, 16-bit halves swapped.
            Processor::Dec => {
                let b = (v * 4.0).to_le_bytes();
                [b[2], b[3], b[0], b[1]]
            }
        }
    }
}

enum Data {
    Ints(Vec<i16>),
    Floats(Vec<f32>),
    Text(Vec<&'static str>),
}

/// A parameter record: name, group id, dimensions, data.
fn record(e: &Encoder, name: &str, group: i8, data: &Data, last: bool) -> Vec<u8> {
    let mut body = Vec::new();
    match data {
        Data::Ints(v) => {
            body.push(2u8);
            body.extend([1u8, v.len() as u8]);
            for x in v {
                body.extend(e.i16(*x));
            }
        }
        Data::Floats(v) => {
            body.push(4u8);
            body.extend([1u8, v.len() as u8]);
            for x in v {
                body.extend(e.f32(*x));
            }
        }
        Data::Text(v) => {
            let width = v.iter().map(|s| s.len()).max().unwrap_or(0);
            body.push(0xFF); // -1: characters
            body.extend([2u8, width as u8, v.len() as u8]);
            for s in v {
                body.extend(format!("{s:<width$}").bytes());
            }
        }
    }
    body.push(0); // no description
    let mut out = vec![name.len() as u8, group as u8];
    out.extend(name.bytes());
    let next = if last { 0 } else { (body.len() + 2) as i16 };
    out.extend(e.i16(next));
    out.extend(body);
    out
}

fn group(e: &Encoder, name: &str, id: i8) -> Vec<u8> {
    let mut out = vec![name.len() as u8, (-id) as u8];
    out.extend(name.bytes());
    out.extend(e.i16(3));
    out.push(0);
    out
}

/// A file with two points over three frames (integer format, scale 0.5)
/// and two analog channels at two samples per frame.
fn small_file(processor: Processor) -> Vec<u8> {
    small_file_in(processor, false)
}

/// The fourth word of each point sample, [frame][point], and whether the
/// specification makes the sample invalid: the word as a signed 16-bit
/// integer is negative. Integer files store the word; floating-point files
/// its integer value as a float (65535.0 is the word -1, 32517.0 the word
/// 0x7F05: camera bits 8 to 14 and residual 5, valid).
const INTEGER_WORDS: [[i16; 2]; 3] = [[0x0102, 0x7F05], [0, -1], [0x8005u16 as i16, 0x0102]];
const FLOAT_WORDS: [[f32; 2]; 3] = [[0.0, 32517.0], [0.5, 65535.0], [-1.0, 258.0]];
const INVALID: [[bool; 2]; 3] = [[false, false], [false, true], [true, false]];

/// [`small_file`], or with `float` its floating-point form (POINT:SCALE
/// -0.5, the same coordinates and analog values stored as floats).
fn small_file_in(processor: Processor, float: bool) -> Vec<u8> {
    let e = Encoder(processor);
    let scale = if float { -0.5 } else { 0.5 };
    let code = match processor {
        Processor::Intel => 84,
        Processor::Dec => 85,
        Processor::Sgi => 86,
    };
    let mut params = vec![0u8, 0x50, 1, code];
    params.extend(group(&e, "POINT", 1));
    params.extend(record(&e, "USED", 1, &Data::Ints(vec![2]), false));
    params.extend(record(&e, "SCALE", 1, &Data::Floats(vec![scale]), false));
    params.extend(record(&e, "RATE", 1, &Data::Floats(vec![100.0]), false));
    params.extend(record(&e, "DATA_START", 1, &Data::Ints(vec![3]), false));
    params.extend(record(
        &e,
        "LABELS",
        1,
        &Data::Text(vec!["HIP", "KNEE"]),
        false,
    ));
    params.extend(record(&e, "UNITS", 1, &Data::Text(vec!["mm"]), false));
    params.extend(group(&e, "ANALOG", 2));
    params.extend(record(&e, "USED", 2, &Data::Ints(vec![2]), false));
    params.extend(record(
        &e,
        "LABELS",
        2,
        &Data::Text(vec!["FZ", "MX"]),
        false,
    ));
    params.extend(record(
        &e,
        "SCALE",
        2,
        &Data::Floats(vec![0.25, -2.0]),
        false,
    ));
    params.extend(record(&e, "OFFSET", 2, &Data::Ints(vec![10, -4]), false));
    params.extend(record(&e, "GEN_SCALE", 2, &Data::Floats(vec![2.0]), false));
    params.extend(record(&e, "RATE", 2, &Data::Floats(vec![200.0]), true));
    params.resize(512, 0);

    let mut header = vec![0u8; 512];
    header[0] = 2; // parameters in block 2
    header[1] = 0x50;
    let mut put = |word: usize, b: &[u8]| header[2 * word..2 * word + b.len()].copy_from_slice(b);
    put(1, &e.i16(2)); // points
    put(2, &e.i16(4)); // analog samples per frame: 2 channels × 2
    put(3, &e.i16(1)); // first frame
    put(4, &e.i16(3)); // last frame
    put(6, &e.f32(scale)); // scale
    put(8, &e.i16(3)); // data start block
    put(9, &e.i16(2)); // analog samples per channel per frame
    put(10, &e.f32(100.0));

    let mut data = Vec::new();
    let number = |data: &mut Vec<u8>, v: i16, times: f32| {
        if float {
            data.extend(e.f32(v as f32 * times));
        } else {
            data.extend(e.i16(v));
        }
    };
    for f in 0..3i16 {
        for p in 0..2i16 {
            for k in 0..3i16 {
                number(&mut data, 100 * f + 10 * p + k, 0.5);
            }
            let (fu, pu) = (f as usize, p as usize);
            if float {
                data.extend(e.f32(FLOAT_WORDS[fu][pu]));
            } else {
                data.extend(e.i16(INTEGER_WORDS[fu][pu]));
            }
        }
        for s in 0..2i16 {
            number(&mut data, 20 + 4 * f + 2 * s, 1.0); // FZ
            number(&mut data, -(f + s), 1.0); // MX
        }
    }
    let mut bytes = header;
    bytes.extend(params);
    bytes.extend(data);
    bytes
}

#[test]
fn every_processor_format_reads_the_same_values() {
    for processor in [Processor::Intel, Processor::Dec, Processor::Sgi] {
        let c = C3dFile::parse(Path::new("small.c3d"), &small_file(processor)).unwrap();
        assert_eq!(c.processor, processor);
        assert_eq!(c.point_labels, ["HIP", "KNEE"]);
        assert_eq!(c.point_rate, 100.0);
        assert_eq!(c.points.len(), 3);
        // Integer points times the scale 0.5.
        assert_eq!(c.points[2][1], [105.0, 105.5, 106.0]);
        assert!(
            c.points[1][1].iter().all(|v| v.is_nan()),
            "a negative residual word"
        );
        assert_eq!(c.points[1][0], [50.0, 50.5, 51.0]);
        // (raw − offset) × scale × general scale.
        assert_eq!(c.analog_labels, ["FZ", "MX"]);
        assert_eq!(c.analog_per_frame, 2);
        assert_eq!(c.analog[0].len(), 6);
        assert_eq!(c.analog[0][3], ((20 + 4 + 2) as f64 - 10.0) * 0.25 * 2.0);
        assert_eq!(c.analog[1][5], (-(2 + 1) as f64 + 4.0) * -2.0 * 2.0);
        assert_eq!(c.frame_time(2), 0.02);
        assert_eq!(c.point_metres().unwrap(), 1e-3);
    }
}

#[test]
fn a_negative_residual_word_is_a_gap_in_either_format_and_camera_bits_are_not() {
    for processor in [Processor::Intel, Processor::Dec, Processor::Sgi] {
        for float in [false, true] {
            let c =
                C3dFile::parse(Path::new("small.c3d"), &small_file_in(processor, float)).unwrap();
            for (f, row) in c.points.iter().enumerate() {
                for (p, point) in row.iter().enumerate() {
                    let what = format!("{processor:?}, float {float}, frame {f}, point {p}");
                    if INVALID[f][p] {
                        assert!(point.iter().all(|v| v.is_nan()), "{what}: {point:?}");
                    } else {
                        let expected = [0, 1, 2].map(|k| (100 * f + 10 * p + k) as f64 * 0.5);
                        assert_eq!(*point, expected, "{what}");
                    }
                }
            }
            // The analog channels read alike in both formats.
            assert_eq!(c.analog[0][3], ((20 + 4 + 2) as f64 - 10.0) * 0.25 * 2.0);
        }
    }
    use transfemoral_knee::c3d::residual_word_of_float;
    assert_eq!(residual_word_of_float(65535.0), -1);
    assert_eq!(residual_word_of_float(-1.0), -1);
    assert_eq!(residual_word_of_float(32517.0), 0x7F05);
    assert_eq!(residual_word_of_float(f32::NAN), -1);
}

fn error_of(bytes: &[u8]) -> String {
    C3dFile::parse(Path::new("bad.c3d"), bytes)
        .map(|_| ())
        .expect_err("a damaged file is refused")
        .to_string()
}

#[test]
fn damaged_files_name_what_is_wrong() {
    let good = std::fs::read(SAMPLES[0]).unwrap();
    let err = error_of(&good[..good.len() - 1000]);
    assert!(
        err.starts_with("bad.c3d: truncated:") && err.contains("need"),
        "{err}"
    );
    let err = error_of(&good[..300]);
    assert!(err.contains("300 bytes") && err.contains("header"), "{err}");
    let mut b = good.clone();
    b[0] = 200;
    let err = error_of(&b);
    assert!(
        err.contains("in the parameter section at block 200, where the header puts it"),
        "{err}"
    );
    b[0] = 255;
    assert!(error_of(&b).contains("parameter section at block 255"));
    let mut b = good.clone();
    b[1] = 0x51;
    assert!(error_of(&b).contains("not a C3D file"));
    // The header's point count against POINT:USED (DEC: little-endian words).
    let mut b = good.clone();
    b[2] = b[2].wrapping_add(1);
    let err = error_of(&b);
    assert!(err.contains("the point count does not match"), "{err}");
    let mut b = good.clone();
    b[512 + 3] = 99;
    assert!(error_of(&b).contains("processor type 99 at byte 516"));
}

#[test]
fn an_unsupported_plate_type_is_named() {
    let mut c = C3dFile::read(Path::new(SAMPLES[0])).unwrap();
    let types = c
        .parameters
        .groups
        .get_mut("FORCE_PLATFORM")
        .unwrap()
        .get_mut("TYPE")
        .unwrap();
    types.values = transfemoral_knee::c3d::Values::Integers(vec![2, 5]);
    let err = forceplate::plates(&c).unwrap_err().to_string();
    assert!(
        err.contains("sample_03_gait-pig.c3d")
            && err.contains("force plate 2 is of type 5")
            && err.contains("2, 3 and 4"),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Random damage of a sample (bytes changed in the header, the
    /// parameter section or the data, or the file cut short): the reader and
    /// the plates either work or say what is wrong with the file's name;
    /// a panic fails the test.
    #[test]
    fn randomly_damaged_samples_never_panic(
        sample in 0..SAMPLES.len(),
        cut in proptest::option::of(0.0f64..1.0),
        changes in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 0..8),
        in_front in any::<bool>(),
    ) {
        let mut bytes = std::fs::read(SAMPLES[sample]).unwrap();
        for (at, value) in changes {
            // Mostly the first blocks (header and parameters), where a byte
            // changes the structure; else anywhere.
            let span = if in_front { bytes.len().min(8 * 512) } else { bytes.len() };
            let i = ((at * span as f64) as usize).min(bytes.len() - 1);
            bytes[i] = value;
        }
        if let Some(cut) = cut {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        match C3dFile::parse(Path::new("damaged.c3d"), &bytes) {
            Err(e) => prop_assert!(e.to_string().starts_with("damaged.c3d: "), "{e}"),
            Ok(c) => {
                if let Ok(plates) = forceplate::plates(&c) {
                    for p in &plates {
                        if let Err(e) = forceplate::record(&c, p, &forceplate::PlateOptions::default()) {
                            prop_assert!(e.to_string().starts_with("damaged.c3d: "), "{e}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn plates_can_be_low_passed_and_the_centre_of_pressure_follows_the_threshold() {
    let c = C3dFile::read(Path::new(SAMPLES[2])).unwrap();
    let plates = forceplate::plates(&c).unwrap();
    assert_eq!(plates.len(), 2);
    assert!(
        plates
            .iter()
            .all(|p| p.type_number == 4 && p.calibration.is_some())
    );
    let raw = forceplate::record(&c, &plates[0], &forceplate::PlateOptions::default()).unwrap();
    let options = forceplate::PlateOptions {
        lowpass: Some(20.0),
        ..forceplate::PlateOptions::default()
    };
    let smooth = forceplate::record(&c, &plates[0], &options).unwrap();
    let peak = |r: &forceplate::PlateRecord| r.force.iter().map(|f| f[2]).fold(0.0, f64::max);
    assert!((peak(&smooth) / peak(&raw) - 1.0).abs() < 0.05);
    assert_ne!(smooth.force, raw.force);
    // A higher threshold gives the centre of pressure at fewer samples.
    let strict = forceplate::PlateOptions {
        threshold: 200.0,
        ..forceplate::PlateOptions::default()
    };
    let strict = forceplate::record(&c, &plates[0], &strict).unwrap();
    let given = |r: &forceplate::PlateRecord| r.cop.iter().filter(|c| c[0].is_finite()).count();
    assert!(given(&strict) < given(&raw) && given(&strict) > 0);
    for (c, f) in strict.cop.iter().zip(&strict.force) {
        assert_eq!(c[0].is_finite(), f[2].abs() >= 200.0);
    }
}

/// A sample at exactly (0, 0, 0) with a residual of 0 is a gap (older
/// writers mark gaps so), counted apart from the file's invalid samples;
/// one at the origin with another residual is a point like any other.
#[test]
fn a_sample_at_the_origin_with_residual_zero_is_a_gap_and_counted() {
    // Frame 0, point 0 moved to the origin: in the float file its word is
    // 0.0 (residual 0), in the integer file 0x0102 (residual 2).
    let mut float = small_file_in(Processor::Intel, true);
    float[1024 + 4..1024 + 12].fill(0);
    let c = C3dFile::parse(Path::new("small.c3d"), &float).unwrap();
    assert!(
        c.points[0][0].iter().all(|v| v.is_nan()),
        "{:?}",
        c.points[0][0]
    );
    use transfemoral_knee::c3d::PointGaps;
    assert_eq!(
        c.gaps,
        [
            PointGaps {
                invalid: 1,
                origin: 1
            },
            PointGaps {
                invalid: 1,
                origin: 0
            }
        ]
    );
    let mut integer = small_file_in(Processor::Intel, false);
    integer[1024 + 2..1024 + 6].fill(0);
    let c = C3dFile::parse(Path::new("small.c3d"), &integer).unwrap();
    assert_eq!(c.points[0][0], [0.0; 3]);
    assert_eq!(
        c.gaps[0],
        PointGaps {
            invalid: 1,
            origin: 0
        }
    );
}

/// A model's output stored as a point (Plug-in Gait's powers, listed in
/// POINT:POWERS) keeps its zeros: the origin rule is for markers only.
#[test]
fn a_modelled_points_zero_is_a_value_not_a_gap() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/c3d-samples/sample_03_gait-pig.c3d");
    let c = C3dFile::read(&path).unwrap();
    let power = c
        .point_labels
        .iter()
        .position(|l| l == "A22:LHipPower")
        .unwrap();
    assert_eq!(c.gaps[power].origin, 0);
    let zeros = c.points.iter().filter(|row| row[power] == [0.0; 3]).count();
    assert_eq!(zeros, 81, "its zeros are read as values");
    assert!(
        c.gaps.iter().all(|g| g.origin == 0),
        "no marker of this file is at the origin"
    );
}
