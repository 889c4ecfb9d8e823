//! The flags shared by commands: the study (record, window, force mode)
//! and the model parameters, each a domain object once parsed.

use super::*;
use transfemoral_knee::lab::ParamOverrides;

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum WindowArg {
    /// Heel strike to the next heel strike.
    Stride,
    /// The whole record.
    Record,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum GrfArg {
    /// Constant over the window (the paper's assumption).
    Constant,
    /// Only between heel strike and toe-off.
    Stance,
}

/// Options of every analysis command.
#[derive(Args)]
pub(crate) struct StudyArgs {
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
    pub(crate) json: bool,
    #[command(flatten)]
    params: ParamArgs,
}

impl StudyArgs {
    pub(crate) fn study(&self) -> Result<Study> {
        Ok(Study::load_or_winter(
            self.markers.as_deref(),
            self.params.params()?,
        )?)
    }
    pub(crate) fn window(&self) -> Window {
        match self.window {
            WindowArg::Stride => Window::Stride,
            WindowArg::Record => Window::Record,
        }
    }
    pub(crate) fn grf(&self) -> GrfMode {
        match self.grf {
            GrfArg::Constant => GrfMode::Constant,
            GrfArg::Stance => GrfMode::Stance,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Friction {
    /// β2 ω2 (the paper's absolute form).
    Paper,
    /// β2 (ω2 − ω1) (damper between thigh and shank).
    Relative,
}

/// Model parameters; each defaults to docs/model.md §5.
#[derive(Args)]
pub(crate) struct ParamArgs {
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
    /// Friction model for β2 (default: paper; `relative`: a damper between thigh and shank).
    #[arg(long, value_enum)]
    friction_model: Option<Friction>,
    /// Where F1, F2 act: the paper's foot point (L2 along the shank), or the
    /// point given per row by the cop_dx, cop_dy columns (from the knee).
    /// Default: foot-point for `evaluate`, inputs (the measured centre of
    /// pressure) for `analyze`.
    #[arg(long, value_enum)]
    grf_point: Option<GrfPointArg>,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum GrfPointArg {
    /// L2 from the knee along the shank axis (the paper's).
    FootPoint,
    /// The cop_dx, cop_dy columns: the vector from the knee joint centre to
    /// where the force acts, e.g. the measured centre of pressure.
    Inputs,
}

impl ParamArgs {
    /// The parameters the flags give.
    pub(crate) fn overrides(&self) -> ParamOverrides {
        ParamOverrides {
            m1: self.m1,
            r1: self.r1,
            i1: self.i1,
            l1: self.l1,
            m2: self.m2,
            r2: self.r2,
            i2: self.i2,
            l2: self.l2,
            g: self.g,
            beta1: self.beta1,
            friction_model: self.friction_model.map(|f| match f {
                Friction::Paper => FrictionModel::PaperAbsolute,
                Friction::Relative => FrictionModel::RelativeKnee,
            }),
            grf_point: self.grf_point.map(|g| match g {
                GrfPointArg::FootPoint => GrfPoint::FootPoint,
                GrfPointArg::Inputs => GrfPoint::Given,
            }),
        }
    }

    pub(crate) fn params(&self) -> Result<Params> {
        self.params_over(Params::default(), GrfPoint::FootPoint)
    }

    /// The parameters given as flags, the others from `d`.
    pub(crate) fn params_over(&self, d: Params, grf_point: GrfPoint) -> Result<Params> {
        Ok(self.overrides().over(d, grf_point)?)
    }
}
