//! The model's derivatives, derived by hand from the equations: with
//! respect to the inputs ([`Params::jacobian`], for Model Exchange's
//! directional derivatives and the ModelStructure) and to the real
//! parameters ([`Params::parameter_jacobian`], for Initialization Mode).

use super::{FrictionModel, GrfPoint, Inputs, Outputs, Params, input_index};
use nalgebra::SMatrix;

impl Params {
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
    pub(crate) const R1: usize = 1;
    pub const I1: usize = 2;
    pub const L1: usize = 3;
    pub(crate) const M2: usize = 4;
    pub(crate) const R2: usize = 5;
    pub const I2: usize = 6;
    pub const L2: usize = 7;
    pub const G: usize = 8;
    pub(crate) const BETA1: usize = 9;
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
