//! `knee`: the transfemoral knee model from the command line.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]

mod analyze;
mod args;
mod data;
mod figures;
mod grf;
mod paper;
mod plant;
mod simulate;
mod swing;
mod wording;

use args::{ParamArgs, StudyArgs};
use data::{ConvertArgs, EvaluateArgs, EventsArgs, InputsArgs};
use paper::{FiguresArgs, OptimizeArgs, SteadyArgs, SweepArgs, Table2Args, ThresholdArgs};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use transfemoral_knee::analysis::{Bound, Coefficients};
use transfemoral_knee::gait::{self, GaitEvents, Kinematics, Markers};
use transfemoral_knee::lab::extension;
use transfemoral_knee::model::{
    DEFAULT_BETA2, FrictionModel, GrfPoint, Inputs, Params, input_index,
};
use transfemoral_knee::opensim;
use transfemoral_knee::study::{GrfMode, Study, StudyError, TABLE2, Window};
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
    /// States and drives (CSV) → the leg's angular accelerations: the forward dynamics of the
    /// same equations, the thigh prescribed or both segments free.
    Plant(plant::PlantArgs),
    /// The passive knee's swing (the plant, thigh as recorded) from toe-off to heel strike for
    /// a list of beta2 (and spring) values beside the record, and the inverse torque's round trip.
    Swing(swing::SwingArgs),
    /// One of the FMUs' models run natively in Co-Simulation (its own code, no importer):
    /// inputs from a CSV, start values by name, the outputs per communication point as CSV.
    Simulate(simulate::SimulateArgs),
}

pub(crate) fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

pub(crate) fn open_output(path: Option<&Path>) -> Result<Box<dyn Write>> {
    Ok(match path {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    })
}

/// A user's error is the message and exit code 1: anyhow's report would add
/// a backtrace whenever `RUST_BACKTRACE` is set, which reads as a crash.
/// (A panic, which must not happen, still prints its own.)
fn main() -> ExitCode {
    match outcome(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The library's words for a window are its own; the flag is ours.
            let no_stride = e
                .chain()
                .any(|c| matches!(c.downcast_ref(), Some(StudyError::NoStride)));
            if no_stride {
                eprintln!(
                    "Error: the record has no full stride (two heel strikes): pass --window record"
                );
                return ExitCode::FAILURE;
            }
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

/// One function per command: the dispatch.
fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Inputs(args) => args.run(),
        Command::Evaluate(args) => args.run(),
        Command::Events(args) => args.run(),
        Command::Table2(args) => args.run(),
        Command::Steady(args) => args.run(),
        Command::Sweep(args) => args.run(),
        Command::Optimize(args) => args.run(),
        Command::Threshold(args) => args.run(),
        Command::Figures(args) => args.run(),
        Command::Convert(args) => args.run(),
        Command::Analyze(args) => args.run(),
        Command::Grf(args) => args.run(),
        Command::Plant(args) => args.run(),
        Command::Swing(args) => args.run(),
        Command::Simulate(args) => args.run(),
    }
}
