//! fmi2DeSerializeFMUstate on hostile buffers: truncated, bit-flipped,
//! foreign-version, oversized and random ones are all rejected with
//! fmi2Error, and the instance keeps its state. Soak mode:
//! `PROPTEST_CASES=1000000 cargo test --release --test fmi_state_buffers`.

mod common;

use proptest::prelude::*;
use std::ptr::null_mut;
use std::sync::OnceLock;
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::fmi::saved_state::{self, Field};
use transfemoral_knee::fmi::*;
use transfemoral_knee::knee_fmu::Knee;
use transfemoral_knee::knee_fmu::KneePayload;
use transfemoral_knee_fmu::*;

struct Instance(fmi2Component);
// SAFETY: the component is used by one test thread at a time (a Mutex below).
unsafe impl Send for Instance {}

fn instance() -> &'static std::sync::Mutex<Instance> {
    static INSTANCE: OnceLock<std::sync::Mutex<Instance>> = OnceLock::new();
    INSTANCE.get_or_init(|| {
        // the instance lives for the whole test run
        let c = common::instantiate("buffers", 1);
        common::initialize(c, &[]);
        // SAFETY: a live instance.
        assert_eq!(unsafe { fmi2DoStep(c, 0.0, 0.01, 1) }, 0);
        std::sync::Mutex::new(Instance(c))
    })
}

/// The serialized current state of the instance.
fn serialized(c: fmi2Component) -> Vec<u8> {
    // SAFETY: a live instance; buffers of the reported size.
    unsafe {
        let mut s = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), 0);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), 0);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size),
            0
        );
        assert_eq!(fmi2FreeFMUstate(c, &mut s), 0);
        bytes
    }
}

fn deserialize(c: fmi2Component, bytes: &[u8]) -> fmi2Status {
    let mut out = null_mut();
    // SAFETY: a live instance and a buffer of the stated size.
    let status = unsafe {
        fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut out)
    };
    if !out.is_null() {
        // SAFETY: a state created by the call above.
        unsafe { fmi2FreeFMUstate(c, &mut out) };
    }
    status
}

#[derive(Debug, Clone)]
enum Damage {
    Truncate(usize),
    FlipBit(usize, u8),
    Version(u32),
    Append(Vec<u8>),
    Random(Vec<u8>),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        any::<usize>().prop_map(Damage::Truncate),
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Damage::FlipBit(i, b)),
        any::<u32>()
            .prop_filter("a foreign version", |v| {
                *v != Knee::STATE_FORMAT_VERSION
            })
            .prop_map(Damage::Version),
        prop::collection::vec(any::<u8>(), 1..64).prop_map(Damage::Append),
        prop::collection::vec(any::<u8>(), 0..600).prop_map(Damage::Random),
    ]
}

#[test]
fn the_intact_buffer_round_trips() {
    let guard = instance().lock().unwrap();
    let bytes = serialized(guard.0);
    assert_eq!(deserialize(guard.0, &bytes), 0);
}

proptest! {
    #![proptest_config(common::proptest_config(50_000))]

    #[test]
    fn damaged_buffers_are_rejected_and_change_nothing(d in damage()) {
        let guard = instance().lock().unwrap();
        let c = guard.0;
        let good = serialized(c);
        let bad = match &d {
            Damage::Truncate(n) => good[..n % good.len()].to_vec(),
            Damage::FlipBit(i, b) => {
                let mut v = good.clone();
                v[i % good.len()] ^= 1 << b;
                v
            }
            Damage::Version(version) => {
                let mut v = good.clone();
                v[8..12].copy_from_slice(&version.to_le_bytes());
                v
            }
            Damage::Append(extra) => [good.as_slice(), extra].concat(),
            Damage::Random(r) => r.clone(),
        };
        // A damage that changes nothing (the same version written back) is
        // no case; passing it rather than rejecting it keeps a soak run of
        // a million cases under proptest's limit of global rejects.
        if bad == good {
            return Ok(());
        }
        prop_assert_eq!(deserialize(c, &bad), 3, "{:?} accepted", d);
        prop_assert_eq!(serialized(c), good);
    }
}

