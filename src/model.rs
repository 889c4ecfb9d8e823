//! The knee model of Kameni Nteutse & Geletu (2024): inverse dynamics of a
//! planar thigh–shank chain driven at the hip, with Rayleigh friction and a
//! ground reaction force at the foot point.
//!
//! This module holds every equation of the project and nothing else: no FFI,
//! no I/O, no `unsafe`. Symbols follow the paper (see `MODEL.md`):
//! θ are absolute segment angles from the downward vertical, positive when
//! the distal end is ahead (+x) of the proximal end; x forward, y up.
//!
//! The matrix form is the paper's eq. 17:
//! τ = M(θ)α + C(θ, ω) + G(θ) + B(θ)[ẍh, ÿh]ᵀ + fm.

use nalgebra::{Matrix2, SMatrix, Vector2};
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

    /// MODEL.md §5: the paper's Table 1, and Winter's anthropometry for the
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
    pub fn foot_jacobian(&self, theta1: f64, theta2: f64) -> Matrix2<f64> {
        Matrix2::new(
            self.l1 * theta1.cos(),
            self.l2 * theta2.cos(),
            self.l1 * theta1.sin(),
            self.l2 * theta2.sin(),
        )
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

    /// The Jacobian ∂outputs/∂inputs, rows in [`Outputs::NAMES`] order and
    /// columns in [`Inputs::NAMES`] order, derived by hand from the equations.
    pub fn jacobian(&self, x: &Inputs) -> SMatrix<f64, { Outputs::COUNT }, { Inputs::COUNT }> {
        use input_index::*;
        let (sin1, cos1) = x.theta1.sin_cos();
        let (sin2, cos2) = x.theta2.sin_cos();
        let (s, c) = (x.theta1 - x.theta2).sin_cos();
        let k = self.m2 * self.l1 * self.r2;
        let j1 = self.i1 + self.m1 * self.r1 * self.r1 + self.m2 * self.l1 * self.l1;
        let j2 = self.i2 + self.m2 * self.r2 * self.r2;
        let s1 = self.first_moment1();
        let s2 = self.m2 * self.r2;

        // One row of partials per component of τ1 and τ2.
        type Row = nalgebra::SVector<f64, { Inputs::COUNT }>;
        let row = |entries: &[(usize, f64)]| {
            let mut r = Row::zeros();
            for &(i, v) in entries {
                r[i] += v;
            }
            r
        };
        let inertial1 = row(&[
            (THETA1, -k * s * x.alpha2),
            (THETA2, k * s * x.alpha2),
            (ALPHA1, j1),
            (ALPHA2, k * c),
        ]);
        let inertial2 = row(&[
            (THETA1, -k * s * x.alpha1),
            (THETA2, k * s * x.alpha1),
            (ALPHA1, k * c),
            (ALPHA2, j2),
        ]);
        let centripetal1 = row(&[
            (THETA1, k * c * x.omega2 * x.omega2),
            (THETA2, -k * c * x.omega2 * x.omega2),
            (OMEGA2, 2.0 * k * s * x.omega2),
        ]);
        let centripetal2 = row(&[
            (THETA1, -k * c * x.omega1 * x.omega1),
            (THETA2, k * c * x.omega1 * x.omega1),
            (OMEGA1, -2.0 * k * s * x.omega1),
        ]);
        let hip1 = row(&[
            (THETA1, s1 * (-x.hip_ax * sin1 + x.hip_ay * cos1)),
            (HIP_AX, s1 * cos1),
            (HIP_AY, s1 * sin1),
        ]);
        let hip2 = row(&[
            (THETA2, s2 * (-x.hip_ax * sin2 + x.hip_ay * cos2)),
            (HIP_AX, s2 * cos2),
            (HIP_AY, s2 * sin2),
        ]);
        let gravity1 = row(&[(THETA1, s1 * self.g * cos1)]);
        let gravity2 = row(&[(THETA2, s2 * self.g * cos2)]);
        let (friction1, friction2) = match self.friction_model {
            FrictionModel::PaperAbsolute => (
                row(&[(OMEGA1, self.beta1)]),
                row(&[(OMEGA2, x.beta2), (BETA2, x.omega2)]),
            ),
            FrictionModel::RelativeKnee => {
                let rate = x.omega2 - x.omega1;
                (
                    row(&[
                        (OMEGA1, self.beta1 + x.beta2),
                        (OMEGA2, -x.beta2),
                        (BETA2, -rate),
                    ]),
                    row(&[(OMEGA1, -x.beta2), (OMEGA2, x.beta2), (BETA2, rate)]),
                )
            }
        };
        let grf1 = row(&[
            (THETA1, -self.l1 * (-x.f1 * sin1 + x.f2 * cos1)),
            (F1, -self.l1 * cos1),
            (F2, -self.l1 * sin1),
        ]);
        let grf2 = match self.grf_point {
            GrfPoint::FootPoint => row(&[
                (THETA2, -self.l2 * (-x.f1 * sin2 + x.f2 * cos2)),
                (F1, -self.l2 * cos2),
                (F2, -self.l2 * sin2),
            ]),
            GrfPoint::Given => row(&[
                (F1, x.cop_dy),
                (F2, -x.cop_dx),
                (COP_DX, -x.f2),
                (COP_DY, x.f1),
            ]),
        };

        let d_tau1 = inertial1 + centripetal1 + hip1 + gravity1 + friction1 + grf1;
        let d_tau2 = inertial2 + centripetal2 + hip2 + gravity2 + friction2 + grf2;
        let d_knee_angle = row(&[(THETA1, 1.0), (THETA2, -1.0)]);
        let tau2 = self.evaluate_unchecked(x).tau2;
        let d_knee_power = d_tau2 * (x.omega2 - x.omega1) + row(&[(OMEGA2, tau2), (OMEGA1, -tau2)]);

        let rows = [
            d_tau1,
            d_tau2,
            d_tau1 + d_tau2,
            d_knee_angle,
            d_knee_power,
            inertial2,
            centripetal2,
            hip2,
            gravity2,
            friction2,
            grf2,
        ];
        let mut jac = SMatrix::<f64, { Outputs::COUNT }, { Inputs::COUNT }>::zeros();
        for (i, r) in rows.iter().enumerate() {
            jac.set_row(i, &r.transpose());
        }
        jac
    }
}

