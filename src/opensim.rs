//! OpenSim's file formats, read directly: marker files (`.trc`), storage
//! files (`.mot`, `.sto`: ground reaction forces, IK results, ID results)
//! and ExternalLoads (`.xml`: which force set acts on which body), and the
//! storage format written for OpenSim users. Formats as OpenSim 4 documents
//! and writes them; every error names the file, the line and what is wrong.

use quick_xml::Reader;
use quick_xml::events::Event;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What went wrong reading an OpenSim file.
#[derive(Debug, Error)]
pub enum OpenSimError {
    #[error("{file}: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}:{line}: {message} ({format})")]
    Format {
        file: PathBuf,
        line: usize,
        format: &'static str,
        message: String,
    },
    #[error("{file}: no column {column} ({reason})")]
    MissingColumn {
        file: PathBuf,
        column: String,
        reason: String,
    },
}

const TRC: &str = "OpenSim .trc marker file";
const STORAGE: &str = "OpenSim .mot/.sto storage file";
const EXTERNAL_LOADS: &str = "OpenSim ExternalLoads .xml";

/// The error of line `line` of `path`, a file of `format`.
fn format_error<'a>(
    path: &'a Path,
    format: &'static str,
) -> impl Fn(usize, String) -> OpenSimError + 'a {
    move |line, message| OpenSimError::Format {
        file: path.to_owned(),
        line,
        format,
        message,
    }
}

fn read_text(path: &Path) -> Result<String, OpenSimError> {
    std::fs::read_to_string(path).map_err(|source| OpenSimError::Io {
        file: path.to_owned(),
        source,
    })
}

/// The length unit of a marker file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LengthUnit {
    Millimetre,
    Centimetre,
    Metre,
}

impl LengthUnit {
    fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimeters" | "millimetres" => Some(LengthUnit::Millimetre),
            "cm" | "centimeters" | "centimetres" => Some(LengthUnit::Centimetre),
            "m" | "meters" | "metres" => Some(LengthUnit::Metre),
            _ => None,
        }
    }

    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Centimetre => 1e-2,
            LengthUnit::Metre => 1.0,
        }
    }
}

/// A marker file: every marker's X, Y, Z per frame, in metres (converted
/// from the file's unit; a missing coordinate is NaN).
#[derive(Debug, Clone, PartialEq)]
pub struct TrcFile {
    pub data_rate: f64,
    /// The unit the file states (the coordinates here are in metres).
    pub unit: LengthUnit,
    pub markers: Vec<String>,
    pub frames: Vec<u64>,
    pub time: Vec<f64>,
    /// `coordinates[frame][marker]` = [x, y, z], m.
    pub coordinates: Vec<Vec<[f64; 3]>>,
}

impl TrcFile {
    pub fn read(path: &Path) -> Result<Self, OpenSimError> {
        Self::parse(path, &read_text(path)?)
    }

