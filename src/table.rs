//! Reading kinematics tables and writing output tables, shared by the `knee`
//! command and the benchmarks: at file speed, on every core.
//!
//! Reading: a plain numeric CSV (no quotes, `\n` or `\r\n` line ends) is
//! split into one block of lines per core and parsed in parallel
//! ([`text::read_numeric_table`]); anything else goes through the `csv`
//! crate, whose results and messages are the reference. Writing: each value
//! in the shortest form that reads back to the same number, exactly as
//! Rust's `{:?}` writes it, formatted with `zmij`. `knee evaluate` of a
//! plain file does all of it in one pass per row ([`evaluate_plain`]),
//! with the general path for everything else.

use crate::gait::{GaitError, Kinematics};
use crate::model::{Coefficients, Inputs, Outputs};
use crate::text::{self, NumericTable, PlainText, blocks, cores};
use std::io::{Read, Write};
use std::path::Path;

/// A kinematics CSV with its optional per-row β2, F1 and F2 columns.
pub struct KinematicsTable {
    pub kinematics: Kinematics,
    pub table: NumericTable,
}

impl KinematicsTable {
    /// Reads a kinematics CSV file (columns by name, in any order; extra
    /// columns are kept in `table`, for per-row inputs): the one reader of
    /// the kinematics format.
    pub fn read(path: &Path) -> Result<Self, GaitError> {
        Self::parse(path, &text::read_text(path)?)
    }

    /// Parses CSV text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, GaitError> {
        let table = text::read_numeric_table(path, text)?;
        let kinematics = Kinematics::from_table(path, &table)?;
        Ok(KinematicsTable { kinematics, table })
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The file's line of data row `i`.
    pub fn line(&self, i: usize) -> u64 {
        self.table.lines[i]
    }
}

/// Where one model input comes from in each row of a table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source {
    /// The value of this column (an index into the row).
    Column(usize),
    /// This value in every row.
    Value(f64),
}

/// The columns of a table that give each row's time and model inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct InputColumns {
    /// The time column.
    pub time: usize,
    /// Each input of [`Inputs::NAMES`], in that order.
    pub inputs: [Source; Inputs::COUNT],
}

impl InputColumns {
    /// The model inputs of one row.
    #[inline]
    pub fn inputs(&self, row: &[f64]) -> Inputs {
        Inputs::from_array(std::array::from_fn(|k| match self.inputs[k] {
            Source::Column(j) => row[j],
            Source::Value(v) => v,
        }))
    }
}

/// The header line of [`write_outputs`] and [`evaluate_plain`]: `time` and
/// every output's name.
pub(crate) fn output_header() -> String {
    let mut header = String::from("time");
    for name in Outputs::NAMES {
        header.push(',');
        header.push_str(name);
    }
    header.push('\n');
    header
}

/// The text of [`write_outputs`] for every row of a plain table read from
/// `input`, handed to `out` piece by piece in file order ([`output_header`]
/// first): the file is read in chunks of whole lines while the chunks read
/// before are parsed, evaluated and formatted in one pass, one chunk per
/// core, and the texts of the chunks before those are handed out. `columns`
/// says where the inputs are, from the header. `out` may take the text
/// (`std::mem::take`) or leave it, to be reused.
///
/// Ok(false) where the general reading must decide, which then gives the
/// results or the error, and what `out` was given is to be discarded: a
/// file or a row the block reader leaves to the `csv` crate
/// ([`PlainText`]), no `columns` for its header, or a non-finite input or
/// output (whose row [`crate::Params::evaluate_all`] names). The results
/// are those of [`Coefficients::evaluate`], as in `evaluate_all`.
pub fn evaluate_plain<R: Read>(
    input: R,
    columns: impl FnOnce(&[String]) -> Option<InputColumns>,
    coefficients: &Coefficients,
    out: impl FnMut(&mut Vec<u8>) -> std::io::Result<()>,
) -> std::io::Result<bool> {
    evaluate_plain_in_chunks(input, columns, coefficients, out, CHUNK_BYTES)
}

/// The size of the chunks that [`evaluate_plain`] reads.
const CHUNK_BYTES: usize = 1 << 22;