/// Column indices of [`Params::parameter_jacobian`]: the real parameters in
/// the order m1, r1, I1, L1, m2, r2, I2, L2, g, β1.
pub mod parameter_index {
    pub const M1: usize = 0;
    pub const R1: usize = 1;
    pub const I1: usize = 2;
    pub const L1: usize = 3;
    pub const M2: usize = 4;
    pub const R2: usize = 5;
    pub const I2: usize = 6;
    pub const L2: usize = 7;
    pub const G: usize = 8;
    pub const BETA1: usize = 9;
    /// Number of real parameters.
    pub const COUNT: usize = 10;
}

impl Params {
    /// The Jacobian ∂outputs/∂parameters at `x`, rows in [`Outputs::NAMES`]
    /// order and columns in [`parameter_index`] order, derived by hand from
    /// the equations (each term of τ1 and τ2 is a product of parameters).
    pub fn parameter_jacobian(
        &self,
        x: &Inputs,
    ) -> SMatrix<f64, { Outputs::COUNT }, { parameter_index::COUNT }> {
        use parameter_index::*;
        let (sin1, cos1) = x.theta1.sin_cos();
        let (sin2, cos2) = x.theta2.sin_cos();
        let (s, c) = (x.theta1 - x.theta2).sin_cos();
        let (m1, r1, l1, m2, r2) = (self.m1, self.r1, self.l1, self.m2, self.r2);
        // Hip acceleration and ground reaction projected on each segment.
        let hip1 = x.hip_ax * cos1 + x.hip_ay * sin1;
        let hip2 = x.hip_ax * cos2 + x.hip_ay * sin2;
        let grf1 = x.f1 * cos1 + x.f2 * sin1;
        let grf2 = x.f1 * cos2 + x.f2 * sin2;
        // The thigh's coupling to the shank: τ1 holds m2 L1 r2 (c α2 + s ω2²).
        let coupling1 = c * x.alpha2 + s * x.omega2 * x.omega2;

        type Row = nalgebra::SVector<f64, COUNT>;
        let row = |entries: &[(usize, f64)]| {
            let mut r = Row::zeros();
            for &(i, v) in entries {
                r[i] += v;
            }
            r
        };
        let inertial2 = row(&[
            (M2, r2 * r2 * x.alpha2 + l1 * r2 * c * x.alpha1),
            (R2, 2.0 * m2 * r2 * x.alpha2 + m2 * l1 * c * x.alpha1),
            (I2, x.alpha2),
            (L1, m2 * r2 * c * x.alpha1),
        ]);
        let centripetal2 = row(&[
            (M2, -l1 * r2 * s * x.omega1 * x.omega1),
            (R2, -m2 * l1 * s * x.omega1 * x.omega1),
            (L1, -m2 * r2 * s * x.omega1 * x.omega1),
        ]);
        let hip_acceleration2 = row(&[(M2, r2 * hip2), (R2, m2 * hip2)]);
        let gravity2 = row(&[
            (M2, self.g * r2 * sin2),
            (R2, m2 * self.g * sin2),
            (G, m2 * r2 * sin2),
        ]);
        let friction2 = Row::zeros();
        let ground2 = match self.grf_point {
            GrfPoint::FootPoint => row(&[(L2, -grf2)]),
            GrfPoint::Given => Row::zeros(),
        };
        let d_tau2 = inertial2 + centripetal2 + hip_acceleration2 + gravity2 + friction2 + ground2;

        let moment1 = m1 * r1 + m2 * l1;
        let d_tau1 = row(&[
            (I1, x.alpha1),
            (M1, r1 * r1 * x.alpha1 + r1 * (hip1 + self.g * sin1)),
            (R1, 2.0 * m1 * r1 * x.alpha1 + m1 * (hip1 + self.g * sin1)),
            (
                M2,
                l1 * l1 * x.alpha1 + l1 * r2 * coupling1 + l1 * (hip1 + self.g * sin1),
            ),
            (
                L1,
                2.0 * m2 * l1 * x.alpha1 + m2 * r2 * coupling1 + m2 * (hip1 + self.g * sin1) - grf1,
            ),
            (R2, m2 * l1 * coupling1),
            (G, moment1 * sin1),
            (BETA1, x.omega1),
        ]);
        let rows = [
            d_tau1,
            d_tau2,
            d_tau1 + d_tau2,
            Row::zeros(),
            d_tau2 * (x.omega2 - x.omega1),
            inertial2,
            centripetal2,
            hip_acceleration2,
            gravity2,
            friction2,
            ground2,
        ];
        let mut jac = SMatrix::<f64, { Outputs::COUNT }, COUNT>::zeros();
        for (i, r) in rows.iter().enumerate() {
            jac.set_row(i, &r.transpose());
        }
        jac
    }
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> ModelError {
    ModelError::InvalidParameter {
        name,
        value,
        reason,
    }
}

/// The products of the parameters in eq. 17, computed once per parameter
/// set ([`Params::coefficients`]): M = [[j1, k cos(θ1 − θ2)], [k cos(θ1 − θ2),
/// j2]], C = k sin(θ1 − θ2) [ω2², −ω1²], G = [g1 sin θ1, g2 sin θ2],
/// B = [[s1 cos θ1, s1 sin θ1], [s2 cos θ2, s2 sin θ2]].
///
/// [`Coefficients::evaluate_unchecked`] computes each term of eq. 17 with
/// the same operations in the same order as the matrix form
/// ([`Params::mass_matrix`], [`Params::centripetal`], …), so its results are
/// those of the matrix form bit for bit; it only takes the sines and
/// cosines first and does not rebuild the matrices, which makes it the
/// fast form for the FMU's step and for batches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// I1 + m1 r1² + m2 L1².
    pub j1: f64,
    /// I2 + m2 r2².
    pub j2: f64,
    /// m2 L1 r2.
    pub k: f64,
    /// m1 r1 + m2 L1.
    pub s1: f64,
    /// m2 r2.
    pub s2: f64,
    /// (m1 r1 + m2 L1) g.
    pub g1: f64,
    /// m2 r2 g.
    pub g2: f64,
    pub l1: f64,
    pub l2: f64,
    pub beta1: f64,
    pub friction_model: FrictionModel,
    pub grf_point: GrfPoint,
}