    /// Parses the text of a `.trc` file (`path` names it in errors): a
    /// `PathFileType` line, the names and the values of the header fields
    /// (DataRate, NumFrames, NumMarkers, Units, …), the marker names under
    /// `Frame#` and `Time`, the coordinate labels, then one row a frame.
    pub fn parse(path: &Path, text: &str) -> Result<Self, OpenSimError> {
        let bad = format_error(path, TRC);
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 5 || !lines[0].starts_with("PathFileType") {
            return Err(bad(
                1,
                "expected a first line `PathFileType 4 (X/Y/Z) …` and four header lines".into(),
            ));
        }
        // The keys and their values by position; some writers put empty
        // tab fields between the values (Rajagopal2016's trial: `100.0\t\t
        // 100.0\t\t238…`), which OpenSim's reader skips: then the values
        // are the non-empty fields, when they are as many as the keys.
        let keys: Vec<&str> = lines[1].split('\t').map(str::trim).collect();
        let mut values: Vec<&str> = lines[2].split('\t').map(str::trim).collect();
        let filled: Vec<&str> = values.iter().copied().filter(|v| !v.is_empty()).collect();
        if values.len() != keys.len() && filled.len() == keys.len() {
            values = filled;
        }
        let field = |name: &str| {
            keys.iter()
                .position(|k| *k == name)
                .and_then(|i| values.get(i).copied())
                .ok_or_else(|| bad(3, format!("the header has no {name} value")))
        };
        let data_rate: f64 = field("DataRate")?
            .parse()
            .map_err(|_| bad(3, "DataRate is not a number".into()))?;
        let num_markers = field("NumMarkers")?;
        let num_markers: usize = num_markers.parse().map_err(|_| {
            bad(
                3,
                format!(
                    "NumMarkers is not a whole number: {num_markers:?} (the keys {keys:?}, the values {values:?})"
                ),
            )
        })?;
        let units = field("Units")?;
        let unit = LengthUnit::parse(units)
            .ok_or_else(|| bad(3, format!("Units = {units:?}: expected mm, cm or m")))?;
        let names: Vec<&str> = lines[3].split('\t').map(str::trim).collect();
        if names.len() < 2 || names[0] != "Frame#" || names[1] != "Time" {
            return Err(bad(
                4,
                "expected the columns Frame# and Time, then the marker names".into(),
            ));
        }
        let markers: Vec<String> = names[2..]
            .iter()
            .filter(|n| !n.is_empty())
            .map(|n| n.to_string())
            .collect();
        if markers.len() != num_markers {
            return Err(bad(
                4,
                format!(
                    "{} marker names, but NumMarkers = {num_markers}",
                    markers.len()
                ),
            ));
        }
        let scale = unit.metres();
        let (mut frames, mut time, mut coordinates) = (Vec::new(), Vec::new(), Vec::new());
        for (i, line) in lines.iter().enumerate().skip(5) {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split('\t').collect();
            let number = |k: usize, what: &str| -> Result<f64, OpenSimError> {
                let cell = cells.get(k).map_or("", |c| c.trim());
                cell.parse()
                    .map_err(|_| bad(i + 1, format!("{what} {cell:?} is not a number")))
            };
            frames.push(number(0, "frame")? as u64);
            time.push(number(1, "time")?);
            let mut row = Vec::with_capacity(num_markers);
            for (m, marker) in markers.iter().enumerate() {
                let mut xyz = [f64::NAN; 3];
                for (axis, value) in xyz.iter_mut().enumerate() {
                    let k = 2 + 3 * m + axis;
                    match cells.get(k).map(|c| c.trim()) {
                        None | Some("") => {} // a gap: the marker was not seen
                        Some(_) => *value = number(k, marker)? * scale,
                    }
                }
                row.push(xyz);
            }
            coordinates.push(row);
        }
        Ok(TrcFile {
            data_rate,
            unit,
            markers,
            frames,
            time,
            coordinates,
        })
    }

    /// The trajectory of marker `name`, m, or an error naming the markers there are.
    pub fn marker(&self, path: &Path, name: &str) -> Result<Vec<[f64; 3]>, OpenSimError> {
        let i = self.markers.iter().position(|m| m == name).ok_or_else(|| {
            OpenSimError::MissingColumn {
                file: path.to_owned(),
                column: name.to_owned(),
                reason: format!("the markers are {}", self.markers.join(", ")),
            }
        })?;
        Ok(self.coordinates.iter().map(|row| row[i]).collect())
    }
}

/// A storage file (`.mot`, `.sto`): named columns over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    /// The first header line (the storage's name).
    pub name: String,
    /// `inDegrees=yes`: angles in degrees.
    pub in_degrees: bool,
    /// Column labels, the first one `time`.
    pub labels: Vec<String>,
    /// `rows[i][j]`: column `j` at row `i`.
    pub rows: Vec<Vec<f64>>,
}

impl Storage {
    pub fn read(path: &Path) -> Result<Self, OpenSimError> {
        Self::parse(path, &read_text(path)?)
    }

