//! The parameter products of eq. 17, computed once per parameter set: the
//! fast form of the evaluation, bit for bit the matrix form.

use super::{FrictionModel, GrfPoint, Inputs, ModelError, Outputs, Tau2Components};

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