fn evaluate_plain_in_chunks<R: Read>(
    input: R,
    columns: impl FnOnce(&[String]) -> Option<InputColumns>,
    coefficients: &Coefficients,
    mut out: impl FnMut(&mut Vec<u8>) -> std::io::Result<()>,
    chunk_bytes: usize,
) -> std::io::Result<bool> {
    let mut reader = LineChunks::new(input, chunk_bytes);
    let first = reader.next_chunk(Vec::new())?;
    let Some(plain) = std::str::from_utf8(&first).ok().and_then(PlainText::new) else {
        return Ok(false);
    };
    let Some(columns) = columns(&plain.header) else {
        return Ok(false);
    };
    let evaluate_chunk = |chunk: &[u8], mut text: Vec<u8>| {
        let lines = PlainText::lines(chunk)?;
        // The output of a row is about as long as its input.
        text.clear();
        text.reserve(chunk.len() + chunk.len() / 4);
        plain.visit_rows(lines, |_, row| {
            let Ok(out) = coefficients.evaluate(&columns.inputs(row)) else {
                return false;
            };
            format_row(&mut text, row[columns.time], &out);
            true
        })?;
        Some(text)
    };
    let cores = cores();
    out(&mut output_header().into_bytes())?;
    // Rounds of one chunk per core. While a round is evaluated, the texts
    // of the round before are handed out and the next round is read, into
    // the buffers of the rounds before.
    let (mut spare_chunks, mut spare_texts) = (Vec::new(), Vec::new());
    let mut round = vec![plain.body().as_bytes().to_vec()];
    round.append(&mut reader.next_round(cores - 1, &mut spare_chunks)?);
    let mut texts: Vec<Vec<u8>> = Vec::new();
    while !round.is_empty() {
        let (evaluated, handed_out, next) = std::thread::scope(|scope| {
            let workers: Vec<_> = (round.iter())
                .map(|chunk| {
                    let text = spare_texts.pop().unwrap_or_default();
                    scope.spawn(|| evaluate_chunk(chunk, text))
                })
                .collect();
            let handed_out = texts.iter_mut().try_for_each(&mut out);
            let next = reader.next_round(cores, &mut spare_chunks);
            let evaluated: Option<Vec<Vec<u8>>> = (workers.into_iter())
                .map(|w| w.join().expect("evaluating does not panic"))
                .collect();
            (evaluated, handed_out, next)
        });
        handed_out?;
        spare_texts.append(&mut texts);
        let Some(evaluated) = evaluated else {
            return Ok(false);
        };
        texts = evaluated;
        spare_chunks.append(&mut round);
        round = next?;
    }
    texts.iter_mut().try_for_each(&mut out)?;
    Ok(true)
}

/// A reader of whole lines, in chunks of about the same size.
struct LineChunks<R> {
    input: R,
    chunk_bytes: usize,
    /// The start of a line read past the last chunk's end.
    carry: Vec<u8>,
    done: bool,
}

impl<R: Read> LineChunks<R> {
    fn new(input: R, chunk_bytes: usize) -> Self {
        LineChunks {
            input,
            chunk_bytes,
            carry: Vec::new(),
            done: false,
        }
    }

