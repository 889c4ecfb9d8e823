//! `knee swing`: the passive swing study (`transfemoral_knee::swing`) on
//! Winter's record, a marker file or a `knee analyze` output.

use super::*;
use transfemoral_knee::model::KneeJoint;
use transfemoral_knee::swing::{
    STUDY_BETA2, Swing, SwingFigures, SwingRecord, SwingStudy, describe,
};

/// The passive knee's swing from toe-off to heel strike for a list of
/// dampers (and springs), beside the recorded knee angle.
#[derive(Args)]
pub(crate) struct SwingArgs {
    /// Marker file, Winter's format or CSV (default: Winter's Table A.1, bundled).
    #[arg(long, conflicts_with = "analyzed")]
    markers: Option<PathBuf>,
    /// A `knee analyze` output folder: its inputs.csv, and from its
    /// summary.json the first stride's toe-off and next heel strike and the
    /// segment values (the segment flags override them).
    #[arg(long)]
    analyzed: Option<PathBuf>,
    /// The knee dampers beta2 to swing with, N·m·s/rad, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = STUDY_BETA2,
        allow_negative_numbers = true
    )]
    beta2: Vec<f64>,
    /// Knee spring stiffnesses, N·m/rad, comma-separated: each with every beta2.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0",
        allow_negative_numbers = true
    )]
    stiffness: Vec<f64>,
    /// The springs' rest flexion, rad (their torque extends the knee flexed past it).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    rest_flexion: f64,
    /// The damper of the round trip (the record's inverse torque fed to the plant).
    #[arg(long, default_value_t = DEFAULT_BETA2)]
    round_trip_beta2: f64,
    /// The table as CSV (default: a text table on standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Every swing's knee angle on the output grid as CSV (time after
    /// toe-off, one column per knee, rad).
    #[arg(long)]
    trajectories: Option<PathBuf>,
    /// The knee angles as an SVG figure beside the record.
    #[arg(long)]
    figure: Option<PathBuf>,
    #[command(flatten)]
    params: ParamArgs,
}

/// A `knee analyze` summary.json, the fields the study reads.
#[derive(serde::Deserialize)]
struct AnalyzedSummary {
    parameters: AnalyzedParameters,
    strides: Vec<AnalyzedStride>,
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct AnalyzedParameters {
    m1: f64,
    r1: f64,
    I1: f64,
    L1: f64,
    m2: f64,
    r2: f64,
    I2: f64,
    L2: f64,
    g: f64,
    beta1: f64,
}

#[derive(serde::Deserialize)]
struct AnalyzedStride {
    toe_off: f64,
    next_heel_strike: f64,
}

/// The swing study's damper acts between thigh and shank, β2 (ω2 − ω1),
/// as a prosthetic knee's does (the paper's β2 ω2 would damp the shank's
/// swing in the room); `--friction-model paper` chooses the paper's.
fn knee_damper(params: Params) -> Params {
    Params {
        friction_model: FrictionModel::RelativeKnee,
        ..params
    }
}

impl SwingArgs {
    fn record(&self) -> Result<(SwingRecord, Params)> {
        let Some(dir) = &self.analyzed else {
            let params = self
                .params
                .params_over(knee_damper(Params::default()), GrfPoint::FootPoint)?;
            let study = Study::load_or_winter(self.markers.as_deref(), params)?;
            let name = self
                .markers
                .as_ref()
                .map_or("Winter's Table A.1".into(), |p| p.display().to_string());
            let record = SwingRecord::from_events(study.kinematics, &study.events, &name)?;
            return Ok((record, study.params));
        };
        let summary_path = dir.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).with_context(|| {
            format!(
                "cannot read {} (pass the folder `knee analyze -o` wrote)",
                summary_path.display()
            )
        })?;
        let summary: AnalyzedSummary = serde_json::from_str(&text).with_context(|| {
            format!("{} is not a `knee analyze` summary", summary_path.display())
        })?;
        let Some(stride) = summary.strides.first() else {
            bail!(
                "{} lists no stride: the swing needs a toe-off and the next heel strike",
                summary_path.display()
            );
        };
        let p = &summary.parameters;
        let from_summary = Params {
            m1: p.m1,
            r1: p.r1,
            i1: p.I1,
            l1: p.L1,
            m2: p.m2,
            r2: p.r2,
            i2: p.I2,
            l2: p.L2,
            g: p.g,
            beta1: p.beta1,
            ..Params::default()
        };
        let params = self
            .params
            .params_over(knee_damper(from_summary), GrfPoint::FootPoint)?;
        let inputs_path = dir.join("inputs.csv");
        let inputs_text = std::fs::read_to_string(&inputs_path)
            .with_context(|| format!("cannot read {}", inputs_path.display()))?;
        let table = text::read_numeric_table(&inputs_path, &inputs_text)?;
        let kinematics = Kinematics::from_table(&inputs_path, &table)?;
        let record = SwingRecord::from_times(
            kinematics,
            stride.toe_off,
            stride.next_heel_strike,
            &inputs_path.display().to_string(),
        )?;
        Ok((record, params))
    }