    /// Parses a storage file: header lines (`name`, `key=value`, …) up to
    /// `endheader`, a line of column labels, then one row of numbers a line
    /// (tab or space separated).
    pub fn parse(path: &Path, text: &str) -> Result<Self, OpenSimError> {
        let bad = format_error(path, STORAGE);
        let mut lines = text.lines().enumerate();
        let mut name = String::new();
        let mut in_degrees = false;
        let mut declared: (Option<usize>, Option<usize>) = (None, None);
        let mut ended = false;
        for (i, line) in lines.by_ref() {
            let line = line.trim();
            if line == "endheader" {
                ended = true;
                break;
            }
            match line.split_once('=') {
                Some(("inDegrees", v)) => in_degrees = v.trim() == "yes",
                Some(("nRows", v)) => declared.0 = v.trim().parse().ok(),
                Some(("nColumns", v)) => declared.1 = v.trim().parse().ok(),
                Some(_) => {}
                None if i == 0 => name = line.to_owned(),
                None => {}
            }
        }
        if !ended {
            return Err(bad(1, "no `endheader` line".into()));
        }
        let (label_line, labels) = lines
            .by_ref()
            .find(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| {
                (
                    i + 1,
                    l.split_whitespace().map(str::to_owned).collect::<Vec<_>>(),
                )
            })
            .ok_or_else(|| bad(1, "no column labels after `endheader`".into()))?;
        if labels.first().map(String::as_str) != Some("time") {
            return Err(bad(label_line, "the first column must be `time`".into()));
        }
        let mut rows = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let row: Vec<f64> = line
                .split_whitespace()
                .enumerate()
                .map(|(j, cell)| {
                    cell.parse().map_err(|_| {
                        bad(
                            i + 1,
                            format!(
                                "column {} = {cell:?} is not a number",
                                labels.get(j).map_or("(extra)", String::as_str)
                            ),
                        )
                    })
                })
                .collect::<Result<_, _>>()?;
            if row.len() != labels.len() {
                return Err(bad(
                    i + 1,
                    format!("{} values for {} columns", row.len(), labels.len()),
                ));
            }
            rows.push(row);
        }
        if let (Some(n), _) = declared
            && n != rows.len()
        {
            return Err(bad(1, format!("nRows={n}, but {} rows follow", rows.len())));
        }
        if let (_, Some(n)) = declared
            && n != labels.len()
        {
            return Err(bad(
                1,
                format!("nColumns={n}, but {} labels follow", labels.len()),
            ));
        }
        Ok(Storage {
            name,
            in_degrees,
            labels,
            rows,
        })
    }

    /// The force sets of a ground reaction force file, by OpenSim's column
    /// names (every `<base>vx` column starts one).
    pub fn force_sets(&self) -> Vec<ForceColumns> {
        self.labels
            .iter()
            .filter_map(|l| l.strip_suffix("vx"))
            .map(ForceColumns::of_base)
            .collect()
    }

    /// The column `label`, or an error naming the columns there are.
    pub fn column(&self, path: &Path, label: &str) -> Result<Vec<f64>, OpenSimError> {
        let j = self.labels.iter().position(|l| l == label).ok_or_else(|| {
            OpenSimError::MissingColumn {
                file: path.to_owned(),
                column: label.to_owned(),
                reason: format!("the columns are {}", self.labels.join(", ")),
            }
        })?;
        Ok(self.rows.iter().map(|r| r[j]).collect())
    }

    /// Writes a storage file (version 1, as OpenSim 4 writes them).
    pub fn write<W: Write>(&self, mut out: W) -> std::io::Result<()> {
        writeln!(out, "{}", self.name)?;
        writeln!(out, "version=1")?;
        writeln!(out, "nRows={}", self.rows.len())?;
        writeln!(out, "nColumns={}", self.labels.len())?;
        writeln!(
            out,
            "inDegrees={}",
            if self.in_degrees { "yes" } else { "no" }
        )?;
        writeln!(out, "endheader")?;
        writeln!(out, "{}", self.labels.join("\t"))?;
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
            writeln!(out, "{}", cells.join("\t"))?;
        }
        out.flush()
    }
}

/// The column prefixes of one force set in OpenSim's names: force
/// `<base>v`, point `<base>p`, torque `<base>` with "force_" turned into
/// "torque_" (ground_force_v, ground_force_p, ground_torque_).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceColumns {
    pub force: String,
    pub point: String,
    pub torque: String,
}

impl ForceColumns {
    fn of_base(base: &str) -> Self {
        ForceColumns {
            force: format!("{base}v"),
            point: format!("{base}p"),
            torque: base.replace("force_", "torque_"),
        }
    }

    /// The set whose force prefix is `force` (e.g. `1_ground_force_v`), or
    /// None when it does not end in `v` as OpenSim's do.
    pub(crate) fn from_force_prefix(force: &str) -> Option<Self> {
        force.strip_suffix('v').map(Self::of_base)
    }
}

/// One force set of an ExternalLoads file: the body it acts on and the
/// column prefixes of its force (`…x`, `…y`, `…z`), point and torque.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExternalForce {
    pub name: String,
    pub applied_to_body: String,
    pub force_identifier: String,
    pub point_identifier: String,
    pub torque_identifier: String,
}

/// An ExternalLoads file: its force sets and the storage file they read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExternalLoads {
    pub forces: Vec<ExternalForce>,
    pub datafile: Option<String>,
}

