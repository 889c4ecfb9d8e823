//! The gait-data commands: markers → kinematics (`inputs`), kinematics →
//! outputs at file speed (`evaluate`), gait events (`events`), and OpenSim
//! and C3D files as CSV (`convert`).

use super::*;

/// Markers (Winter's Table A.1 or CSV) → kinematics CSV named like the FMU's inputs.
#[derive(Args)]
pub(crate) struct InputsArgs {
    /// Winter Table A.1 file or CSV with time, hip_x, hip_y, knee_x, ... (s, m).
    markers: PathBuf,
    /// Output file (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Use the raw markers, without the 6 Hz zero-lag low-pass filter.
    #[arg(long)]
    no_filter: bool,
}

/// Kinematics CSV → one row of outputs (all torques and components) per input row.
#[derive(Args)]
pub(crate) struct EvaluateArgs {
    /// CSV with time, theta1, theta2, omega1, omega2, alpha1, alpha2, hip_ax, hip_ay
    /// and optionally beta2, F1, F2 columns.
    kinematics: PathBuf,
    /// Output file (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Knee friction β2, N·m·s/rad (overrides a beta2 column; default 0.3).
    #[arg(long)]
    beta2: Option<f64>,
    /// Horizontal ground reaction force F1, N (overrides an F1 column; default 0).
    #[arg(long)]
    f1: Option<f64>,
    /// Vertical ground reaction force F2, N (overrides an F2 column; default 0).
    #[arg(long)]
    f2: Option<f64>,
    #[command(flatten)]
    params: ParamArgs,
}

/// Gait events (heel strike, toe-off) of the right foot from raw markers.
#[derive(Args)]
pub(crate) struct EventsArgs {
    /// Marker file: Winter's Table A.1 format or CSV with heel and toe columns.
    markers: PathBuf,
}

pub(crate) fn evaluate(
    path: &Path,
    output: Option<&Path>,
    beta2: Option<f64>,
    f1: Option<f64>,
    f2: Option<f64>,
    params: &Params,
) -> Result<()> {
    let flags = InputFlags { beta2, f1, f2 };
    let storage = output.is_some_and(|p| extension(p) == "sto");
    // A plain CSV is read, evaluated and written in one pass per core; the
    // general reading below decides everything else, errors included.
    if !storage && let Ok(file) = std::fs::File::open(path) {
        let mut held = HeldOutput::new(output);
        let plain = evaluate_plain(
            file,
            |header| input_columns(path, header, flags, params).ok(),
            &params.coefficients(),
            |text| held.take(text),
        );
        if let Ok(true) = plain {
            return held.finish();
        }
        // Anything else, an I/O error too: what was held is dropped, and the
        // general reading decides.
    }
    let text = text::read_text(path)?;
    let table = KinematicsTable::parse(path, &text)?;
    let columns = input_columns(path, &table.table.header, flags, params)?;
    let inputs: Vec<Inputs> = (0..table.len())
        .map(|i| columns.inputs(table.table.row(i)))
        .collect();
    let outputs = params.evaluate_all(&inputs).map_err(|(i, e)| {
        anyhow::Error::new(e).context(format!("{}:{}", path.display(), table.line(i)))
    })?;
    if storage {
        // OpenSim's storage format, for OpenSim users
        let storage = opensim::Storage {
            name: "knee evaluate".into(),
            in_degrees: false,
            labels: std::iter::once("time")
                .chain(transfemoral_knee::Outputs::NAMES)
                .map(str::to_owned)
                .collect(),
            rows: table
                .kinematics
                .time
                .iter()
                .zip(&outputs)
                .map(|(t, o)| std::iter::once(*t).chain(o.to_array()).collect())
                .collect(),
        };
        storage.write(open_output(output)?)?;
        return Ok(());
    }
    write_outputs(open_output(output)?, &table.kinematics.time, &outputs)?;
    Ok(())
}

/// Where `knee evaluate`'s one pass keeps its text until every row is
/// evaluated, so that an error leaves the output as it was: beside a
/// regular output file (or where it is to be), in a temporary file that
/// then replaces it, with its permissions; otherwise (standard output, a
/// device, a link) in memory, written at the end.
pub(crate) enum HeldOutput {
    Beside {
        file: tempfile::NamedTempFile,
        target: PathBuf,
    },
    Memory {
        texts: Vec<Vec<u8>>,
        target: Option<PathBuf>,
    },
}

