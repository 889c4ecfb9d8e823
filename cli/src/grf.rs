//! `knee grf`: the ground reaction forces of a file as one CSV, per plate
//! (or force set): force on the subject (N), centre of pressure (m) and the
//! free moment about the vertical (N·m), in the file's lab axes.

use super::open_output;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;
use transfemoral_knee::c3d::C3dFile;
use transfemoral_knee::forceplate::{self, PlateOptions};
use transfemoral_knee::opensim::Storage;

/// Force plates of a .c3d file (or the force sets of an OpenSim .mot) as CSV.
#[derive(Args)]
pub(crate) struct GrfArgs {
    /// A .c3d file, or an OpenSim .mot/.sto ground reaction force file.
    file: PathBuf,
    /// Output file (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The centre of pressure only where the plate's vertical force is at
    /// least this, N (empty cells elsewhere).
    #[arg(long, default_value_t = 20.0)]
    threshold: f64,
    /// Zero-lag low-pass of the plate channels, Hz (C3D; default: none).
    #[arg(long)]
    lowpass: Option<f64>,
}

/// One plate's columns.
struct Columns {
    force: Vec<[f64; 3]>,
    cop: Vec<[f64; 3]>,
    tz: Vec<f64>,
}

impl GrfArgs {
    pub(crate) fn run(self) -> Result<()> {
        let extension = crate::extension(&self.file);
        let (time, plates) = match extension.as_str() {
            "c3d" => {
                let c3d = C3dFile::read(&self.file)?;
                let options = PlateOptions {
                    threshold: self.threshold,
                    lowpass: self.lowpass,
                };
                let mut time = Vec::new();
                let mut plates = Vec::new();
                for plate in forceplate::plates(&c3d)? {
                    let r = forceplate::record(&c3d, &plate, &options)?;
                    time = r.time;
                    plates.push(Columns {
                        force: r.force,
                        cop: r.cop,
                        tz: r.free_moment,
                    });
                }
                if plates.is_empty() {
                    bail!(
                        "{}: no force plates (FORCE_PLATFORM:USED is 0 or missing)",
                        self.file.display()
                    );
                }
                (time, plates)
            }
            "mot" | "sto" => {
                if self.lowpass.is_some() {
                    bail!(
                        "--lowpass is for C3D plates; a .mot file's forces are written as they are"
                    );
                }
                let storage = Storage::read(&self.file)?;
                let time = storage.column(&self.file, "time")?;
                let mut plates = Vec::new();
                for set in storage.force_sets() {
                    let get = |name: String| storage.column(&self.file, &name);
                    let three = |base: &str| -> Result<Vec<[f64; 3]>> {
                        let (x, y, z) = (
                            get(format!("{base}x"))?,
                            get(format!("{base}y"))?,
                            get(format!("{base}z"))?,
                        );
                        Ok((0..x.len()).map(|i| [x[i], y[i], z[i]]).collect())
                    };
                    let force = three(&set.force)?;
                    let mut cop = three(&set.point)?;
                    // OpenSim's lab: y up; the free moment about it.
                    let tz =
                        get(format!("{}y", set.torque)).unwrap_or_else(|_| vec![0.0; time.len()]);
                    for (c, f) in cop.iter_mut().zip(&force) {
                        if f[1].abs() < self.threshold {
                            *c = [f64::NAN; 3];
                        }
                    }
                    plates.push(Columns { force, cop, tz });
                }
                if plates.is_empty() {
                    bail!(
                        "{}: no force sets (columns ending in vx)",
                        self.file.display()
                    );
                }
                (time, plates)
            }
            other => bail!(
                "{}: extension {other:?}: knee grf reads .c3d and OpenSim .mot/.sto files",
                self.file.display()
            ),
        };
        let mut out = csv::Writer::from_writer(open_output(self.output.as_deref())?);
        let mut header = vec!["time".to_owned()];
        for k in 1..=plates.len() {
            for c in ["fx", "fy", "fz", "cop_x", "cop_y", "cop_z", "tz"] {
                header.push(format!("fp{k}_{c}"));
            }
        }
        out.write_record(&header)?;
        let cell = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v:?}")
            }
        };
        for (i, t) in time.iter().enumerate() {
            let mut row = vec![cell(*t)];
            for p in &plates {
                row.extend(p.force[i].iter().map(|v| cell(*v)));
                row.extend(p.cop[i].iter().map(|v| cell(*v)));
                row.push(cell(p.tz[i]));
            }
            out.write_record(&row)?;
        }
        out.flush()?;
        Ok(())
    }
}