impl Coefficients {
    /// [`Params::evaluate`] with these products: non-finite inputs, and
    /// non-finite results of finite inputs, are errors naming the quantity.
    #[inline]
    pub fn evaluate(&self, x: &Inputs) -> Result<Outputs, ModelError> {
        x.check_finite()?;
        let out = self.evaluate_unchecked(x);
        out.check_finite()?;
        Ok(out)
    }

    /// The model at one sample, without checking for non-finite values.
    #[inline]
    pub fn evaluate_unchecked(&self, x: &Inputs) -> Outputs {
        let (sin1, cos1) = x.theta1.sin_cos();
        let (sin2, cos2) = x.theta2.sin_cos();
        let (sin12, cos12) = (x.theta1 - x.theta2).sin_cos();
        // M α
        let m12 = self.k * cos12;
        let inertial = [
            self.j1 * x.alpha1 + m12 * x.alpha2,
            m12 * x.alpha1 + self.j2 * x.alpha2,
        ];
        // C
        let c = self.k * sin12;
        let centripetal = [c * x.omega2 * x.omega2, -c * x.omega1 * x.omega1];
        // B [ẍh, ÿh]
        let hip_acceleration = [
            self.s1 * cos1 * x.hip_ax + self.s1 * sin1 * x.hip_ay,
            self.s2 * cos2 * x.hip_ax + self.s2 * sin2 * x.hip_ay,
        ];
        // G
        let gravity = [self.g1 * sin1, self.g2 * sin2];
        let friction = match self.friction_model {
            FrictionModel::PaperAbsolute => [self.beta1 * x.omega1, x.beta2 * x.omega2],
            FrictionModel::RelativeKnee => {
                let knee = x.beta2 * (x.omega2 - x.omega1);
                [self.beta1 * x.omega1 - knee, knee]
            }
        };
        // −Jeᵀ F
        let grf1 = -(self.l1 * cos1) * x.f1 + -(self.l1 * sin1) * x.f2;
        let grf2 = match self.grf_point {
            GrfPoint::FootPoint => -(self.l2 * cos2) * x.f1 + -(self.l2 * sin2) * x.f2,
            GrfPoint::Given => -(x.cop_dx * x.f2 - x.cop_dy * x.f1),
        };
        let grf = [grf1, grf2];
        // The order of this sum is the order of `Tau2Components::sum`, so the
        // components add up to τ2 bit for bit.
        let tau = |i: usize| {
            inertial[i] + centripetal[i] + hip_acceleration[i] + gravity[i] + friction[i] + grf[i]
        };
        let (tau1, tau2) = (tau(0), tau(1));
        Outputs {
            tau1,
            tau2,
            tau_hip: tau1 + tau2,
            knee_angle: x.theta1 - x.theta2,
            knee_power: tau2 * (x.omega2 - x.omega1),
            tau2_components: Tau2Components {
                inertial: inertial[1],
                centripetal: centripetal[1],
                hip_acceleration: hip_acceleration[1],
                gravity: gravity[1],
                friction: friction[1],
                grf: grf[1],
            },
        }
    }
}

