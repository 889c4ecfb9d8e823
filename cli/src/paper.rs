//! The paper's analysis from the command line: Table 2, the steady-state
//! torque, sweeps, the optimal (β2, F1, F2), the friction threshold and the
//! figures.

use super::*;

/// The paper's Table 2: NRMSE of its six (F1, F2, beta2) cases, both windows, beside the paper's.
#[derive(Args)]
pub(crate) struct Table2Args {
    #[command(flatten)]
    study: StudyArgs,
}

/// Steady-state knee torque tau2,ss(theta2) over the stride's shank angles (paper Fig. 2).
#[derive(Args)]
pub(crate) struct SteadyArgs {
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
pub(crate) struct SweepArgs {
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
pub(crate) struct OptimizeArgs {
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
pub(crate) struct ThresholdArgs {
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
pub(crate) struct FiguresArgs {
    /// Output folder.
    #[arg(short, long, default_value = "docs/figures")]
    output: PathBuf,
    /// Marker file (default: Winter's Table A.1, bundled).
    #[arg(long)]
    markers: Option<PathBuf>,
}

#[derive(serde::Serialize)]
pub(crate) struct Table2Row {
    f1: f64,
    f2: f64,
    beta2: f64,
    nrmse_stride: f64,
    nrmse_record: f64,
    paper: f64,
}

pub(crate) fn table2(args: &StudyArgs) -> Result<()> {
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
pub(crate) struct SteadyPoint {
    theta2: f64,
    theta2_deg: f64,
    tau2_ss: f64,
}

pub(crate) fn steady(
    f1: f64,
    f2: f64,
    points: usize,
    output: Option<&Path>,
    args: &StudyArgs,
) -> Result<()> {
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
pub(crate) struct SweepRow {
    beta2: f64,
    f1: f64,
    f2: f64,
    nrmse: f64,
}

pub(crate) fn sweep(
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

impl OptimizeArgs {
    pub(crate) fn run(self) -> Result<()> {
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
    pub(crate) fn run(self) -> Result<()> {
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
    pub(crate) fn run(self) -> Result<()> {
        let s = Study::load_or_winter(self.markers.as_deref(), Params::default())?;
        for path in figures::write_all(&s, &self.output)? {
            println!("wrote {}", path.display());
        }
        Ok(())
    }
}

impl Table2Args {
    pub(crate) fn run(self) -> Result<()> {
        table2(&self.study)
    }
}

impl SteadyArgs {
    pub(crate) fn run(self) -> Result<()> {
        steady(
            self.f1,
            self.f2,
            self.points,
            self.output.as_deref(),
            &self.study,
        )
    }
}

impl SweepArgs {
    pub(crate) fn run(self) -> Result<()> {
        sweep(
            self.beta2,
            self.f1,
            self.f2,
            self.output.as_deref(),
            &self.study,
        )
    }
}
