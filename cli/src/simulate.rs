//! `knee simulate`: one of the FMUs' models run natively in Co-Simulation
//! (`transfemoral_knee::simulate`), the exporter's own run of an FMU.

use super::*;
use transfemoral_knee::simulate::{
    Experiment, FmuModel, Signals, StartValue, Trajectory, simulate,
};

/// The model, by the FMU's name.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ModelArg {
    #[value(name = "TransfemoralKnee")]
    TransfemoralKnee,
    #[value(name = "GaitPlayback")]
    GaitPlayback,
    #[value(name = "TransfemoralLeg")]
    TransfemoralLeg,
    #[value(name = "TransfemoralFreeLeg")]
    TransfemoralFreeLeg,
    #[value(name = "KneeController")]
    KneeController,
}

impl ModelArg {
    fn model(self) -> FmuModel {
        match self {
            ModelArg::TransfemoralKnee => FmuModel::TransfemoralKnee,
            ModelArg::GaitPlayback => FmuModel::GaitPlayback,
            ModelArg::TransfemoralLeg => FmuModel::TransfemoralLeg,
            ModelArg::TransfemoralFreeLeg => FmuModel::TransfemoralFreeLeg,
            ModelArg::KneeController => FmuModel::KneeController,
        }
    }
}

/// The model of an FMU run natively in Co-Simulation (the FMU's own code
/// through the FMI layer, no importer): its outputs at each communication
/// point as CSV. Inputs are set at a step's start, linear between the
/// input file's samples and held outside them; outputs are read at its end.
#[derive(Args)]
pub(crate) struct SimulateArgs {
    model: ModelArg,
    /// CSV with a `time` column (s, ascending) and one column per input
    /// variable, named as the FMU names it.
    #[arg(long)]
    input: Option<PathBuf>,
    /// A parameter's or input's start value, NAME=VALUE (repeatable; a
    /// choice parameter takes its integer code, a String parameter text).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    start_values: Vec<String>,
    /// Start time, s (default: the input's first time, or 0).
    #[arg(long)]
    start: Option<f64>,
    /// Stop time, s (default: the input's last time).
    #[arg(long)]
    stop: Option<f64>,
    /// Communication step, s.
    #[arg(long)]
    step: f64,
    /// The outputs to write, comma-separated (default: every output).
    #[arg(long, value_delimiter = ',')]
    outputs: Vec<String>,
    /// The model's resources folder, where it reads one (GaitPlayback: an
    /// unzipped FMU's resources/, or modelDescription/GaitPlayback/resources).
    #[arg(long)]
    resources: Option<PathBuf>,
    /// Output CSV (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

impl SimulateArgs {
    pub(crate) fn run(self) -> Result<()> {
        let inputs = match &self.input {
            Some(file) => read_signals(file)?,
            None => Signals::default(),
        };
        let start = self
            .start
            .or_else(|| inputs.time.first().copied())
            .unwrap_or(0.0);
        let Some(stop) = self.stop.or_else(|| inputs.time.last().copied()) else {
            bail!("no stop time: pass --stop (or an --input whose last time is the stop)");
        };
        let start_values = self
            .start_values
            .iter()
            .map(|text| start_value(text))
            .collect::<Result<Vec<_>>>()?;
        let trajectory = simulate(
            self.model.model(),
            self.resources.as_deref(),
            &start_values,
            &inputs,
            &self.outputs,
            Experiment {
                start,
                stop,
                step: self.step,
            },
        )?;
        write_trajectory(open_output(self.output.as_deref())?, &trajectory)
    }
}

fn start_value(text: &str) -> Result<(String, StartValue)> {
    let Some((name, value)) = text.split_once('=') else {
        bail!("--set {text:?}: pass NAME=VALUE, e.g. --set beta2=1.5");
    };
    let value = match value.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => StartValue::Number(x),
        _ => StartValue::Text(value.to_owned()),
    };
    Ok((name.trim().to_owned(), value))
}

/// The input file: a time column and named signals, every cell a finite
/// number (the file, row and column named where one is not).
fn read_signals(file: &Path) -> Result<Signals> {
    let mut reader =
        csv::Reader::from_path(file).with_context(|| format!("cannot read {}", file.display()))?;
    let header: Vec<String> = reader
        .headers()?
        .iter()
        .map(|h| h.trim().to_owned())
        .collect();
    let Some(time_column) = header.iter().position(|h| h == "time") else {
        bail!(
            "{}: no column time; the columns are {}",
            file.display(),
            header.join(", ")
        );
    };
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for (row, record) in reader.records().enumerate() {
        let record = record.with_context(|| format!("cannot read {}", file.display()))?;
        for (column, name) in header.iter().enumerate() {
            let text = record.get(column).unwrap_or("").trim();
            let value = text.parse::<f64>().ok().filter(|v| v.is_finite());
            let value = value.with_context(|| {
                format!(
                    "{}: row {}, column {name}: {text:?} is not a finite number",
                    file.display(),
                    row + 2
                )
            })?;
            columns[column].push(value);
        }
    }
    if columns[time_column].is_empty() {
        bail!("{}: no rows below the header", file.display());
    }
    let time = std::mem::take(&mut columns[time_column]);
    let columns = header
        .into_iter()
        .zip(columns)
        .enumerate()
        .filter(|&(i, _)| i != time_column)
        .map(|(_, named)| named)
        .collect();
    Ok(Signals { time, columns })
}

fn write_trajectory(out: Box<dyn Write>, trajectory: &Trajectory) -> Result<()> {
    let mut out = csv::Writer::from_writer(out);
    out.write_record(std::iter::once("time").chain(trajectory.names.iter().map(String::as_str)))?;
    for row in &trajectory.rows {
        out.write_record(row.iter().map(|v| format!("{v:?}")))?;
    }
    out.flush()?;
    Ok(())
}
