//! The knee model of Kameni Nteutse & Geletu (2024): inverse dynamics of a
//! planar thigh–shank chain driven at the hip, with Rayleigh friction and a
//! ground reaction force at the foot point.
//!
//! This module holds every equation of the project and nothing else: no FFI,
//! no I/O, no `unsafe`. Symbols follow the paper (see `docs/model.md`):
//! θ are absolute segment angles from the downward vertical, positive when
//! the distal end is ahead (+x) of the proximal end; x forward, y up.
//!
//! The matrix form is the paper's eq. 17:
//! τ = M(θ)α + C(θ, ω) + G(θ) + B(θ)[ẍh, ÿh]ᵀ + fm.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![forbid(unsafe_code)]

use nalgebra::{Matrix2, Vector2};
use thiserror::Error;

/// Errors of the model: each names the offending quantity and its value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A parameter is outside its admissible range.
    #[error("invalid parameter {name} = {value:?}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A centre-of-mass distance is not on its segment.
    #[error(
        "invalid parameter {name} = {value:?}: must lie on the segment, 0 <= {name} <= {length_name} = {length:?}"
    )]
    OffSegment {
        name: &'static str,
        value: f64,
        length_name: &'static str,
        length: f64,
    },
    /// An input is NaN or infinite.
    #[error("invalid input {name} = {value:?}: must be finite")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// The inputs are finite but a result overflowed.
    #[error("output {name} is not finite ({value:?}) for the given inputs")]
    NonFiniteOutput { name: &'static str, value: f64 },
}

/// How the knee friction coefficient β2 enters the dissipation function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionModel {
    /// The paper's form D = ½β1θ̇1² + ½β2θ̇2²: friction on absolute velocities.
    #[default]
    PaperAbsolute,
    /// D = ½β1θ̇1² + ½β2(θ̇2 − θ̇1)²: a damper between thigh and shank acting
    /// on the relative knee velocity.
    RelativeKnee,
}

/// Where the ground reaction force acts on the shank-and-foot segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GrfPoint {
    /// The paper's foot point, L2 from the knee along the shank axis:
    /// d = L2 (sin θ2, −cos θ2).
    #[default]
    FootPoint,
    /// The point given per sample by the inputs `cop_dx`, `cop_dy`: the
    /// vector d from the knee joint centre to where the force acts (lab
    /// axes), e.g. the measured centre of pressure.
    Given,
}

/// Segment and environment parameters (paper Table 1; thigh from Winter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// m1: thigh mass, kg.
    pub m1: f64,
    /// r1: distance hip → thigh centre of mass, m.
    pub r1: f64,
    /// I1: thigh moment of inertia about its centre of mass, kg·m².
    pub i1: f64,
    /// L1: thigh length (hip → knee), m.
    pub l1: f64,
    /// m2: shank + foot (prosthesis) mass, kg.
    pub m2: f64,
    /// r2: distance knee → shank centre of mass, m.
    pub r2: f64,
    /// I2: shank moment of inertia about its centre of mass, kg·m².
    pub i2: f64,
    /// L2: shank length (knee → foot point), m.
    pub l2: f64,
    /// g: gravitational acceleration, m/s².
    pub g: f64,
    /// β1: hip friction coefficient, N·m·s/rad.
    pub beta1: f64,
    /// Which dissipation function β2 belongs to.
    pub friction_model: FrictionModel,
    /// Where the ground reaction force acts.
    pub grf_point: GrfPoint,
}

impl Default for Params {
    fn default() -> Self {
        Self::DEFAULT
    }
}

const DEFAULT_L1: f64 = 0.314;
const DEFAULT_M1: f64 = 0.100 * 80.0;

/// The default value of the knee friction coefficient β2 (paper's base case).
pub const DEFAULT_BETA2: f64 = 0.3;

impl Params {
    /// A subject's segments from body mass and measured segment lengths,
    /// with Winter's anthropometric fractions (Biomechanics and Motor Control
    /// of Human Movement, Table 4.1): thigh 0.100 of the mass, centre of mass
    /// at 0.433 L1 from the hip, radius of gyration 0.323 L1; "leg and foot"
    /// (the shank with the foot, the locked ankle) 0.061 of the mass, centre
    /// of mass at 0.606 L2 from the knee, radius of gyration 0.416 L2. The
    /// other fields are the defaults.
    pub fn from_body_mass(mass: f64, l1: f64, l2: f64) -> Params {
        let (m1, m2) = (0.100 * mass, 0.061 * mass);
        Params {
            m1,
            r1: 0.433 * l1,
            i1: m1 * (0.323 * l1) * (0.323 * l1),
            l1,
            m2,
            r2: 0.606 * l2,
            i2: m2 * (0.416 * l2) * (0.416 * l2),
            l2,
            ..Params::DEFAULT
        }
    }