impl HeldOutput {
    fn new(output: Option<&Path>) -> Self {
        let in_memory = HeldOutput::Memory {
            texts: Vec::new(),
            target: output.map(Path::to_owned),
        };
        let Some(target) = output else {
            return in_memory;
        };
        let existing = match std::fs::symlink_metadata(target) {
            Ok(meta) if meta.file_type().is_file() => Some(meta.permissions()),
            Ok(_) => return in_memory,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(_) => return in_memory,
        };
        let dir = match target.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir,
            _ => Path::new("."),
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".knee-evaluate-").suffix(".tmp");
        // As File::create makes it: read and write for all, less the umask.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let Ok(file) = builder.tempfile_in(dir) else {
            return in_memory; // the general path's error says why, at the end
        };
        if let Some(permissions) = existing
            && std::fs::set_permissions(file.path(), permissions).is_err()
        {
            return in_memory;
        }
        HeldOutput::Beside {
            file,
            target: target.to_owned(),
        }
    }

    fn take(&mut self, text: &mut Vec<u8>) -> std::io::Result<()> {
        match self {
            HeldOutput::Beside { file, .. } => file.write_all(text),
            HeldOutput::Memory { texts, .. } => {
                texts.push(std::mem::take(text));
                Ok(())
            }
        }
    }

    fn finish(self) -> Result<()> {
        match self {
            HeldOutput::Beside { mut file, target } => {
                file.flush()?;
                file.persist(&target)
                    .with_context(|| format!("cannot write {}", target.display()))?;
            }
            HeldOutput::Memory { texts, target } => {
                let mut out = open_output(target.as_deref())?;
                for text in &texts {
                    out.write_all(text)?;
                }
                out.flush()?;
            }
        }
        Ok(())
    }
}

/// `knee evaluate`'s flags that set an input for every row.
#[derive(Clone, Copy)]
pub(crate) struct InputFlags {
    beta2: Option<f64>,
    f1: Option<f64>,
    f2: Option<f64>,
}

/// Where `knee evaluate` takes each input from: the kinematics columns,
/// β2, F1 and F2 from their flags, else their optional columns, else their
/// defaults; cop_dx and cop_dy from their columns, needed with
/// `--grf-point inputs`.
pub(crate) fn input_columns(
    path: &Path,
    header: &[String],
    flags: InputFlags,
    params: &Params,
) -> Result<InputColumns> {
    let [time, kinematic @ ..] = gait::kinematics_columns(path, header)?;
    let optional = |name: &str, flag: Option<f64>, default: f64| -> Result<Source> {
        Ok(match flag {
            Some(v) => Source::Value(v),
            None => {
                text::column(path, header, name)?.map_or(Source::Value(default), Source::Column)
            }
        })
    };
    let beta2 = optional("beta2", flags.beta2, DEFAULT_BETA2)?;
    let f1 = optional("F1", flags.f1, 0.0)?;
    let f2 = optional("F2", flags.f2, 0.0)?;
    // The point where F1, F2 act, from the knee: needed with --grf-point inputs.
    let cop = |name: &str| -> Result<Source> {
        match text::column(path, header, name)? {
            Some(column) => Ok(Source::Column(column)),
            None if params.grf_point == GrfPoint::Given => bail!(
                "{}: --grf-point inputs needs the columns cop_dx and cop_dy (m, from the knee joint centre to where the force acts, lab axes); column {name} is missing",
                path.display()
            ),
            None => Ok(Source::Value(0.0)),
        }
    };
    let (cop_dx, cop_dy) = (cop("cop_dx")?, cop("cop_dy")?);
    // The kinematics columns first, in the order of Inputs::NAMES.
    let mut inputs = [Source::Value(0.0); Inputs::COUNT];
    for (input, column) in inputs.iter_mut().zip(kinematic) {
        *input = Source::Column(column);
    }
    inputs[input_index::BETA2] = beta2;
    inputs[input_index::F1] = f1;
    inputs[input_index::F2] = f2;
    inputs[input_index::COP_DX] = cop_dx;
    inputs[input_index::COP_DY] = cop_dy;
    Ok(InputColumns { time, inputs })
}

/// Converts an OpenSim file to CSV: a `.trc` file as `time` and
/// `<marker>_x`, `_y`, `_z` in metres (from the file's unit; gaps empty),
/// a `.mot` or `.sto` file as its columns.
#[derive(Args)]
pub(crate) struct ConvertArgs {
    /// The .trc, .mot or .sto file.
    file: PathBuf,
    /// Output file (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// For a .c3d file: the analog channels (in their units, at the analog
    /// rate) instead of the points.
    #[arg(long)]
    analog: bool,
}

