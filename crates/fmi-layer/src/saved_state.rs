//! The byte layout of a serialized FMU state (fmi2SerializeFMUstate),
//! declared once: [`RawState::visit`] lists the FMI layer's fields (the
//! envelope) around the model's payload ([`Payload::visit`]); writing,
//! reading, the length and the public [`layout`] all follow that one list.
//!
//! The format: magic bytes and version of the model, the GUID, the
//! interface, the state machine's state, the time and the stop time, the
//! model's payload, the last step's status; little-endian, then an FNV-1a
//! checksum of everything before it. Reading checks the magic bytes, the
//! version, the length and the checksum here; whether the values could come
//! from a run is checked by the instance (the envelope) and the model (its
//! payload).

/// A model's part of a saved state: its fields in byte order, and the
/// identity of its format. The layout knows a model only through this
/// (the model trait names its payload type: `Model::Payload`).
pub trait Payload: Default + Copy {
    /// The magic bytes that begin this model's serialized FMU states.
    const MAGIC: [u8; 8];
    /// The version of their format.
    const FORMAT_VERSION: u32;
    /// Every field, in byte order.
    fn visit(&mut self, io: &mut impl FieldIo);
}

/// Length of a GUID in braces.
pub(crate) const GUID_LEN: usize = 38;
/// Length of the trailing checksum.
pub const CHECKSUM_LEN: usize = 8;

/// Rewrites the trailing checksum of `bytes` over every byte before it: a
/// forged state, as a fuzzer or a test makes one, then reaches the checks
/// of its fields instead of the checksum's (the checksum detects damage,
/// it authenticates nothing). Shorter than a checksum: left alone.
pub fn reseal(bytes: &mut [u8]) {
    if let Some(at) = bytes.len().checked_sub(CHECKSUM_LEN) {
        let sum = fnv1a(&bytes[..at]);
        bytes[at..].copy_from_slice(&sum.to_le_bytes());
    }
}

/// The fields of a serialized state as stored, before any validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawState<P> {
    pub magic: [u8; 8],
    pub version: u32,
    pub guid: [u8; GUID_LEN],
    /// fmi2Type of the instance that saved it.
    pub interface: u8,
    /// The state machine's state ([`super::instance::ModelState`] bits).
    pub state: u32,
    pub time: f64,
    /// 1 when a stop time was set in fmi2SetupExperiment, else 0.
    pub has_stop: u8,
    /// The stop time (+0 when none).
    pub stop: f64,
    /// The model's fields.
    pub payload: P,
    /// fmi2Status of the last fmi2DoStep.
    pub last_step: u8,
}

impl<P: Default> Default for RawState<P> {
    fn default() -> Self {
        RawState {
            magic: [0; 8],
            version: 0,
            guid: [0; GUID_LEN],
            interface: 0,
            state: 0,
            time: 0.0,
            has_stop: 0,
            stop: 0.0,
            payload: P::default(),
            last_step: 0,
        }
    }
}