/// The time-varying inputs of one sample (the FMU's inputs, in SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// θ1: absolute thigh angle from the downward vertical, rad.
    pub theta1: f64,
    /// θ2: absolute shank angle from the downward vertical, rad.
    pub theta2: f64,
    /// ω1 = θ̇1, rad/s.
    pub omega1: f64,
    /// ω2 = θ̇2, rad/s.
    pub omega2: f64,
    /// α1 = θ̈1, rad/s².
    pub alpha1: f64,
    /// α2 = θ̈2, rad/s².
    pub alpha2: f64,
    /// ẍh: horizontal hip acceleration, m/s².
    pub hip_ax: f64,
    /// ÿh: vertical hip acceleration, m/s².
    pub hip_ay: f64,
    /// β2: knee friction coefficient, N·m·s/rad.
    pub beta2: f64,
    /// F1: horizontal ground reaction force on the foot (+ forward), N.
    pub f1: f64,
    /// F2: vertical ground reaction force on the foot (+ up), N.
    pub f2: f64,
    /// d_x: horizontal distance from the knee joint centre to where the
    /// ground reaction force acts (+ forward), m; used with `GrfPoint::Given`.
    pub cop_dx: f64,
    /// d_y: vertical distance from the knee joint centre to where the
    /// ground reaction force acts (+ up, so negative below the knee), m.
    pub cop_dy: f64,
}

/// Column indices of [`Inputs`] in [`Params::jacobian`].
pub mod input_index {
    pub const THETA1: usize = 0;
    pub const THETA2: usize = 1;
    pub const OMEGA1: usize = 2;
    pub const OMEGA2: usize = 3;
    pub const ALPHA1: usize = 4;
    pub const ALPHA2: usize = 5;
    pub const HIP_AX: usize = 6;
    pub const HIP_AY: usize = 7;
    pub const BETA2: usize = 8;
    pub const F1: usize = 9;
    pub const F2: usize = 10;
    pub const COP_DX: usize = 11;
    pub const COP_DY: usize = 12;
}

impl Inputs {
    /// Number of inputs.
    pub const COUNT: usize = 13;
    /// Input names, in [`input_index`] order.
    pub const NAMES: [&'static str; Self::COUNT] = [
        "theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay", "beta2",
        "F1", "F2", "cop_dx", "cop_dy",
    ];

