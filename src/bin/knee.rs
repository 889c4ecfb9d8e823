//! `knee`: the transfemoral knee model from the command line.

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use transfemoral_knee::gait::{GaitEvents, Kinematics, Markers};
use transfemoral_knee::model::{DEFAULT_BETA2, FrictionModel, Inputs, Params};
use transfemoral_knee::table::{KinematicsTable, write_outputs};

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
    Inputs {
        /// Winter Table A.1 file or CSV with time, hip_x, hip_y, knee_x, ... (s, m).
        markers: PathBuf,
        /// Output file (default: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Use the raw markers, without the 6 Hz zero-lag low-pass filter.
        #[arg(long)]
        no_filter: bool,
    },
    /// Kinematics CSV → one row of outputs (all torques and components) per input row.
    Evaluate {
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
    },
    /// Gait events (heel strike, toe-off) of the right foot from raw markers.
    Events { markers: PathBuf },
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
}

impl ParamArgs {
    fn params(&self) -> Result<Params> {
        let d = Params::default();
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
        };
        p.validate()?;
        Ok(p)
    }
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
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let table = KinematicsTable::parse(path, &text)?;
    let n = table.rows.len();
    // Per-row β2, F1, F2 from optional columns, overridden by flags.
    let per_row = |name: &str, flag: Option<f64>, default: f64| -> Result<Vec<f64>> {
        Ok(match flag {
            Some(v) => vec![v; n],
            None => table
                .column(path, name)?
                .unwrap_or_else(|| vec![default; n]),
        })
    };
    let beta2 = per_row("beta2", beta2, DEFAULT_BETA2)?;
    let f1 = per_row("F1", f1, 0.0)?;
    let f2 = per_row("F2", f2, 0.0)?;
    let samples = table.kinematics.inputs(0.0, 0.0, 0.0, None);
    let mut outputs = Vec::with_capacity(n);
    for (i, sample) in samples.iter().enumerate() {
        let x = Inputs {
            beta2: beta2[i],
            f1: f1[i],
            f2: f2[i],
            ..*sample
        };
        outputs.push(
            params
                .evaluate(&x)
                .with_context(|| format!("{}:{}", path.display(), table.rows[i].0))?,
        );
    }
    write_outputs(open_output(output)?, &table.kinematics.time, &outputs)?;
    Ok(())
}

fn main() -> Result<()> {
    match run(Cli::parse()) {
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

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Inputs {
            markers,
            output,
            no_filter,
        } => {
            let m = Markers::read(&markers)?;
            let kin = Kinematics::from_markers(&m, !no_filter)?;
            kin.write_csv(open_output(output.as_deref())?)?;
        }
        Command::Evaluate {
            kinematics,
            output,
            beta2,
            f1,
            f2,
            params,
        } => evaluate(
            &kinematics,
            output.as_deref(),
            beta2,
            f1,
            f2,
            &params.params()?,
        )?,
        Command::Events { markers } => {
            let m = Markers::read(&markers)?;
            let events = GaitEvents::detect(&m)?;
            if events.events.is_empty() {
                bail!("no gait events found in {}", markers.display());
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
            if let (Some(stride), Some(&to)) = (events.first_stride(), events.toe_offs().first()) {
                let stance = (to - stride.start()) as f64 / (stride.end() - stride.start()) as f64;
                println!("stance: {:.1} % of the stride", 100.0 * stance);
            }
        }
    }
    Ok(())
}
