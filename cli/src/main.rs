//! `knee`: the transfemoral knee model from the command line.

mod analyze;
mod figures;
mod grf;
mod wording;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use transfemoral_knee::analysis::{Bound, Coefficients};
use transfemoral_knee::gait::{self, GaitEvents, Kinematics, Markers};
use transfemoral_knee::model::{
    DEFAULT_BETA2, FrictionModel, GrfPoint, Inputs, Params, input_index,
};
use transfemoral_knee::opensim;
use transfemoral_knee::study::{GrfMode, Study, TABLE2, Window};
use transfemoral_knee::table::{
    InputColumns, KinematicsTable, Source, evaluate_plain, write_outputs,
};
use transfemoral_knee::text;

#[derive(Parser)]
#[command(
    name = "knee",
    version,
    about = "Knee and hip torques of a transfemoral prosthesis (Kameni Nteutse & Geletu 2024)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Markers (Winter's Table A.1 or CSV) → kinematics CSV named like the FMU's inputs.
    Inputs(InputsArgs),
    /// Kinematics CSV → one row of outputs (all torques and components) per input row.
    Evaluate(EvaluateArgs),
    /// Gait events (heel strike, toe-off) of the right foot from raw markers.
    Events(EventsArgs),
    /// The paper's Table 2: NRMSE of its six (F1, F2, beta2) cases, both windows, beside the paper's.
    Table2(Table2Args),
    /// Steady-state knee torque tau2,ss(theta2) over the stride's shank angles (paper Fig. 2).
    Steady(SteadyArgs),
    /// tau2(t) and NRMSE for a list of beta2, F1 or F2 values, the other two fixed as in the
    /// paper (Figs. 3, 5, 4).
    Sweep(SweepArgs),
    /// The (beta2, F1, F2) that minimise the NRMSE; any of them fixed, with optional bounds.
    Optimize(OptimizeArgs),
    /// The friction threshold (paper eq. 19): the beta2 >= 0 with NRMSE <= tolerance.
    Threshold(ThresholdArgs),
    /// Writes the analogues of the paper's Figures 2-5 and the knee angle as SVG.
    Figures(FiguresArgs),
    /// An OpenSim file (.trc markers, .mot/.sto storage) as CSV in SI units, as `knee` reads it.
    Convert(ConvertArgs),
    /// Force plates of a .c3d file (or the force sets of an OpenSim .mot) as CSV: force on
    /// the subject, centre of pressure and free moment per plate, in the file's lab axes.
    Grf(grf::GrfArgs),
    /// A gait trial (joint centres, ground reaction force) → torques per frame and per % of
    /// the stride, figures, and the comparison with OpenSim's inverse dynamics.
    Analyze(analyze::AnalyzeArgs),
}