/// What visits the fields: a writer, a reader or a describer. `name` and
/// `index` (the element of an array field, 0 for a scalar) describe the
/// field in [`layout`].
pub trait FieldIo {
    fn bytes(&mut self, name: &'static str, value: &mut [u8]);
    fn u8(&mut self, name: &'static str, index: usize, value: &mut u8);
    fn u32(&mut self, name: &'static str, value: &mut u32);
    fn i32(&mut self, name: &'static str, index: usize, value: &mut i32);
    fn f64(&mut self, name: &'static str, index: usize, value: &mut f64);
}

impl<P: Payload> RawState<P> {
    /// Every field, in byte order: the one declaration of the layout.
    fn visit(&mut self, io: &mut impl FieldIo) {
        io.bytes("magic", &mut self.magic);
        io.u32("version", &mut self.version);
        io.bytes("guid", &mut self.guid);
        io.u8("interface", 0, &mut self.interface);
        io.u32("state", &mut self.state);
        io.f64("time", 0, &mut self.time);
        io.u8("has_stop", 0, &mut self.has_stop);
        io.f64("stop", 0, &mut self.stop);
        self.payload.visit(io);
        io.u8("last_step", 0, &mut self.last_step);
    }
}

/// The serialized bytes of `raw`, checksum included.
pub fn to_bytes<P: Payload>(mut raw: RawState<P>) -> Vec<u8> {
    let mut writer = Writer(Vec::with_capacity(serialized_len::<P>()));
    raw.visit(&mut writer);
    let mut out = writer.0;
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// The fields of `bytes`, or why they are not a state of this model's format.
pub fn from_bytes<P: Payload>(bytes: &[u8]) -> Result<RawState<P>, String> {
    if bytes.len() < 12 || bytes[..8] != P::MAGIC {
        return Err(format!(
            "not a state of this FMU (wrong magic bytes; expected {:?})",
            String::from_utf8_lossy(&P::MAGIC)
        ));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != P::FORMAT_VERSION {
        return Err(format!(
            "format version {version}, this FMU reads version {}",
            P::FORMAT_VERSION
        ));
    }
    let expected = serialized_len::<P>();
    if bytes.len() != expected {
        return Err(format!(
            "expected exactly {expected} bytes (truncated or oversized)"
        ));
    }
    let (body, sum) = bytes.split_at(expected - CHECKSUM_LEN);
    if fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
        return Err("checksum mismatch (corrupted buffer)".into());
    }
    let mut raw = RawState::default();
    raw.visit(&mut Reader { bytes: body, at: 0 });
    Ok(raw)
}

/// One field of the layout: its name, the element index within an array
/// field (0 for a scalar), where it starts and how many bytes it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    pub index: usize,
    pub offset: usize,
    pub width: usize,
}

/// The layout of a serialized state with payload `P`, checksum excluded
/// (it follows the last field and covers every byte before it).
pub fn layout<P: Payload>() -> Vec<Field> {
    let mut describer = Describer(Vec::new(), 0);
    RawState::<P>::default().visit(&mut describer);
    describer.0
}

/// The length of every serialized state with payload `P` (the format has
/// no variable part), counted by visiting the fields.
pub fn serialized_len<P: Payload>() -> usize {
    let mut counter = Counter(0);
    RawState::<P>::default().visit(&mut counter);
    counter.0 + CHECKSUM_LEN
}

/// FNV-1a, 64 bits: detects damaged buffers (not an authentication).
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Writer(Vec<u8>);

impl FieldIo for Writer {
    fn bytes(&mut self, _: &'static str, value: &mut [u8]) {
        self.0.extend_from_slice(value);
    }
    fn u8(&mut self, _: &'static str, _: usize, value: &mut u8) {
        self.0.push(*value);
    }
    fn u32(&mut self, _: &'static str, value: &mut u32) {
        self.0.extend_from_slice(&value.to_le_bytes());
    }
    fn i32(&mut self, _: &'static str, _: usize, value: &mut i32) {
        self.0.extend_from_slice(&value.to_le_bytes());
    }
    fn f64(&mut self, _: &'static str, _: usize, value: &mut f64) {
        self.0.extend_from_slice(&value.to_le_bytes());
    }
}

/// Reads a body whose length was checked against [`serialized_len`].
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let out = self.bytes[self.at..self.at + N]
            .try_into()
            .expect("length checked");
        self.at += N;
        out
    }
}

impl FieldIo for Reader<'_> {
    fn bytes(&mut self, _: &'static str, value: &mut [u8]) {
        value.copy_from_slice(&self.bytes[self.at..self.at + value.len()]);
        self.at += value.len();
    }
    fn u8(&mut self, _: &'static str, _: usize, value: &mut u8) {
        *value = self.take::<1>()[0];
    }
    fn u32(&mut self, _: &'static str, value: &mut u32) {
        *value = u32::from_le_bytes(self.take());
    }
    fn i32(&mut self, _: &'static str, _: usize, value: &mut i32) {
        *value = i32::from_le_bytes(self.take());
    }
    fn f64(&mut self, _: &'static str, _: usize, value: &mut f64) {
        *value = f64::from_le_bytes(self.take());
    }
}

struct Describer(Vec<Field>, usize);

impl Describer {
    fn add(&mut self, name: &'static str, index: usize, width: usize) {
        self.0.push(Field {
            name,
            index,
            offset: self.1,
            width,
        });
        self.1 += width;
    }
}

impl FieldIo for Describer {
    fn bytes(&mut self, name: &'static str, value: &mut [u8]) {
        self.add(name, 0, value.len());
    }
    fn u8(&mut self, name: &'static str, index: usize, _: &mut u8) {
        self.add(name, index, 1);
    }
    fn u32(&mut self, name: &'static str, _: &mut u32) {
        self.add(name, 0, 4);
    }
    fn i32(&mut self, name: &'static str, index: usize, _: &mut i32) {
        self.add(name, index, 4);
    }
    fn f64(&mut self, name: &'static str, index: usize, _: &mut f64) {
        self.add(name, index, 8);
    }
}

/// Counts the bytes of the fields.
struct Counter(usize);

impl FieldIo for Counter {
    fn bytes(&mut self, _: &'static str, value: &mut [u8]) {
        self.0 += value.len();
    }
    fn u8(&mut self, _: &'static str, _: usize, _: &mut u8) {
        self.0 += 1;
    }
    fn u32(&mut self, _: &'static str, _: &mut u32) {
        self.0 += 4;
    }
    fn i32(&mut self, _: &'static str, _: usize, _: &mut i32) {
        self.0 += 4;
    }
    fn f64(&mut self, _: &'static str, _: usize, _: &mut f64) {
        self.0 += 8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Default, Clone, Copy, PartialEq)]
    struct One(f64);

    impl Payload for One {
        const MAGIC: [u8; 8] = *b"ONEFIELD";
        const FORMAT_VERSION: u32 = 1;
        fn visit(&mut self, io: &mut impl FieldIo) {
            io.f64("x", 0, &mut self.0);
        }
    }

    #[test]
    fn a_resealed_forgery_reaches_its_fields_and_an_unsealed_one_does_not() {
        let raw = RawState {
            magic: One::MAGIC,
            version: One::FORMAT_VERSION,
            payload: One(1.5),
            ..RawState::default()
        };
        let mut bytes = to_bytes(raw);
        let x = layout::<One>()
            .into_iter()
            .find(|f| f.name == "x")
            .expect("the payload's field");
        bytes[x.offset..x.offset + 8].copy_from_slice(&(-7.25f64).to_le_bytes());
        assert_eq!(
            from_bytes::<One>(&bytes).unwrap_err(),
            "checksum mismatch (corrupted buffer)"
        );
        reseal(&mut bytes);
        assert_eq!(from_bytes::<One>(&bytes).unwrap().payload, One(-7.25));
        let mut short = [1u8; 5];
        reseal(&mut short);
        assert_eq!(short, [1u8; 5]);
    }
}