impl ExternalLoads {
    pub fn read(path: &Path) -> Result<Self, OpenSimError> {
        Self::parse(path, &read_text(path)?)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, OpenSimError> {
        let bad = |message: String| OpenSimError::Format {
            file: path.to_owned(),
            line: 0,
            format: EXTERNAL_LOADS,
            message,
        };
        let mut reader = Reader::from_str(text);
        let mut loads = ExternalLoads::default();
        let mut current: Option<ExternalForce> = None;
        let mut element = String::new();
        let mut seen_root = false;
        loop {
            match reader.read_event() {
                Err(e) => {
                    return Err(bad(format!(
                        "not well-formed XML at byte {}: {e}",
                        reader.buffer_position()
                    )));
                }
                Ok(Event::Eof) => break,
                Ok(Event::Start(start)) => {
                    let tag = start.name().as_ref().to_owned();
                    if tag == "ExternalLoads" {
                        seen_root = true;
                    }
                    if tag == "ExternalForce" {
                        let name = start
                            .attributes()
                            .flatten()
                            .find(|a| a.key.as_ref() == "name")
                            .map(|a| a.value.to_string())
                            .unwrap_or_default();
                        current = Some(ExternalForce {
                            name,
                            ..ExternalForce::default()
                        });
                    }
                    element = tag;
                }
                Ok(Event::Text(t)) => {
                    let value = t.as_ref().trim().to_owned();
                    match (current.as_mut(), element.as_str()) {
                        (Some(f), "applied_to_body") => f.applied_to_body = value,
                        (Some(f), "force_identifier") => f.force_identifier = value,
                        (Some(f), "point_identifier") => f.point_identifier = value,
                        (Some(f), "torque_identifier") => f.torque_identifier = value,
                        (None, "datafile") if !value.is_empty() => loads.datafile = Some(value),
                        _ => {}
                    }
                }
                Ok(Event::End(end)) => {
                    if end.name().as_ref() == "ExternalForce"
                        && let Some(f) = current.take()
                    {
                        loads.forces.push(f);
                    }
                    element.clear();
                }
                Ok(_) => {}
            }
        }
        if !seen_root {
            return Err(bad("no <ExternalLoads> element".into()));
        }
        Ok(loads)
    }

    /// The force set applied to `body` (e.g. `calcn_r`).
    pub fn on_body(&self, path: &Path, body: &str) -> Result<&ExternalForce, OpenSimError> {
        self.forces
            .iter()
            .find(|f| f.applied_to_body == body)
            .ok_or_else(|| OpenSimError::MissingColumn {
                file: path.to_owned(),
                column: format!("ExternalForce applied to {body}"),
                reason: format!(
                    "the forces act on {}",
                    self.forces
                        .iter()
                        .map(|f| format!("{} ({})", f.applied_to_body, f.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRC_TEXT: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t2\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0.00\t1000\t2000\t-500\t1\t2\t3\n2\t0.01\t1001\t2001\t-501\t\t\t\n";

    #[test]
    fn a_marker_file_in_mm_reads_in_metres_with_gaps_as_nan() {
        let trc = TrcFile::parse(Path::new("x.trc"), TRC_TEXT).unwrap();
        assert_eq!(trc.unit, LengthUnit::Millimetre);
        assert_eq!(trc.markers, ["A", "B"]);
        assert_eq!(trc.time, [0.0, 0.01]);
        assert_eq!(trc.coordinates[0][0], [1.0, 2.0, -0.5]);
        assert!(trc.coordinates[1][1].iter().all(|v| v.is_nan()));
        let err = trc.marker(Path::new("x.trc"), "C").unwrap_err().to_string();
        assert!(err.contains("no column C") && err.contains("A, B"), "{err}");
    }

    #[test]
    fn bad_marker_files_are_named_with_the_line() {
        let text = TRC_TEXT.replace("\tmm\n", "\tfeet\n");
        let err = TrcFile::parse(Path::new("x.trc"), &text)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("x.trc:3:") && err.contains("feet") && err.contains(".trc"),
            "{err}"
        );
        let text = TRC_TEXT.replace("1001", "l001");
        let err = TrcFile::parse(Path::new("x.trc"), &text)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("x.trc:8:") && err.contains("\"l001\""),
            "{err}"
        );
    }

    #[test]
    fn a_storage_file_round_trips_through_the_writer() {
        let storage = Storage {
            name: "knee".into(),
            in_degrees: false,
            labels: vec!["time".into(), "tau2".into()],
            rows: vec![vec![0.0, -1.25], vec![0.01, 3.0e-7]],
        };
        let mut bytes = Vec::new();
        storage.write(&mut bytes).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert_eq!(Storage::parse(Path::new("k.sto"), &text).unwrap(), storage);
        let err = Storage::parse(Path::new("k.sto"), &text.replace("nRows=2", "nRows=3"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("nRows=3, but 2 rows follow"), "{err}");
        let err = Storage::parse(Path::new("k.sto"), "no header\n1 2\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("endheader") && err.contains(".mot/.sto"),
            "{err}"
        );
    }
}