/// Markers (Winter's Table A.1 or CSV) → kinematics CSV named like the FMU's inputs.
#[derive(Args)]
struct InputsArgs {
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
struct EvaluateArgs {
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
struct EventsArgs {
    /// Marker file: Winter's Table A.1 format or CSV with heel and toe columns.
    markers: PathBuf,
}

/// The paper's Table 2: NRMSE of its six (F1, F2, beta2) cases, both windows, beside the paper's.
#[derive(Args)]
struct Table2Args {
    #[command(flatten)]
    study: StudyArgs,
}

/// Steady-state knee torque tau2,ss(theta2) over the stride's shank angles (paper Fig. 2).
#[derive(Args)]
struct SteadyArgs {
    /// Horizontal force F1, N.
    #[arg(long, default_value_t = 160.0, allow_negative_numbers = true)]
    f1: f64,
    /// Vertical force F2, N.
    #[arg(long, default_value_t = 400.0, allow_negative_numbers = true)]
    f2: f64,
    /// Number of shank angles.
    #[arg(long, default_value_t = 11)]
    points: usize,
    /// Write every point as CSV to this file.
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[command(flatten)]
    study: StudyArgs,
}

/// tau2(t) and NRMSE for a list of beta2, F1 or F2 values, the other two fixed as in the
/// paper (Figs. 3, 5, 4).
#[derive(Args)]
struct SweepArgs {
    /// beta2 values (N.m.s/rad), comma-separated; one value fixes it.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    beta2: Option<Vec<f64>>,
    /// F1 values (N), comma-separated; one value fixes it.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    f1: Option<Vec<f64>>,
    /// F2 values (N), comma-separated; one value fixes it.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    f2: Option<Vec<f64>>,
    /// Write the series (time, desired, one column per value) as CSV to this file.
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[command(flatten)]
    study: StudyArgs,
}

/// The (beta2, F1, F2) that minimise the NRMSE; any of them fixed, with optional bounds.
#[derive(Args)]
struct OptimizeArgs {
    /// Fix beta2 at this value.
    #[arg(long)]
    beta2: Option<f64>,
    /// Fix F1 at this value (N).
    #[arg(long, allow_negative_numbers = true)]
    f1: Option<f64>,
    /// Fix F2 at this value (N).
    #[arg(long, allow_negative_numbers = true)]
    f2: Option<f64>,
    /// Lower bound of beta2 (default 0: friction is dissipative).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    beta2_min: f64,
    /// Upper bound of beta2.
    #[arg(long)]
    beta2_max: Option<f64>,
    /// Bounds of F1 (N).
    #[arg(long, allow_negative_numbers = true)]
    f1_min: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    f1_max: Option<f64>,
    /// Bounds of F2 (N).
    #[arg(long, allow_negative_numbers = true)]
    f2_min: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    f2_max: Option<f64>,
    #[command(flatten)]
    study: StudyArgs,
}

/// The friction threshold (paper eq. 19): the beta2 >= 0 with NRMSE <= tolerance.
#[derive(Args)]
struct ThresholdArgs {
    /// Horizontal force F1, N.
    #[arg(long, default_value_t = 200.0, allow_negative_numbers = true)]
    f1: f64,
    /// Vertical force F2, N.
    #[arg(long, default_value_t = 400.0, allow_negative_numbers = true)]
    f2: f64,
    /// Tolerance on the NRMSE, %.
    #[arg(long, default_value_t = 1.0)]
    tolerance: f64,
    #[command(flatten)]
    study: StudyArgs,
}

/// Writes the analogues of the paper's Figures 2-5 and the knee angle as SVG.
#[derive(Args)]
struct FiguresArgs {
    /// Output folder.
    #[arg(short, long, default_value = "docs/figures")]
    output: PathBuf,
    /// Marker file (default: Winter's Table A.1, bundled).
    #[arg(long)]
    markers: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum WindowArg {
    /// Heel strike to the next heel strike.
    Stride,
    /// The whole record.
    Record,
}

#[derive(Clone, Copy, ValueEnum)]
enum GrfArg {
    /// Constant over the window (the paper's assumption).
    Constant,
    /// Only between heel strike and toe-off.
    Stance,
}

/// Options of every analysis command.
#[derive(Args)]
struct StudyArgs {
    /// Marker file, Winter's format or CSV (default: Winter's Table A.1, bundled).
    #[arg(long)]
    markers: Option<PathBuf>,
    /// Samples the NRMSE is taken over.
    #[arg(long, value_enum, default_value = "stride")]
    window: WindowArg,
    /// How the ground reaction force is applied.
    #[arg(long, value_enum, default_value = "constant")]
    grf: GrfArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    params: ParamArgs,
}

impl StudyArgs {
    fn study(&self) -> Result<Study> {
        Ok(Study::load_or_winter(
            self.markers.as_deref(),
            self.params.params()?,
        )?)
    }
    fn window(&self) -> Window {
        match self.window {
            WindowArg::Stride => Window::Stride,
            WindowArg::Record => Window::Record,
        }
    }
    fn grf(&self) -> GrfMode {
        match self.grf {
            GrfArg::Constant => GrfMode::Constant,
            GrfArg::Stance => GrfMode::Stance,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Friction {
    /// β2 ω2 (the paper's absolute form).
    Paper,
    /// β2 (ω2 − ω1) (damper between thigh and shank).
    Relative,
}

/// Model parameters; each defaults to MODEL.md §5.
#[derive(Args)]
struct ParamArgs {
    /// Thigh mass m1, kg.
    #[arg(long)]
    m1: Option<f64>,
    /// Hip → thigh centre of mass r1, m.
    #[arg(long)]
    r1: Option<f64>,
    /// Thigh inertia about its centre of mass I1, kg·m².
    #[arg(long = "I1")]
    i1: Option<f64>,
    /// Thigh length L1, m.
    #[arg(long = "L1")]
    l1: Option<f64>,
    /// Shank mass m2, kg.
    #[arg(long)]
    m2: Option<f64>,
    /// Knee → shank centre of mass r2, m.
    #[arg(long)]
    r2: Option<f64>,
    /// Shank inertia about its centre of mass I2, kg·m².
    #[arg(long = "I2")]
    i2: Option<f64>,
    /// Shank length L2, m.
    #[arg(long = "L2")]
    l2: Option<f64>,
    /// Gravitational acceleration g, m/s².
    #[arg(long)]
    g: Option<f64>,
    /// Hip friction β1, N·m·s/rad.
    #[arg(long)]
    beta1: Option<f64>,
    /// Friction model for β2.
    #[arg(long, value_enum, default_value = "paper")]
    friction_model: Friction,
    /// Where F1, F2 act: the paper's foot point (L2 along the shank), or the
    /// point given per row by the cop_dx, cop_dy columns (from the knee).
    /// Default: foot-point for `evaluate`, inputs (the measured centre of
    /// pressure) for `analyze`.
    #[arg(long, value_enum)]
    grf_point: Option<GrfPointArg>,
}

#[derive(Clone, Copy, ValueEnum)]
enum GrfPointArg {
    /// L2 from the knee along the shank axis (the paper's).
    FootPoint,
    /// The cop_dx, cop_dy columns: the vector from the knee joint centre to
    /// where the force acts, e.g. the measured centre of pressure.
    Inputs,
}

impl ParamArgs {
    fn params(&self) -> Result<Params> {
        self.params_over(Params::default(), GrfPoint::FootPoint)
    }

    /// The parameters given as flags, the others from `d`.
    fn params_over(&self, d: Params, grf_point: GrfPoint) -> Result<Params> {
        let p = Params {
            m1: self.m1.unwrap_or(d.m1),
            r1: self.r1.unwrap_or(d.r1),
            i1: self.i1.unwrap_or(d.i1),
            l1: self.l1.unwrap_or(d.l1),
            m2: self.m2.unwrap_or(d.m2),
            r2: self.r2.unwrap_or(d.r2),
            i2: self.i2.unwrap_or(d.i2),
            l2: self.l2.unwrap_or(d.l2),
            g: self.g.unwrap_or(d.g),
            beta1: self.beta1.unwrap_or(d.beta1),
            friction_model: match self.friction_model {
                Friction::Paper => FrictionModel::PaperAbsolute,
                Friction::Relative => FrictionModel::RelativeKnee,
            },
            grf_point: match self.grf_point {
                None => grf_point,
                Some(GrfPointArg::FootPoint) => GrfPoint::FootPoint,
                Some(GrfPointArg::Inputs) => GrfPoint::Given,
            },
        };
        p.validate()?;
        Ok(p)
    }
}

fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

#[derive(serde::Serialize)]
struct Table2Row {
    f1: f64,
    f2: f64,
    beta2: f64,
    nrmse_stride: f64,
    nrmse_record: f64,
    paper: f64,
}

fn table2(args: &StudyArgs) -> Result<()> {
    let study = args.study()?;
    let stride = study.tracking(Window::Stride, args.grf())?;
    let record = study.tracking(Window::Record, args.grf())?;
    let mut rows = Vec::new();
    for (f1, f2, beta2, paper) in TABLE2 {
        let k = Coefficients { beta2, f1, f2 };
        rows.push(Table2Row {
            f1,
            f2,
            beta2,
            nrmse_stride: stride.nrmse(&k)?,
            nrmse_record: record.nrmse(&k)?,
            paper,
        });
    }
    if args.json {
        return print_json(&rows);
    }
    println!(
        "NRMSE of tau2 against beta2 = F1 = F2 = 0, forces {}:",
        match args.grf() {
            GrfMode::Constant => "constant (the paper's assumption)",
            GrfMode::Stance => "in stance only",
        }
    );
    println!(
        "{:>7} {:>7} {:>6} {:>12} {:>12} {:>11}",
        "F1 (N)", "F2 (N)", "beta2", "stride (%)", "record (%)", "paper (%)"
    );
    for r in &rows {
        println!(
            "{:>7} {:>7} {:>6} {:>12.4} {:>12.4} {:>11}",
            r.f1, r.f2, r.beta2, r.nrmse_stride, r.nrmse_record, r.paper
        );
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct SteadyPoint {
    theta2: f64,
    theta2_deg: f64,
    tau2_ss: f64,
}

fn steady(f1: f64, f2: f64, points: usize, output: Option<&Path>, args: &StudyArgs) -> Result<()> {
    let study = args.study()?;
    let series: Vec<SteadyPoint> = study
        .steady_state_curve(args.window(), f1, f2, points)?
        .into_iter()
        .map(|(t, tau2_ss)| SteadyPoint {
            theta2: t,
            theta2_deg: t.to_degrees(),
            tau2_ss,
        })
        .collect();
    if let Some(path) = output {
        let mut w = csv::Writer::from_writer(open_output(Some(path))?);
        w.write_record(["theta2", "tau2_ss"])?;
        for p in &series {
            w.write_record([format!("{:?}", p.theta2), format!("{:?}", p.tau2_ss)])?;
        }
        w.flush()?;
    }
    if args.json {
        return print_json(&series);
    }
    println!("steady-state knee torque, F1 = {f1} N, F2 = {f2} N (no beta2 term):");
    println!("{:>12} {:>14}", "theta2 (deg)", "tau2,ss (N.m)");
    for p in &series {
        println!("{:>12.2} {:>14.3}", p.theta2_deg, p.tau2_ss);
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct SweepRow {
    beta2: f64,
    f1: f64,
    f2: f64,
    nrmse: f64,
}

fn sweep(
    beta2: Option<Vec<f64>>,
    f1: Option<Vec<f64>>,
    f2: Option<Vec<f64>>,
    output: Option<&Path>,
    args: &StudyArgs,
) -> Result<()> {
    let lists = [("beta2", &beta2), ("F1", &f1), ("F2", &f2)];
    let swept: Vec<&str> = lists
        .iter()
        .filter(|(_, l)| l.as_ref().is_some_and(|v| v.len() > 1))
        .map(|(n, _)| *n)
        .collect();
    let given: Vec<&str> = lists
        .iter()
        .filter(|(_, l)| l.is_some())
        .map(|(n, _)| *n)
        .collect();
    let name = match (swept.as_slice(), given.as_slice()) {
        ([one], _) => *one,
        ([], [one]) => *one,
        _ => bail!(
            "give one list of values to sweep (--beta2, --f1 or --f2); the other two are fixed as in the paper or by single values"
        ),
    };
    // the paper's fixed values for each sweep (Figs. 3, 5 and 4)
    let (d_beta2, d_f1, d_f2) = match name {
        "beta2" => (0.3, 200.0, 400.0),
        "F1" => (0.3, 0.0, 400.0),
        _ => (0.3, 320.0, 0.0),
    };
    let single = |l: &Option<Vec<f64>>, d: f64| l.as_ref().map_or(d, |v| v[0]);
    let values = lists
        .iter()
        .find(|(n, _)| *n == name)
        .and_then(|(_, l)| l.as_ref())
        .cloned()
        .unwrap_or_default();
    let study = args.study()?;
    let tracking = study.tracking(args.window(), args.grf())?;
    let mut rows = Vec::new();
    let mut columns = Vec::new();
    for v in &values {
        let k = Coefficients {
            beta2: if name == "beta2" {
                *v
            } else {
                single(&beta2, d_beta2)
            },
            f1: if name == "F1" { *v } else { single(&f1, d_f1) },
            f2: if name == "F2" { *v } else { single(&f2, d_f2) },
        };
        rows.push(SweepRow {
            beta2: k.beta2,
            f1: k.f1,
            f2: k.f2,
            nrmse: tracking.nrmse(&k)?,
        });
        columns.push(tracking.model.tau2(&k));
    }
    if let Some(path) = output {
        let time = study.time(args.window())?;
        let mut w = csv::Writer::from_writer(open_output(Some(path))?);
        let header: Vec<String> = ["time".to_string(), "desired".to_string()]
            .into_iter()
            .chain(values.iter().map(|v| format!("tau2_{name}_{v}")))
            .collect();
        w.write_record(&header)?;
        for i in 0..time.len() {
            let row: Vec<String> = [time[i], tracking.desired[i]]
                .into_iter()
                .chain(columns.iter().map(|c| c[i]))
                .map(|v| format!("{v:?}"))
                .collect();
            w.write_record(&row)?;
        }
        w.flush()?;
    }
    if args.json {
        return print_json(&rows);
    }
    println!(
        "{:>8} {:>8} {:>8} {:>12}",
        "beta2", "F1 (N)", "F2 (N)", "NRMSE (%)"
    );
    for r in &rows {
        println!("{:>8} {:>8} {:>8} {:>12.4}", r.beta2, r.f1, r.f2, r.nrmse);
    }
    Ok(())
}

fn open_output(path: Option<&Path>) -> Result<Box<dyn Write>> {
    Ok(match path {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    })
}

fn evaluate(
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
enum HeldOutput {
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
struct InputFlags {
    beta2: Option<f64>,
    f1: Option<f64>,
    f2: Option<f64>,
}

/// Where `knee evaluate` takes each input from: the kinematics columns,
/// β2, F1 and F2 from their flags, else their optional columns, else their
/// defaults; cop_dx and cop_dy from their columns, needed with
/// `--grf-point inputs`.
fn input_columns(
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

/// A file's extension in lower case, which says its format: extensions are
/// matched in any case (c3d.org's samples are named `.C3D`, Windows tools
/// write `.TRC`); "" when it has none.
pub(crate) fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// A user's error is the message and exit code 1: anyhow's report would add
/// a backtrace whenever `RUST_BACKTRACE` is set, which reads as a crash.
/// (A panic, which must not happen, still prints its own.)
fn main() -> ExitCode {
    match outcome(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e}");
            let mut causes = e.chain().skip(1).peekable();
            if causes.peek().is_some() {
                eprintln!("\nCaused by:");
                for (i, cause) in causes.enumerate() {
                    eprintln!("    {i}: {cause}");
                }
            }
            ExitCode::FAILURE
        }
    }
}

fn outcome(cli: Cli) -> Result<()> {
    match run(cli) {
        // A closed pipe (`knee ... | head`) is not an error.
        Err(e)
            if e.chain().any(|c| {
                let io = c.downcast_ref::<std::io::Error>().or_else(|| {
                    match c.downcast_ref::<csv::Error>().map(csv::Error::kind) {
                        Some(csv::ErrorKind::Io(io)) => Some(io),
                        _ => None,
                    }
                });
                io.is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            Ok(())
        }
        other => other,
    }
}

/// Converts an OpenSim file to CSV: a `.trc` file as `time` and
/// `<marker>_x`, `_y`, `_z` in metres (from the file's unit; gaps empty),
/// a `.mot` or `.sto` file as its columns.
#[derive(Args)]
struct ConvertArgs {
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
    fn run(self) -> Result<()> {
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

/// One function per command: the dispatch.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Inputs(args) => args.run(),
        Command::Evaluate(args) => args.run(),
        Command::Events(args) => args.run(),
        Command::Table2(args) => table2(&args.study),
        Command::Steady(args) => steady(
            args.f1,
            args.f2,
            args.points,
            args.output.as_deref(),
            &args.study,
        ),
        Command::Sweep(args) => sweep(
            args.beta2,
            args.f1,
            args.f2,
            args.output.as_deref(),
            &args.study,
        ),
        Command::Optimize(args) => args.run(),
        Command::Threshold(args) => args.run(),
        Command::Figures(args) => args.run(),
        Command::Convert(args) => args.run(),
        Command::Analyze(args) => args.run(),
        Command::Grf(args) => args.run(),
    }
}

impl InputsArgs {
    fn run(self) -> Result<()> {
        let m = Markers::read(&self.markers)?;
        let kin = Kinematics::from_markers(&m, !self.no_filter)?;
        kin.write_csv(open_output(self.output.as_deref())?)?;
        Ok(())
    }
}

impl EvaluateArgs {
    fn run(self) -> Result<()> {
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

impl OptimizeArgs {
    fn run(self) -> Result<()> {
        let bound = |fixed: Option<f64>, lo: Option<f64>, hi: Option<f64>| match fixed {
            Some(v) => Bound::fixed(v),
            None => Bound {
                lower: lo.unwrap_or(f64::NEG_INFINITY),
                upper: hi.unwrap_or(f64::INFINITY),
            },
        };
        let bounds = [
            bound(self.beta2, Some(self.beta2_min), self.beta2_max),
            bound(self.f1, self.f1_min, self.f1_max),
            bound(self.f2, self.f2_min, self.f2_max),
        ];
        let study = &self.study;
        let s = study.study()?;
        let opt = s.tracking(study.window(), study.grf())?.optimize(bounds)?;
        let k = opt.coefficients;
        if study.json {
            print_json(&SweepRow {
                beta2: k.beta2,
                f1: k.f1,
                f2: k.f2,
                nrmse: opt.nrmse,
            })?;
        } else {
            println!(
                "optimum: beta2 = {:.6} N.m.s/rad, F1 = {:.4} N, F2 = {:.4} N",
                k.beta2, k.f1, k.f2
            );
            println!("NRMSE at the optimum: {:.6} %", opt.nrmse);
        }
        Ok(())
    }
}

impl ThresholdArgs {
    fn run(self) -> Result<()> {
        let Self {
            f1,
            f2,
            tolerance,
            study,
        } = self;
        let s = study.study()?;
        let th = s
            .tracking(study.window(), study.grf())?
            .friction_threshold(f1, f2, tolerance)?;
        if study.json {
            return print_json(
                &th.map(|t| serde_json::json!({"lower": t.lower, "upper": t.upper})),
            );
        }
        match th {
            Some(t) if t.lower == 0.0 => println!(
                "beta2,th = {:.6} N.m.s/rad: NRMSE <= {tolerance} % for 0 <= beta2 <= beta2,th (F1 = {f1} N, F2 = {f2} N)",
                t.upper
            ),
            Some(t) => println!(
                "NRMSE <= {tolerance} % only for {:.6} <= beta2 <= {:.6} (beta2 = 0 exceeds it; F1 = {f1} N, F2 = {f2} N)",
                t.lower, t.upper
            ),
            None => println!(
                "no beta2 >= 0 keeps the NRMSE <= {tolerance} % (F1 = {f1} N, F2 = {f2} N)"
            ),
        }
        Ok(())
    }
}

impl FiguresArgs {
    fn run(self) -> Result<()> {
        let s = Study::load_or_winter(self.markers.as_deref(), Params::default())?;
        for path in figures::write_all(&s, &self.output)? {
            println!("wrote {}", path.display());
        }
        Ok(())
    }
}

impl EventsArgs {
    fn run(self) -> Result<()> {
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