impl ConvertArgs {
    pub(crate) fn run(self) -> Result<()> {
        let extension = extension(&self.file);
        let mut out = csv::Writer::from_writer(open_output(self.output.as_deref())?);
        let number = |v: f64| {
            if v.is_nan() {
                String::new()
            } else {
                format!("{v:?}")
            }
        };
        match extension.as_str() {
            "trc" => {
                let trc = opensim::TrcFile::read(&self.file)?;
                let mut header = vec!["time".to_owned()];
                for m in &trc.markers {
                    header.extend(["x", "y", "z"].map(|a| format!("{m}_{a}")));
                }
                out.write_record(&header)?;
                for (t, row) in trc.time.iter().zip(&trc.coordinates) {
                    let cells =
                        std::iter::once(number(*t)).chain(row.iter().flatten().map(|v| number(*v)));
                    out.write_record(cells)?;
                }
            }
            "mot" | "sto" => {
                let storage = opensim::Storage::read(&self.file)?;
                out.write_record(&storage.labels)?;
                for row in &storage.rows {
                    out.write_record(row.iter().map(|v| number(*v)))?;
                }
            }
            "c3d" => {
                let c3d = transfemoral_knee::c3d::C3dFile::read(&self.file)?;
                if self.analog {
                    out.write_record(
                        std::iter::once("time").chain(c3d.analog_labels.iter().map(String::as_str)),
                    )?;
                    let n = c3d.analog.first().map_or(0, Vec::len);
                    let t0 = (c3d.first_frame - 1) as f64 / c3d.point_rate;
                    for i in 0..n {
                        let t = t0 + i as f64 / c3d.analog_rate;
                        out.write_record(
                            std::iter::once(number(t))
                                .chain(c3d.analog.iter().map(|c| number(c[i]))),
                        )?;
                    }
                } else {
                    let metres = c3d.point_metres()?;
                    let mut header = vec!["time".to_owned()];
                    for m in &c3d.point_labels {
                        header.extend(["x", "y", "z"].map(|a| format!("{m}_{a}")));
                    }
                    out.write_record(&header)?;
                    for (i, row) in c3d.points.iter().enumerate() {
                        let cells = std::iter::once(number(c3d.frame_time(i)))
                            .chain(row.iter().flatten().map(|v| number(v * metres)));
                        out.write_record(cells)?;
                    }
                }
            }
            other => bail!(
                "{}: extension {other:?}: knee convert reads OpenSim .trc, .mot and .sto files and .c3d files",
                self.file.display()
            ),
        }
        out.flush()?;
        Ok(())
    }
}

impl InputsArgs {
    pub(crate) fn run(self) -> Result<()> {
        let m = Markers::read(&self.markers)?;
        let kin = Kinematics::from_markers(&m, !self.no_filter)?;
        kin.write_csv(open_output(self.output.as_deref())?)?;
        Ok(())
    }
}

impl EvaluateArgs {
    pub(crate) fn run(self) -> Result<()> {
        evaluate(
            &self.kinematics,
            self.output.as_deref(),
            self.beta2,
            self.f1,
            self.f2,
            &self.params.params()?,
        )
    }
}

impl EventsArgs {
    pub(crate) fn run(self) -> Result<()> {
        let m = Markers::read(&self.markers)?;
        let events = GaitEvents::detect(&m)?;
        if events.events.is_empty() {
            bail!("no gait events found in {}", self.markers.display());
        }
        println!("{:<12} {:>6} {:>9}", "event", "frame", "time (s)");
        for e in &events.events {
            println!(
                "{:<12} {:>6} {:>9.4}",
                e.kind.to_string(),
                e.index + 1,
                m.t0 + e.index as f64 * m.dt
            );
        }
        // The stance of the first stride: its toe-off is the first one
        // inside it (a record may begin with a toe-off before any strike).
        if let Some(stride) = events.first_stride()
            && let Some(&to) = events.toe_offs().iter().find(|&&to| stride.contains(&to))
        {
            let stance = (to - stride.start()) as f64 / (stride.end() - stride.start()) as f64;
            println!("stance: {:.1} % of the stride", 100.0 * stance);
        }
        Ok(())
    }
}
