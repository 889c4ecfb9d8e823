//! Writing the .fmu archive: fixed entry order, timestamps and permissions,
//! so that two builds of the same sources give identical bytes.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One file of the archive.
pub struct Entry {
    pub path: String,
    pub contents: Vec<u8>,
    pub executable: bool,
}

/// Writes `entries` (in the given order) to `fmu`.
pub fn write_fmu(fmu: &Path, entries: &[Entry]) -> Result<()> {
    if let Some(dir) = fmu.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(fmu, archive(entries)?)
        .with_context(|| format!("cannot create {}", fmu.display()))
}

/// The archive of `entries` (in the given order), in memory.
pub fn archive(entries: &[Entry]) -> Result<Vec<u8>> {
    let mut zip = ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for e in entries {
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .compression_level(Some(9))
            .last_modified_time(DateTime::default())
            .unix_permissions(if e.executable { 0o755 } else { 0o644 });
        zip.start_file(e.path.as_str(), options)?;
        zip.write_all(&e.contents)?;
    }
    Ok(zip.finish()?.into_inner())
}

/// Extracts `fmu` into `dir` (for the demo and tests).
pub fn extract(fmu: &Path, dir: &Path) -> Result<()> {
    let file =
        std::fs::File::open(fmu).with_context(|| format!("cannot open {}", fmu.display()))?;
    let mut archive = zip::ZipArchive::new(file)?;
    archive.extract(dir)?;
    Ok(())
}