    /// The next chunk of whole lines (the last one may lack its line end),
    /// in `buffer`; empty at the end.
    fn next_chunk(&mut self, mut buffer: Vec<u8>) -> std::io::Result<Vec<u8>> {
        buffer.clear();
        buffer.append(&mut self.carry);
        loop {
            // Read until the chunk is full and holds a line end.
            if buffer.len() >= self.chunk_bytes
                && let Some(end) = memchr::memrchr(b'\n', &buffer)
            {
                self.carry.extend_from_slice(&buffer[end + 1..]);
                buffer.truncate(end + 1);
                return Ok(buffer);
            }
            if self.done {
                return Ok(buffer);
            }
            // Up to the chunk's size, or half a chunk more for a long line.
            let room = (self.chunk_bytes.saturating_sub(buffer.len()))
                .max(self.chunk_bytes / 2)
                .max(1);
            match (&mut self.input).take(room as u64).read_to_end(&mut buffer) {
                Ok(0) => self.done = true,
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// Up to `n` chunks, in buffers taken from `spare`; none at the end.
    fn next_round(&mut self, n: usize, spare: &mut Vec<Vec<u8>>) -> std::io::Result<Vec<Vec<u8>>> {
        let mut round = Vec::with_capacity(n);
        for _ in 0..n {
            let chunk = self.next_chunk(spare.pop().unwrap_or_default())?;
            if chunk.is_empty() {
                break;
            }
            round.push(chunk);
        }
        Ok(round)
    }
}

/// Writes `time` and every output per row, each value in the shortest form
/// that reads back to the same number (as `{:?}` writes it), comma
/// separated with a header line.
pub fn write_outputs<W: Write>(
    mut out: W,
    time: &[f64],
    outputs: &[Outputs],
) -> std::io::Result<()> {
    out.write_all(output_header().as_bytes())?;
    let n = time.len().min(outputs.len());
    // Rounds of one block of rows per core, each block formatted by its
    // own thread into a buffer that the next round reuses.
    let cores = blocks(n, ROWS_PER_BLOCK);
    let mut buffers: Vec<Vec<u8>> = vec![Vec::new(); cores];
    for (time, outputs) in time[..n]
        .chunks(cores * ROWS_PER_BLOCK)
        .zip(outputs[..n].chunks(cores * ROWS_PER_BLOCK))
    {
        std::thread::scope(|scope| {
            for ((buffer, time), outputs) in buffers
                .iter_mut()
                .zip(time.chunks(ROWS_PER_BLOCK))
                .zip(outputs.chunks(ROWS_PER_BLOCK))
            {
                scope.spawn(move || format_rows(buffer, time, outputs));
            }
        });
        for buffer in &mut buffers {
            out.write_all(buffer)?;
            buffer.clear();
        }
    }
    out.flush()
}

/// Rows formatted per thread and round by [`write_outputs`].
const ROWS_PER_BLOCK: usize = 1 << 15;

/// Appends the rows of [`write_outputs`] to `text`.
fn format_rows(text: &mut Vec<u8>, time: &[f64], outputs: &[Outputs]) {
    // About 20 bytes per value.
    text.reserve(time.len() * (Outputs::COUNT + 1) * 20);
    for (t, o) in time.iter().zip(outputs) {
        format_row(text, *t, o);
    }
}

/// Appends one row of [`write_outputs`] to `text`.
#[inline]
fn format_row(text: &mut Vec<u8>, time: f64, outputs: &Outputs) {
    shortest::write(text, time);
    for v in outputs.to_array() {
        text.push(b',');
        shortest::write(text, v);
    }
    text.push(b'\n');
}

/// Shortest round-trip formatting, exactly as Rust's `{:?}` for `f64`.
pub mod shortest {
    /// Appends `v` as `format!("{v:?}")` would write it.
    #[inline]
    pub fn write(out: &mut Vec<u8>, v: f64) {
        if !v.is_finite() || may_tie(v) {
            out.extend_from_slice(format!("{v:?}").as_bytes());
            return;
        }
        let mut buffer = zmij::Buffer::new();
        let text = buffer.format_finite(v).as_bytes();
        // Both write the same shortest digits, in decimal notation for
        // 1e-4 <= |v| < 1e16 (and 0) and in exponential notation outside;
        // zmij writes a positive exponent with its sign ("1e+16"), and its
        // decimal range goes down to 1e-5: there, rewrite "0.0000ddd" as
        // "d.dde-5".
        let abs = v.abs();
        if abs >= 1e16 {
            out.extend(text.iter().filter(|&&b| b != b'+'));
        } else if abs < 1e-4 && abs != 0.0 && !text.contains(&b'e') {
            let (sign, unsigned) = match text.split_first() {
                Some((b'-', rest)) => (&b"-"[..], rest),
                _ => (&b""[..], text),
            };
            let digits = unsigned
                .strip_prefix(b"0.0000")
                .expect("zmij writes |v| in [1e-5, 1e-4) as 0.0000ddd");
            out.extend_from_slice(sign);
            out.push(digits[0]);
            if digits.len() > 1 {
                out.push(b'.');
                out.extend_from_slice(&digits[1..]);
            }
            out.extend_from_slice(b"e-5");
        } else {
            out.extend_from_slice(text);
        }
    }

    /// Whether two shortest forms of `v` may be equally close to it, where
    /// `zmij` and the standard library choose differently (zmij the even last
    /// digit, the standard library the larger): only when the exact decimal
    /// expansion of `v` is one digit longer than the shortest form, so at
    /// most 18 significant digits. v = m 2^q with m odd: for q < 0 the
    /// expansion has the digits of m 5^-q, fewer than 19 only if
    /// m 5^-q < 2^62; for q >= 0, v is an integer, whose shortest form is
    /// itself below 2^53. Those rare values take the standard library's path.
    #[inline]
    fn may_tie(v: f64) -> bool {
        let bits = v.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i32;
        let fraction = bits & ((1 << 52) - 1);
        let (m, q) = if biased == 0 {
            (fraction, -1074)
        } else {
            (fraction | (1 << 52), biased - 1075)
        };
        if m == 0 {
            return false;
        }
        let (m, q) = (m >> m.trailing_zeros(), q + m.trailing_zeros() as i32);
        if q >= 0 {
            return v.abs() >= 9007199254740992.0;
        }
        // 5^27 > 2^62: most values end here.
        if q < -26 {
            return false;
        }
        let bits_of_expansion = f64::from(64 - m.leading_zeros()) + f64::from(-q) * 5f64.log2();
        bits_of_expansion <= 62.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    fn shortest(v: f64) -> String {
        let mut out = Vec::new();
        shortest::write(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    /// The formatter against the standard library's `{:?}`: every kind of
    /// bit pattern, the notation boundaries and the special values.
    #[test]
    fn shortest_is_debug_formatting() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut values = vec![
            // Two shortest forms equally close: zmij and {:?} choose differently.
            f64::from_bits(0x4308ded3a5818a92),
            0.125,
            -2.5,
            1.0625,
            1e23,
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-4,
            -1e-4,
            1e-5,
            9.999999999999999e-5,
            1.5e-5,
            -2.5e-5,
            1e-6,
            1e15,
            1e16,
            9999999999999998.0,
            1e17,
            123456789.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for _ in 0..200_000 {
            values.push(f64::from_bits(rng.random()));
            // Gait-like magnitudes, and each decade from 1e-7 to 1e17.
            values.push(rng.random_range(-500.0..500.0));
            values.push(rng.random_range(1.0..10.0) * 10f64.powi(rng.random_range(-7..17)));
        }
        for v in values {
            assert_eq!(shortest(v), format!("{v:?}"), "{:#x}", v.to_bits());
        }
    }

    /// The table as the `csv` crate writes it with `{:?}` values (the
    /// writer `knee evaluate` used before), byte for byte, over several
    /// blocks of rows.
    #[test]
    fn outputs_are_written_as_the_csv_crate_writes_them() {
        let mut rng = StdRng::seed_from_u64(9);
        let n = 3 * ROWS_PER_BLOCK + 17;
        let time: Vec<f64> = (0..n).map(|i| i as f64 * 0.001).collect();
        let outputs: Vec<Outputs> = (0..n)
            .map(|_| {
                let mut a = [0.0; Outputs::COUNT];
                for v in &mut a {
                    *v = match rng.random_range(0..10) {
                        0 => 0.125,
                        1 => -0.0,
                        2 => rng.random_range(-1e-4..1e-4),
                        _ => rng.random_range(-300.0..300.0),
                    };
                }
                Outputs {
                    tau1: a[0],
                    tau2: a[1],
                    tau_hip: a[2],
                    knee_angle: a[3],
                    knee_power: a[4],
                    tau2_components: crate::model::Tau2Components {
                        inertial: a[5],
                        centripetal: a[6],
                        hip_acceleration: a[7],
                        gravity: a[8],
                        friction: a[9],
                        grf: a[10],
                    },
                }
            })
            .collect();
        let mut ours = Vec::new();
        write_outputs(&mut ours, &time, &outputs).unwrap();
        let mut reference = csv::Writer::from_writer(Vec::new());
        reference
            .write_record(std::iter::once("time").chain(Outputs::NAMES))
            .unwrap();
        for (t, o) in time.iter().zip(&outputs) {
            let row: Vec<String> = std::iter::once(*t)
                .chain(o.to_array())
                .map(|v| format!("{v:?}"))
                .collect();
            reference.write_record(&row).unwrap();
        }
        assert!(ours == reference.into_inner().unwrap());
    }

    /// A random kinematics table: the 13 input columns and time in a random
    /// order with an extra column, spaces around some fields, comments and
    /// empty lines; of `kind` 1 with a non-finite value somewhere, of kind 2
    /// with a field that is not a number.
    fn random_table(rng: &mut StdRng, rows: usize, kind: usize) -> (String, InputColumns) {
        let mut names: Vec<&str> = std::iter::once("time").chain(Inputs::NAMES).collect();
        names.push("extra");
        for i in (1..names.len()).rev() {
            names.swap(i, rng.random_range(0..=i));
        }
        let at = |name: &str| names.iter().position(|n| *n == name).unwrap();
        let columns = InputColumns {
            time: at("time"),
            inputs: std::array::from_fn(|k| Source::Column(at(Inputs::NAMES[k]))),
        };
        let mut text = names.join(",") + "\n";
        // In an input's column: time and the extra column are not checked.
        let input = Inputs::NAMES[rng.random_range(0..Inputs::COUNT)];
        let bad = (
            kind,
            rng.random_range(0..rows.max(1)) * names.len() + at(input),
        );
        for i in 0..rows {
            match rng.random_range(0..200) {
                0 => text += "# a comment\n",
                1 => text += "\n",
                _ => {}
            }
            let fields: Vec<String> = (0..names.len())
                .map(|j| match (bad, rng.random_range(0..400)) {
                    ((1, at), _) if at == i * names.len() + j => "inf".into(),
                    ((2, at), _) if at == i * names.len() + j => "x".into(),
                    (_, 0) => format!(" {:?}\t", rng.random_range(-1.0..1.0)),
                    _ => format!("{:?}", rng.random_range(-3.0..3.0) * (i % 7 + 1) as f64),
                })
                .collect();
            text += &fields.join(",");
            text += if rng.random_range(0..2) == 0 {
                "\n"
            } else {
                "\r\n"
            };
        }
        (text, columns)
    }

    /// The one-pass evaluation of a plain table gives the general path's
    /// text (read the table, take each row's inputs, evaluate_all,
    /// write_outputs) byte for byte, over several blocks; and leaves to it
    /// (None) every table with a non-finite value or a field that is not a
    /// number, where the general path gives the error.
    #[test]
    fn one_pass_evaluation_is_the_general_path() {
        let mut rng = StdRng::seed_from_u64(13);
        let params = crate::Params::default();
        let file = Path::new("t.csv");
        for rows in [0, 1, 5, 40, 300, 2_000, 60_000] {
            for kind in 0..3 {
                let (text, columns) = random_table(&mut rng, rows, kind);
                let names = Inputs::COUNT + 2;
                let table = text::read_numeric_table(file, &text);
                let general = table.as_ref().ok().and_then(|table| {
                    let inputs: Vec<Inputs> = (0..table.len())
                        .map(|i| columns.inputs(table.row(i)))
                        .collect();
                    let outputs = params.evaluate_all(&inputs).ok()?;
                    let time: Vec<f64> = (0..table.len())
                        .map(|i| table.row(i)[columns.time])
                        .collect();
                    let mut text = Vec::new();
                    write_outputs(&mut text, &time, &outputs).unwrap();
                    Some(text)
                });
                // Chunks of a few lines, of a line, of a part of a line, and the default.
                let chunk_bytes = match rows {
                    0..=300 => [1 << 10, 100, 1, CHUNK_BYTES][rng.random_range(0..4)],
                    _ => [1 << 12, 1 << 16, CHUNK_BYTES][rng.random_range(0..3)],
                };
                let mut written = Vec::new();
                let one_pass = evaluate_plain_in_chunks(
                    text.as_bytes(),
                    |header| (header.len() == names).then_some(columns.clone()),
                    &params.coefficients(),
                    |text: &mut Vec<u8>| {
                        written.extend_from_slice(text);
                        Ok(())
                    },
                    chunk_bytes,
                )
                .unwrap()
                .then_some(written);
                assert!(
                    one_pass == general,
                    "{rows} rows of kind {kind} in chunks of {chunk_bytes}"
                );
                assert!(
                    one_pass.is_some() == (kind == 0 || rows == 0),
                    "{rows} rows of kind {kind}"
                );
            }
        }
    }
}