    fn knees(&self) -> Vec<KneeJoint> {
        let mut knees = Vec::new();
        for &stiffness in &self.stiffness {
            for &beta2 in &self.beta2 {
                knees.push(KneeJoint {
                    beta2,
                    stiffness,
                    rest_flexion: self.rest_flexion,
                    ..KneeJoint::default()
                });
            }
        }
        knees
    }

    pub(crate) fn run(self) -> Result<()> {
        let (record, params) = self.record()?;
        let study = SwingStudy::run(&params, &record, &self.knees(), self.round_trip_beta2)?;
        match &self.output {
            Some(path) => write_table(path, &study)?,
            None => print_table(&record, &study),
        }
        if let Some(path) = &self.trajectories {
            write_trajectories(path, &study)?;
        }
        if let Some(path) = &self.figure {
            figures::swing_chart(path, &record, &study)?;
        }
        Ok(())
    }
}

/// The columns of the table, angles in degrees.
const COLUMNS: [&str; 9] = [
    "knee",
    "beta2",
    "stiffness",
    "peak_flexion_deg",
    "peak_time_s",
    "flexion_at_heel_strike_deg",
    "full_extension_time_s",
    "rmse_deg",
    "max_error_deg",
];

/// How a table writes its numbers: rounded for reading, or in full (the
/// shortest text that reads back to the same value) for a CSV.
#[derive(Clone, Copy)]
enum Digits {
    Rounded,
    Full,
}

/// A row: the knee's name, β2, stiffness, its figures and errors.
fn row(
    name: &str,
    knee: Option<&KneeJoint>,
    f: &SwingFigures,
    errors: Option<(f64, f64)>,
    digits: Digits,
) -> Vec<String> {
    let fmt = |v: f64, places: usize| match digits {
        Digits::Rounded => format!("{v:.places$}"),
        Digits::Full => format!("{v:?}"),
    };
    let opt = |v: Option<f64>, places| v.map_or(String::new(), |v| fmt(v, places));
    vec![
        name.to_string(),
        opt(knee.map(|k| k.beta2), 2),
        opt(knee.map(|k| k.stiffness), 1),
        fmt(f.peak_flexion.to_degrees(), 3),
        fmt(f.peak_time, 4),
        fmt(f.flexion_at_heel_strike.to_degrees(), 3),
        opt(f.full_extension_time, 4),
        opt(errors.map(|e| e.0.to_degrees()), 3),
        opt(errors.map(|e| e.1.to_degrees()), 3),
    ]
}

fn rows(study: &SwingStudy, digits: Digits) -> Vec<Vec<String>> {
    let swing_row = |name: &str, s: &Swing| {
        row(
            name,
            Some(&s.knee),
            &s.figures,
            Some((s.rmse, s.max_error)),
            digits,
        )
    };
    std::iter::once(row("recorded", None, &study.recorded, None, digits))
        .chain(study.swings.iter().map(|s| swing_row("passive", s)))
        .chain(std::iter::once(swing_row("round trip", &study.round_trip)))
        .collect()
}

fn write_table(path: &Path, study: &SwingStudy) -> Result<()> {
    let mut w = csv::Writer::from_writer(open_output(Some(path))?);
    w.write_record(COLUMNS)?;
    for r in rows(study, Digits::Full) {
        w.write_record(r)?;
    }
    w.flush()?;
    Ok(())
}

fn print_table(record: &SwingRecord, study: &SwingStudy) {
    let t = &record.kinematics.time;
    println!(
        "swing of {}: toe-off at t = {} s, heel strike at t = {} s ({} samples); times after toe-off",
        record.source_name,
        t[record.toe_off],
        t[record.heel_strike],
        record.heel_strike - record.toe_off + 1
    );
    let widths = [10, 7, 9, 10, 9, 13, 14, 8, 9];
    let heads = [
        "",
        "beta2",
        "stiffness",
        "peak °",
        "at s",
        "at HS °",
        "extended at s",
        "RMSE °",
        "max err °",
    ];
    let line = |cells: &[String]| {
        cells
            .iter()
            .zip(widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!("{}", line(&heads.map(String::from)));
    for r in rows(study, Digits::Rounded) {
        println!("{}", line(&r));
    }
    if let Some(best) = study.best() {
        println!(
            "closest to the record: {} (RMSE {:.3}°)",
            describe(&best.knee),
            best.rmse.to_degrees()
        );
    }
    println!(
        "round trip (the record's inverse torque with beta2 = {}, no extension stop): max error {:.4}°",
        study.round_trip.knee.beta2,
        study.round_trip.max_error.to_degrees()
    );
}

fn write_trajectories(path: &Path, study: &SwingStudy) -> Result<()> {
    let mut w = csv::Writer::from_writer(open_output(Some(path))?);
    let swings: Vec<&Swing> = study.swings.iter().chain([&study.round_trip]).collect();
    let names = study.swings.iter().map(|s| describe(&s.knee));
    w.write_record(
        std::iter::once("time_after_toe_off".to_string())
            .chain(names)
            .chain(["round trip".to_string()]),
    )?;
    for (i, &(t, _)) in study.round_trip.trajectory.iter().enumerate() {
        w.write_record(
            std::iter::once(t)
                .chain(swings.iter().map(|s| s.trajectory[i].1))
                .map(|v| format!("{v:?}")),
        )?;
    }
    w.flush()?;
    Ok(())
}