    /// The inputs as an array in [`input_index`] order.
    pub fn to_array(&self) -> [f64; Self::COUNT] {
        [
            self.theta1,
            self.theta2,
            self.omega1,
            self.omega2,
            self.alpha1,
            self.alpha2,
            self.hip_ax,
            self.hip_ay,
            self.beta2,
            self.f1,
            self.f2,
            self.cop_dx,
            self.cop_dy,
        ]
    }

    /// The inverse of [`Inputs::to_array`].
    pub fn from_array(a: [f64; Self::COUNT]) -> Self {
        let [
            theta1,
            theta2,
            omega1,
            omega2,
            alpha1,
            alpha2,
            hip_ax,
            hip_ay,
            beta2,
            f1,
            f2,
            cop_dx,
            cop_dy,
        ] = a;
        Inputs {
            theta1,
            theta2,
            omega1,
            omega2,
            alpha1,
            alpha2,
            hip_ax,
            hip_ay,
            beta2,
            f1,
            f2,
            cop_dx,
            cop_dy,
        }
    }

    /// Fails on the first NaN or infinite input, naming it.
    pub fn check_finite(&self) -> Result<(), ModelError> {
        for (name, value) in Self::NAMES.iter().zip(self.to_array()) {
            if !value.is_finite() {
                return Err(ModelError::NonFiniteInput { name, value });
            }
        }
        Ok(())
    }
}

/// The six additive components of the knee torque τ2, N·m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tau2Components {
    /// (I2 + m2 r2²) α2 + m2 L1 r2 cos(θ1 − θ2) α1.
    pub inertial: f64,
    /// −m2 L1 r2 sin(θ1 − θ2) ω1².
    pub centripetal: f64,
    /// m2 r2 (ẍh cos θ2 + ÿh sin θ2).
    pub hip_acceleration: f64,
    /// m2 g r2 sin θ2.
    pub gravity: f64,
    /// β2 ω2 (paper) or β2 (ω2 − ω1) (relative knee friction).
    pub friction: f64,
    /// −L2 (F1 cos θ2 + F2 sin θ2) at the foot point, −(d_x F2 − d_y F1) at
    /// a given point.
    pub grf: f64,
}

impl Tau2Components {
    /// The sum of the components, in the order τ2 is summed: equal to τ2 exactly.
    pub fn sum(&self) -> f64 {
        self.inertial
            + self.centripetal
            + self.hip_acceleration
            + self.gravity
            + self.friction
            + self.grf
    }
}

/// The results of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// τ1: generalized torque conjugate to θ1 (the paper's "hip torque"), which
    /// is the hip joint torque minus the knee joint torque, N·m.
    pub tau1: f64,
    /// τ2: knee joint torque, exerted by the thigh side on the shank, N·m.
    pub tau2: f64,
    /// τ_hip = τ1 + τ2: hip joint torque exerted by the pelvis on the thigh, N·m.
    pub tau_hip: f64,
    /// Knee flexion angle θ1 − θ2, rad (0 at full extension, > 0 in flexion).
    pub knee_angle: f64,
    /// Knee joint power τ2 (ω2 − ω1), W.
    pub knee_power: f64,
    /// The components of τ2.
    pub tau2_components: Tau2Components,
}

impl Outputs {
    /// Number of scalar outputs.
    pub const COUNT: usize = 11;
    /// Output names, in [`Outputs::to_array`] order.
    pub const NAMES: [&'static str; Self::COUNT] = [
        "tau1",
        "tau2",
        "tau_hip",
        "knee_angle",
        "knee_power",
        "tau2_inertial",
        "tau2_centripetal",
        "tau2_hip_acceleration",
        "tau2_gravity",
        "tau2_friction",
        "tau2_grf",
    ];

    /// The outputs as an array in [`Outputs::NAMES`] order.
    pub fn to_array(&self) -> [f64; Self::COUNT] {
        let c = &self.tau2_components;
        [
            self.tau1,
            self.tau2,
            self.tau_hip,
            self.knee_angle,
            self.knee_power,
            c.inertial,
            c.centripetal,
            c.hip_acceleration,
            c.gravity,
            c.friction,
            c.grf,
        ]
    }

    /// Fails on the first non-finite output, naming it.
    pub fn check_finite(&self) -> Result<(), ModelError> {
        for (name, value) in Self::NAMES.iter().zip(self.to_array()) {
            if !value.is_finite() {
                return Err(ModelError::NonFiniteOutput { name, value });
            }
        }
        Ok(())
    }
}