    /// docs/model.md §5: the paper's Table 1, and Winter's anthropometry for the
    /// thigh (mass fraction 0.100 of 80 kg, COM at 0.433 L1, radius of
    /// gyration 0.323 L1).
    pub const DEFAULT: Params = Params {
        m1: DEFAULT_M1,
        r1: 0.433 * DEFAULT_L1,
        i1: DEFAULT_M1 * (0.323 * DEFAULT_L1) * (0.323 * DEFAULT_L1),
        l1: DEFAULT_L1,
        m2: 3.46,
        r2: 0.2576,
        i2: 0.108,
        l2: 0.425,
        g: 9.81,
        beta1: 0.0,
        friction_model: FrictionModel::PaperAbsolute,
        grf_point: GrfPoint::FootPoint,
    };

    /// Checks every parameter: finite; masses, lengths and inertias > 0;
    /// 0 ≤ r ≤ L; friction ≥ 0; g ≥ 0.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = [
            ("m1", self.m1),
            ("I1", self.i1),
            ("L1", self.l1),
            ("m2", self.m2),
            ("I2", self.i2),
            ("L2", self.l2),
        ];
        let others = [
            ("r1", self.r1),
            ("r2", self.r2),
            ("g", self.g),
            ("beta1", self.beta1),
        ];
        for &(name, value) in positive.iter().chain(&others) {
            if !value.is_finite() {
                return Err(invalid(name, value, "must be finite"));
            }
        }
        for &(name, value) in &positive {
            if value <= 0.0 {
                return Err(invalid(name, value, "must be > 0"));
            }
        }
        for (name, r, length_name, l) in [
            ("r1", self.r1, "L1", self.l1),
            ("r2", self.r2, "L2", self.l2),
        ] {
            if !(0.0..=l).contains(&r) {
                return Err(ModelError::OffSegment {
                    name,
                    value: r,
                    length_name,
                    length: l,
                });
            }
        }
        if self.g < 0.0 {
            return Err(invalid("g", self.g, "must be >= 0"));
        }
        if self.beta1 < 0.0 {
            return Err(invalid("beta1", self.beta1, "friction must be >= 0"));
        }
        Ok(())
    }

    /// M(θ), the symmetric positive definite mass matrix.
    pub fn mass_matrix(&self, theta1: f64, theta2: f64) -> Matrix2<f64> {
        let k = self.m2 * self.l1 * self.r2 * (theta1 - theta2).cos();
        Matrix2::new(
            self.i1 + self.m1 * self.r1 * self.r1 + self.m2 * self.l1 * self.l1,
            k,
            k,
            self.i2 + self.m2 * self.r2 * self.r2,
        )
    }

    /// C(θ, ω), the centripetal terms.
    pub fn centripetal(&self, theta1: f64, theta2: f64, omega1: f64, omega2: f64) -> Vector2<f64> {
        let k = self.m2 * self.l1 * self.r2 * (theta1 - theta2).sin();
        Vector2::new(k * omega2 * omega2, -k * omega1 * omega1)
    }

    /// G(θ), the gravity terms.
    pub fn gravity(&self, theta1: f64, theta2: f64) -> Vector2<f64> {
        Vector2::new(
            self.first_moment1() * self.g * theta1.sin(),
            self.m2 * self.r2 * self.g * theta2.sin(),
        )
    }

    /// B(θ), the map from hip accelerations [ẍh, ÿh] to generalized torques.
    pub fn hip_matrix(&self, theta1: f64, theta2: f64) -> Matrix2<f64> {
        let s1 = self.first_moment1();
        let s2 = self.m2 * self.r2;
        Matrix2::new(
            s1 * theta1.cos(),
            s1 * theta1.sin(),
            s2 * theta2.cos(),
            s2 * theta2.sin(),
        )
    }

    /// The friction part of fm: ∂D/∂θ̇.
    pub fn friction(&self, omega1: f64, omega2: f64, beta2: f64) -> Vector2<f64> {
        match self.friction_model {
            FrictionModel::PaperAbsolute => Vector2::new(self.beta1 * omega1, beta2 * omega2),
            FrictionModel::RelativeKnee => {
                let knee = beta2 * (omega2 - omega1);
                Vector2::new(self.beta1 * omega1 - knee, knee)
            }
        }
    }

    /// The ground reaction part of fm: −Q, the generalized force of the
    /// ground reaction force on the shank and foot (the foot locked to the
    /// shank). Through θ1 the force acts at the knee's lever, so
    /// Q1 = L1 (F1 cos θ1 + F2 sin θ1) wherever it acts on segment 2; through
    /// θ2 a point d from the knee that turns with the shank moves by
    /// (−d_y, d_x) dθ2, so Q2 = d_x F2 − d_y F1. The paper's foot point
    /// d = L2 (sin θ2, −cos θ2) gives Q2 = L2 (F1 cos θ2 + F2 sin θ2).
    pub fn ground_reaction(&self, x: &Inputs) -> Vector2<f64> {
        // −Jeᵀ F: the paper's form, kept bit for bit at the foot point.
        let at_foot =
            -self.foot_jacobian(x.theta1, x.theta2).transpose() * Vector2::new(x.f1, x.f2);
        match self.grf_point {
            GrfPoint::FootPoint => at_foot,
            GrfPoint::Given => Vector2::new(at_foot[0], -(x.cop_dx * x.f2 - x.cop_dy * x.f1)),
        }
    }

    /// Je = ∂(xe, ye)/∂(θ1, θ2).
    pub(crate) fn foot_jacobian(&self, theta1: f64, theta2: f64) -> Matrix2<f64> {
        Matrix2::new(
            self.l1 * theta1.cos(),
            self.l2 * theta2.cos(),
            self.l1 * theta1.sin(),
            self.l2 * theta2.sin(),
        )
    }

    /// The force the thigh exerts on the shank at the knee, [forward, up],
    /// N: the shank's Newton equation, m2 a2 = F_knee + F_ground − m2 g ŷ,
    /// with a2 its centre of mass's acceleration (docs/model.md §1's x2, y2
    /// differentiated twice).
    pub fn knee_reaction(&self, x: &Inputs) -> [f64; 2] {
        let (s1, c1) = x.theta1.sin_cos();
        let (s2, c2) = x.theta2.sin_cos();
        let ax = x.hip_ax
            + self.l1 * (x.alpha1 * c1 - x.omega1 * x.omega1 * s1)
            + self.r2 * (x.alpha2 * c2 - x.omega2 * x.omega2 * s2);
        let ay = x.hip_ay
            + self.l1 * (x.alpha1 * s1 + x.omega1 * x.omega1 * c1)
            + self.r2 * (x.alpha2 * s2 + x.omega2 * x.omega2 * c2);
        [self.m2 * ax - x.f1, self.m2 * ay - x.f2 + self.m2 * self.g]
    }

    /// m1 r1 + m2 L1: first moment of mass of the chain about the hip, through θ1.
    fn first_moment1(&self) -> f64 {
        self.m1 * self.r1 + self.m2 * self.l1
    }

    /// Evaluates the model at one sample. Non-finite inputs, and non-finite
    /// results of finite inputs, are errors naming the quantity.
    pub fn evaluate(&self, x: &Inputs) -> Result<Outputs, ModelError> {
        self.coefficients().evaluate(x)
    }

    /// [`Params::evaluate`] at many samples; an error gives the index of
    /// the first sample that fails.
    pub fn evaluate_all(&self, xs: &[Inputs]) -> Result<Vec<Outputs>, (usize, ModelError)> {
        let coefficients = self.coefficients();
        (xs.iter().enumerate())
            .map(|(i, x)| coefficients.evaluate(x).map_err(|e| (i, e)))
            .collect()
    }

    /// Evaluates the model without checking for non-finite values.
    pub fn evaluate_unchecked(&self, x: &Inputs) -> Outputs {
        self.coefficients().evaluate_unchecked(x)
    }

    /// The parameter products of eq. 17, for evaluating many samples with
    /// the same parameters.
    pub fn coefficients(&self) -> Coefficients {
        let k = self.m2 * self.l1 * self.r2;
        let s1 = self.first_moment1();
        let s2 = self.m2 * self.r2;
        Coefficients {
            j1: self.i1 + self.m1 * self.r1 * self.r1 + self.m2 * self.l1 * self.l1,
            j2: self.i2 + self.m2 * self.r2 * self.r2,
            k,
            s1,
            s2,
            g1: s1 * self.g,
            g2: s2 * self.g,
            l1: self.l1,
            l2: self.l2,
            beta1: self.beta1,
            friction_model: self.friction_model,
            grf_point: self.grf_point,
        }
    }

    /// The steady-state knee torque (paper eq. 18): ω = α = 0, no hip
    /// acceleration, so β2 drops out:
    /// τ2,ss(θ2) = m2 g r2 sin θ2 − L2 (F1 cos θ2 + F2 sin θ2).
    pub fn steady_state_tau2(&self, theta2: f64, f1: f64, f2: f64) -> f64 {
        self.m2 * self.g * self.r2 * theta2.sin()
            - self.l2 * (f1 * theta2.cos() + f2 * theta2.sin())
    }

    /// The steady-state knee torque with the force at a given point d from
    /// the knee (the `GrfPoint::Given` form of eq. 18):
    /// τ2,ss = m2 g r2 sin θ2 − (d_x F2 − d_y F1).
    pub fn steady_state_tau2_at(&self, theta2: f64, f1: f64, f2: f64, d: [f64; 2]) -> f64 {
        self.m2 * self.g * self.r2 * theta2.sin() - (d[0] * f2 - d[1] * f1)
    }
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> ModelError {
    ModelError::InvalidParameter {
        name,
        value,
        reason,
    }
}

mod coefficients;
mod forward;
pub mod gait_phase;
mod jacobian;
pub mod plant;
mod signals;
mod winter_stride;

pub use coefficients::Coefficients;
pub use forward::{Drive, KneeJoint, KneeMode, LegState, STOP_HOLD, ShankPartials, leg_partial};
pub use jacobian::parameter_index;
pub use signals::{Inputs, Outputs, Tau2Components, input_index};