/// A field of the layout changed to `value` (little-endian, the field's
/// width), the checksum recomputed: a forged buffer that passes the
/// integrity checks, so only the validation of the values can refuse it.
fn forge(good: &[u8], field: &Field, value: &[u8]) -> Vec<u8> {
    let mut bytes = good.to_vec();
    bytes[field.offset..field.offset + field.width].copy_from_slice(&value[..field.width]);
    let body = bytes.len() - saved_state::CHECKSUM_LEN;
    // FNV-1a, 64 bits, as the format states
    let sum = bytes[..body].iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    bytes[body..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

/// Whether the standard and the variable table allow `value` in `field` of
/// the base state (a Co-Simulation instance in StepComplete at t = 0.01
/// after one step from 0, no stop time, parameters and choices at
/// their start values, derivative_source = inputs). Written from the FMI
/// 2.0 text and the model description, not from the FMU's reader.
fn allowed(field: &Field, value: f64, code: i64) -> bool {
    use transfemoral_knee::variables::{self, Causality, Kind, Storage, VARIABLES};
    let in_range = |storage: Storage| {
        let v = VARIABLES.iter().find(|v| v.storage == storage).unwrap();
        let Kind::Real(r) = v.kind else {
            unreachable!()
        };
        value.is_finite()
            && r.min.is_none_or(|m| value >= m)
            && r.max.is_none_or(|m| value <= m)
            && (v.causality == Causality::Input || r.min.is_some())
    };
    let start = |name: &str| {
        let v = variables::by_name(name).unwrap();
        let Kind::Real(r) = v.kind else {
            unreachable!()
        };
        r.start.unwrap()
    };
    match field.name {
        "inputs" => in_range(Storage::Input(field.index)),
        "parameters" => {
            // after initialization the parameters must also fit together:
            // masses, lengths and inertias > 0, 0 <= r <= L, g and beta1 >= 0
            let name = transfemoral_knee::variables::PARAMETER_NAMES[field.index];
            in_range(Storage::Parameter(field.index))
                && match name {
                    "m1" | "I1" | "m2" | "I2" => value > 0.0,
                    "L1" => value > 0.0 && start("r1") <= value,
                    "L2" => value > 0.0 && start("r2") <= value,
                    "r1" => (0.0..=start("L1")).contains(&value),
                    "r2" => (0.0..=start("L2")).contains(&value),
                    _ => value >= 0.0,
                }
        }
        "input_derivatives" => value.is_finite(),
        "time" => value.is_finite() && value >= 0.0, // not before the θ sample at 0
        "stop" => value.to_bits() == 0,              // no stop time defined: +0, as written
        "history.current_time" => value.is_finite() && value <= 0.01,
        "history.time" | "history.theta" => value == 0.0, // unused slots
        // codes
        "interface" => code == 1,
        // Instantiated, InitializationMode, StepComplete, Terminated; StepFailed
        // needs a discarded step, the Model Exchange states another interface
        "state" => matches!(code, 1 | 2 | 16 | 64),
        "has_stop" | "history.len" | "last_step" => code == 0,
        // friction_model and grf_point have two items, derivative_source three
        "choices" if field.index == 1 => matches!(code, 1..=3),
        "choices" => matches!(code, 1 | 2),
        "magic" | "version" | "guid" => false, // changed: never allowed
        other => panic!("a field the test does not know: {other}"),
    }
}

fn field_value() -> impl Strategy<Value = (f64, i64)> {
    prop_oneof![
        (-2.0f64..2.0).prop_map(|v| (v, 0)),
        prop::sample::select(vec![
            0.0,
            -0.0,
            0.01,
            1e-3,
            -1e-3,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e6,
            -1e6,
            0.5,
            150.0,
            1000.0,
        ])
        .prop_map(|v| (v, 0)),
        (-3i64..200).prop_map(|c| (c as f64, c)),
        any::<u32>().prop_map(|c| (c as f64, c as i64)),
    ]
}

proptest! {
    #![proptest_config(common::proptest_config(20_000))]

    /// Every field through forged but checksummed buffers: each value the
    /// standard and the variable table allow is accepted and restores to the
    /// same bytes; each other value is refused and changes nothing.
    #[test]
    fn forged_fields_are_validated_like_the_calls_that_set_them(
        which in any::<prop::sample::Index>(),
        (value, code) in field_value(),
    ) {
        let guard = instance().lock().unwrap();
        let c = guard.0;
        let good = serialized(c);
        let fields = saved_state::layout::<KneePayload>();
        let field = which.get(&fields);
        let encoded: Vec<u8> = match (field.name, field.width) {
            ("magic" | "guid", _) => {
                let mut v = good[field.offset..field.offset + field.width].to_vec();
                let i = (code.unsigned_abs() as usize) % v.len();
                v[i] = v[i].wrapping_add(1 + (code.unsigned_abs() % 250) as u8);
                v
            }
            (_, 8) => value.to_le_bytes().to_vec(),
            (_, 4) => (code as i32).to_le_bytes().to_vec(),
            (_, 1) => vec![code as u8],
            other => panic!("unexpected field {other:?}"),
        };
        let code = match field.width {
            1 => (code as u8) as i64,
            4 if field.name == "choices" => (code as i32) as i64,
            4 => (code as u32) as i64,
            _ => code,
        };
        let forged = forge(&good, field, &encoded);
        // A forged value equal to the saved one is no forgery (see above).
        if forged == good {
            return Ok(());
        }
        let expected = allowed(field, value, code);
        let mut state = null_mut();
        // SAFETY: a live instance and a buffer of the stated size.
        let status = unsafe {
            fmi2DeSerializeFMUstate(c, forged.as_ptr() as *const fmi2Byte, forged.len(), &mut state)
        };
        if expected {
            prop_assert_eq!(status, 0, "{:?} = {} / {} refused", field, value, code);
            // SAFETY: a state created by the call above; the base state is restored after.
            unsafe {
                let mut base = null_mut();
                prop_assert_eq!(fmi2GetFMUstate(c, &mut base), 0);
                prop_assert_eq!(fmi2SetFMUstate(c, state), 0);
                prop_assert_eq!(serialized(c), forged);
                prop_assert_eq!(fmi2SetFMUstate(c, base), 0);
                fmi2FreeFMUstate(c, &mut base);
                fmi2FreeFMUstate(c, &mut state);
            }
        } else {
            prop_assert_eq!(status, 3, "{:?} = {} / {} accepted", field, value, code);
            prop_assert!(state.is_null());
        }
        prop_assert_eq!(serialized(c), good);
    }
}
