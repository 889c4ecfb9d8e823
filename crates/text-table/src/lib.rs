//! Numeric text tables: a file's text, CSV files of named numeric columns
//! (read in blocks of lines on every core when plain, by the `csv` crate
//! otherwise), column lookup and the uniform time grid, with their own
//! error. The gait toolkit, the output tables and the playback's record read
//! through here; this module imports nothing of the crate.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of reading a text table: the file, and where in it.
#[derive(Debug, Error)]
pub enum TextError {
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
}

/// The text of a file, or an error naming it.
pub fn read_text(path: &Path) -> Result<String, TextError> {
    std::fs::read_to_string(path).map_err(|source| TextError::Io {
        file: path.to_owned(),
        source,
    })
}

/// A parse error at a file's line and column.
pub fn parse_error(file: &Path, line: u64, column: usize, message: impl Into<String>) -> TextError {
    TextError::Parse {
        file: file.to_owned(),
        line,
        column,
        message: message.into(),
    }
}

/// The number of cores this process may use.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |c| c.get())
}

/// How many blocks a job of `n` items is split into: one per core, and
/// none smaller than `min_block` items.
pub fn blocks(n: usize, min_block: usize) -> usize {
    cores().min(n / min_block.max(1)).max(1)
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
pub fn read_numeric_table(file: &Path, text: &str) -> Result<NumericTable, TextError> {
    match read_plain_numeric_table(text) {
        Some(table) => Ok(table),
        None => read_numeric_table_with_csv(file, text),
    }
}

/// The `csv` crate's reading of [`read_numeric_table`].
fn read_numeric_table_with_csv(file: &Path, text: &str) -> Result<NumericTable, TextError> {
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
        let n_blocks = blocks(body.len(), min_bytes);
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

fn csv_error(file: &Path, e: csv::Error) -> TextError {
    let line = e.position().map_or(0, |p| p.line());
    parse_error(file, line, 1, e.to_string())
}

/// Finds a column by name in a CSV header.
pub fn column(file: &Path, header: &[String], name: &str) -> Result<Option<usize>, TextError> {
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
pub fn uniform_grid(file: &Path, lines: &[u64], time: &[f64]) -> Result<(f64, f64), TextError> {
    if time.len() < 2 {
        return Err(TextError::TooShort {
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
            return Err(TextError::NonUniformSampling {
                file: file.to_owned(),
                line,
                time: t,
                expected,
            });
        }
    }
    Ok((t0, dt))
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
