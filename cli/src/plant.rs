//! `knee plant`: the leg's forward dynamics row by row, the accelerations
//! the plant gives a state and what drives it (`model::forward`).

use super::*;
use transfemoral_knee::model::{Drive, KneeJoint, LegState};

/// The configuration of the plant.
#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ThighArg {
    /// The thigh's motion given (theta1, omega1, alpha1 columns): the shank free.
    Prescribed,
    /// Both segments free under the hip torque (hip_torque column).
    Free,
}

/// States and drives (CSV) → the plant's angular accelerations, one row
/// each: alpha1, alpha2 (rad/s²), the knee free (no stop engaged).
#[derive(Args)]
pub(crate) struct PlantArgs {
    /// CSV with theta1, theta2, omega1, omega2 (rad, rad/s) and, where
    /// present, alpha1 (prescribed), hip_ax, hip_ay, F1, F2, cop_dx,
    /// cop_dy, knee_torque, hip_torque (absent: 0).
    input: PathBuf,
    /// Output CSV (default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "prescribed")]
    thigh: ThighArg,
    /// Knee damper β2, N·m·s/rad.
    #[arg(long, default_value_t = DEFAULT_BETA2)]
    beta2: f64,
    /// Knee spring stiffness, N·m/rad, about --rest-flexion (rad).
    #[arg(long, default_value_t = 0.0)]
    stiffness: f64,
    #[arg(long, default_value_t = 0.0)]
    rest_flexion: f64,
    #[command(flatten)]
    params: ParamArgs,
}

const REQUIRED: [&str; 4] = ["theta1", "theta2", "omega1", "omega2"];
const OPTIONAL: [&str; 10] = [
    "alpha1",
    "hip_ax",
    "hip_ay",
    "F1",
    "F2",
    "cop_dx",
    "cop_dy",
    "knee_torque",
    "hip_torque",
    "time",
];

impl PlantArgs {
    pub(crate) fn run(self) -> Result<()> {
        let params = self.params.params()?;
        let knee = KneeJoint {
            beta2: self.beta2,
            stiffness: self.stiffness,
            rest_flexion: self.rest_flexion,
            ..KneeJoint::default()
        };
        let file = &self.input;
        let mut reader = csv::Reader::from_path(file)
            .with_context(|| format!("cannot read {}", file.display()))?;
        let header: Vec<String> = reader.headers()?.iter().map(str::to_owned).collect();
        let index = |name: &str| header.iter().position(|h| h == name);
        let mut required = [0; 4];
        for (slot, name) in required.iter_mut().zip(REQUIRED) {
            *slot = index(name).with_context(|| {
                format!(
                    "{}: no column {name}; the columns are {}",
                    file.display(),
                    header.join(", ")
                )
            })?;
        }
        let optional = OPTIONAL.map(index);
        let mut out = csv::Writer::from_writer(open_output(self.output.as_deref())?);
        out.write_record(["alpha1", "alpha2"])?;
        for (row, record) in reader.records().enumerate() {
            let record = record?;
            let value = |column: usize, name: &str| -> Result<f64> {
                let text = record.get(column).unwrap_or("");
                text.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .with_context(|| {
                        format!(
                            "{}: row {}, column {name}: {text:?} is not a finite number",
                            file.display(),
                            row + 2
                        )
                    })
            };
            let [t1, t2, w1, w2] = [0, 1, 2, 3].map(|k| value(required[k], REQUIRED[k]));
            let s = LegState {
                theta1: t1?,
                theta2: t2?,
                omega1: w1?,
                omega2: w2?,
            };
            let mut given = [0.0; OPTIONAL.len()];
            for (k, column) in optional.iter().enumerate() {
                if let Some(c) = column {
                    given[k] = value(*c, OPTIONAL[k])?;
                }
            }
            let [
                alpha1,
                hip_ax,
                hip_ay,
                f1,
                f2,
                cop_dx,
                cop_dy,
                knee_torque,
                hip_torque,
                _,
            ] = given;
            let drive = Drive {
                knee_torque,
                hip_torque,
                hip_ax,
                hip_ay,
                f1,
                f2,
                cop_dx,
                cop_dy,
            };
            let [a1, a2] = match self.thigh {
                ThighArg::Prescribed => {
                    [alpha1, params.shank_acceleration(&knee, &s, alpha1, &drive)]
                }
                ThighArg::Free => params.leg_accelerations(&knee, &s, &drive),
            };
            out.write_record([format!("{a1:?}"), format!("{a2:?}")])?;
        }
        out.flush()?;
        Ok(())
    }
}
