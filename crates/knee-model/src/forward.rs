//! Forward dynamics: the leg as a plant. The same terms as the inverse
//! model (eq. 17: M, C, G, B, the friction model, the ground reaction force
//! at the foot point or at a given point) solved for the accelerations,
//! α = M(θ)⁻¹(τ − C − G − B[ẍh, ÿh] − fm), in two configurations:
//!
//! - the thigh prescribed (θ1, ω1, α1 given: the residual limb moves the
//!   socket) and the shank free: states θ2, ω2;
//! - both segments free: states θ1, θ2, ω1, ω2, the hip torque given.
//!
//! The knee between them ([`KneeJoint`]): an actuator torque, the passive
//! damper β2 (through the parameters' friction model, as in the inverse
//! model), an optional spring, and the stops as hybrid elements. With knee
//! flexion φ = θ1 − θ2, the extension stop is at φ = φmin (0 by default,
//! full extension) and an optional flexion stop at φ = φmax. A knee that reaches a stop moving into it
//! takes an impact ([`Params::knee_impact`]): the relative velocity
//! reverses times the restitution coefficient e; with e = 0 (plastic, the
//! default) it stops, and the knee locks. A locked knee moves as one rigid
//! body with the thigh while the stop's reaction holds it there (pushes away
//! from the stop) and unlocks when the reaction would have to pull
//! ([`Params::locked_leg`]).
//!
//! Signs as in the inverse model: the knee torque τ2 acts +τ2 on the shank
//! and −τ2 on the thigh, positive in extension (it turns θ2 forward, φ
//! smaller); τ1 = τ_hip − τ2.

use super::{FrictionModel, GrfPoint, Inputs, Params};
use nalgebra::{Matrix2, Vector2};

/// How hard a locked stop may pull before it lets the knee go (N·m): a
/// hysteresis of the lock, far below any torque of a gait, so that a knee
/// locked at rest (a leg hanging straight: the reaction is exactly 0) has
/// its release indicator clearly above zero. A master's root finder that
/// starts from an indicator of exactly zero does not see it leave (CVODE
/// masks such a component until it moves away), and the knee would stay
/// locked while its stop pulls.
pub const STOP_HOLD: f64 = 1e-9;

/// The knee as a mechanism between thigh and shank.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KneeJoint {
    /// The damper β2, N·m·s/rad, in the parameters' friction model.
    pub beta2: f64,
    /// Spring stiffness, N·m/rad (0: none), and its rest flexion φ0, rad:
    /// the spring's torque on the shank is k (φ − φ0), extending when the
    /// knee is flexed past φ0.
    pub stiffness: f64,
    pub rest_flexion: f64,
    /// The extension stop's flexion φmin, rad (None: no extension stop).
    /// 0 is full extension; below 0 the knee may hyperextend that far (a
    /// marker-based knee angle passes 0 by a degree or so).
    pub extension_stop: Option<f64>,
    /// A flexion stop at φ = φmax, rad.
    pub flexion_stop: Option<f64>,
    /// Restitution of an impact on a stop: 0 plastic (the knee locks), up
    /// to 1 (elastic).
    pub restitution: f64,
}

impl Default for KneeJoint {
    /// The paper's damper, no spring, the extension stop, a plastic impact.
    fn default() -> Self {
        KneeJoint {
            beta2: super::DEFAULT_BETA2,
            stiffness: 0.0,
            rest_flexion: 0.0,
            extension_stop: Some(0.0),
            flexion_stop: None,
            restitution: 0.0,
        }
    }
}

/// What drives the leg from outside at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drive {
    /// The knee actuator's torque on the shank, N·m (extension positive).
    pub knee_torque: f64,
    /// The hip torque on the thigh, N·m (both segments free only).
    pub hip_torque: f64,
    /// Hip accelerations, m/s².
    pub hip_ax: f64,
    pub hip_ay: f64,
    /// The ground reaction force on the foot, N, and where it acts from the
    /// knee, m (with `GrfPoint::Given`).
    pub f1: f64,
    pub f2: f64,
    pub cop_dx: f64,
    pub cop_dy: f64,
}

/// Angles (rad) and angular velocities (rad/s) of both segments.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegState {
    pub theta1: f64,
    pub theta2: f64,
    pub omega1: f64,
    pub omega2: f64,
}

impl LegState {
    /// Knee flexion φ = θ1 − θ2 and its rate.
    pub fn flexion(&self) -> (f64, f64) {
        (self.theta1 - self.theta2, self.omega1 - self.omega2)
    }
}

/// ∂α2/∂(each) of the free shank with the thigh prescribed, per unit of
/// the quantity (s⁻², s⁻¹, …).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShankPartials {
    pub theta2: f64,
    pub omega2: f64,
    pub theta1: f64,
    pub omega1: f64,
    pub alpha1: f64,
    pub hip_ax: f64,
    pub hip_ay: f64,
    pub f1: f64,
    pub f2: f64,
    pub cop_dx: f64,
    pub cop_dy: f64,
    pub knee_torque: f64,
}

/// The columns of [`Params::leg_acceleration_partials`]: ∂(α1, α2)/∂ each,
/// per unit of the quantity.
pub mod leg_partial {
    pub const THETA1: usize = 0;
    pub const THETA2: usize = 1;
    pub const OMEGA1: usize = 2;
    pub const OMEGA2: usize = 3;
    pub const HIP_AX: usize = 4;
    pub const HIP_AY: usize = 5;
    pub const F1: usize = 6;
    pub const F2: usize = 7;
    pub const COP_DX: usize = 8;
    pub const COP_DY: usize = 9;
    pub const KNEE_TORQUE: usize = 10;
    pub const HIP_TORQUE: usize = 11;
    pub const COUNT: usize = 12;
}

/// Where the knee is on its stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KneeMode {
    Free,
    /// Locked at the extension stop (φ = φmin).
    AtExtensionStop,
    /// Locked at the flexion stop (φ = φmax).
    AtFlexionStop,
}

impl KneeJoint {
    /// The actuator's and the spring's torque on the shank at flexion φ.
    pub fn applied_torque(&self, drive: &Drive, flexion: f64) -> f64 {
        drive.knee_torque + self.stiffness * (flexion - self.rest_flexion)
    }

    /// The flexion of the stop of `mode` (None: free or no such stop).
    pub fn stop_flexion(&self, mode: KneeMode) -> Option<f64> {
        match mode {
            KneeMode::Free => None,
            KneeMode::AtExtensionStop => self.extension_stop,
            KneeMode::AtFlexionStop => self.flexion_stop,
        }
    }
}

impl Params {
    /// C + G + B[ẍh, ÿh] + fm of eq. 17 at a state: everything but M α.
    fn bias(&self, knee: &KneeJoint, s: &LegState, drive: &Drive) -> Vector2<f64> {
        let x = Inputs {
            theta1: s.theta1,
            theta2: s.theta2,
            omega1: s.omega1,
            omega2: s.omega2,
            hip_ax: drive.hip_ax,
            hip_ay: drive.hip_ay,
            beta2: knee.beta2,
            f1: drive.f1,
            f2: drive.f2,
            cop_dx: drive.cop_dx,
            cop_dy: drive.cop_dy,
            ..Inputs::default()
        };
        self.centripetal(s.theta1, s.theta2, s.omega1, s.omega2)
            + self.gravity(s.theta1, s.theta2)
            + self.hip_matrix(s.theta1, s.theta2) * Vector2::new(drive.hip_ax, drive.hip_ay)
            + self.friction(s.omega1, s.omega2, knee.beta2)
            + self.ground_reaction(&x)
    }

    /// The shank's row of eq. 17 at a state: M21, M22 and everything but
    /// M α, (C + G + B[ẍh, ÿh] + fm)₂. The same terms as [`Self::bias`]'s
    /// second row, from the sines and cosines of θ2 and θ1 − θ2 only: the
    /// thigh-prescribed plant evaluates this row at every integrator stage,
    /// and the thigh's row would add θ1's (two thirds more libm calls).
    fn shank_row(&self, knee: &KneeJoint, s: &LegState, drive: &Drive) -> (f64, f64, f64) {
        let (sin_d, cos_d) = (s.theta1 - s.theta2).sin_cos();
        let (sin2, cos2) = s.theta2.sin_cos();
        let coupling = self.m2 * self.l1 * self.r2;
        let s2 = self.m2 * self.r2;
        let friction = match self.friction_model {
            FrictionModel::PaperAbsolute => knee.beta2 * s.omega2,
            FrictionModel::RelativeKnee => knee.beta2 * (s.omega2 - s.omega1),
        };
        // −Q2 (`Params::ground_reaction`): at the foot point −L2 (F1 cos θ2
        // + F2 sin θ2); at a given point −(d_x F2 − d_y F1).
        let ground = match self.grf_point {
            GrfPoint::FootPoint => -(self.l2 * cos2 * drive.f1 + self.l2 * sin2 * drive.f2),
            GrfPoint::Given => -(drive.cop_dx * drive.f2 - drive.cop_dy * drive.f1),
        };
        let bias = -coupling * sin_d * s.omega1 * s.omega1
            + s2 * self.g * sin2
            + (s2 * cos2 * drive.hip_ax + s2 * sin2 * drive.hip_ay)
            + friction
            + ground;
        (coupling * cos_d, self.i2 + s2 * self.r2, bias)
    }

    /// The shank's angular acceleration α2 with the thigh prescribed
    /// (θ1, ω1 in `s`, its acceleration `alpha1`) and the knee free: the
    /// second row of eq. 17 solved for α2.
    pub fn shank_acceleration(
        &self,
        knee: &KneeJoint,
        s: &LegState,
        alpha1: f64,
        drive: &Drive,
    ) -> f64 {
        let (m21, m22, bias) = self.shank_row(knee, s, drive);
        let tau2 = knee.applied_torque(drive, s.flexion().0);
        (tau2 - m21 * alpha1 - bias) / m22
    }

    /// The partial derivatives of the free shank's acceleration α2
    /// ([`Self::shank_acceleration`]) with respect to the shank's state and
    /// the plant's inputs, differentiated by hand from the second row of
    /// eq. 17: α2 = N / M22, N = τ2 − M21 α1 − (C + G + B[ẍh, ÿh] + fm)₂.
    pub fn shank_acceleration_partials(
        &self,
        knee: &KneeJoint,
        s: &LegState,
        alpha1: f64,
        drive: &Drive,
    ) -> ShankPartials {
        let (sin_d, cos_d) = (s.theta1 - s.theta2).sin_cos();
        let (sin2, cos2) = s.theta2.sin_cos();
        let c = self.m2 * self.l1 * self.r2;
        let s2 = self.m2 * self.r2;
        let m22 = self.i2 + s2 * self.r2;
        let k = knee.stiffness;
        let (friction_omega1, friction_omega2) = match self.friction_model {
            FrictionModel::PaperAbsolute => (0.0, knee.beta2),
            FrictionModel::RelativeKnee => (-knee.beta2, knee.beta2),
        };
        // ∂(−Q2)/∂θ2 and ∂(−Q2)/∂(F1, F2, d_x, d_y).
        let (ground_theta2, ground_f1, ground_f2, ground_dx, ground_dy) = match self.grf_point {
            GrfPoint::FootPoint => (
                -self.l2 * (-sin2 * drive.f1 + cos2 * drive.f2),
                -self.l2 * cos2,
                -self.l2 * sin2,
                0.0,
                0.0,
            ),
            GrfPoint::Given => (0.0, drive.cop_dy, -drive.cop_dx, -drive.f2, drive.f1),
        };
        let omega1_sq = s.omega1 * s.omega1;
        let bias_theta2 = c * cos_d * omega1_sq
            + s2 * self.g * cos2
            + s2 * (-sin2 * drive.hip_ax + cos2 * drive.hip_ay)
            + ground_theta2;
        ShankPartials {
            theta2: (-k - c * sin_d * alpha1 - bias_theta2) / m22,
            omega2: -friction_omega2 / m22,
            theta1: (k + c * sin_d * alpha1 + c * cos_d * omega1_sq) / m22,
            omega1: (2.0 * c * sin_d * s.omega1 - friction_omega1) / m22,
            alpha1: -c * cos_d / m22,
            hip_ax: -s2 * cos2 / m22,
            hip_ay: -s2 * sin2 / m22,
            f1: -ground_f1 / m22,
            f2: -ground_f2 / m22,
            cop_dx: -ground_dx / m22,
            cop_dy: -ground_dy / m22,
            knee_torque: 1.0 / m22,
        }
    }

    /// The accelerations [α1, α2] with both segments free and the knee
    /// free: eq. 17 solved, τ = [τ_hip − τ2, τ2].
    pub fn leg_accelerations(&self, knee: &KneeJoint, s: &LegState, drive: &Drive) -> [f64; 2] {
        let m = self.mass_matrix(s.theta1, s.theta2);
        let tau2 = knee.applied_torque(drive, s.flexion().0);
        let rhs = Vector2::new(drive.hip_torque - tau2, tau2) - self.bias(knee, s, drive);
        let alpha = solve2(&m, &rhs);
        [alpha[0], alpha[1]]
    }

    /// ∂b/∂(each of [`leg_partial`]) of b = C + G + B[ẍh, ÿh] + fm, and
    /// ∂τ/∂(each) of τ = [τ_hip − τ2, τ2], differentiated by hand from
    /// eq. 17's terms (docs/model.md §2): the two halves of ∂r/∂q, r = τ − b.
    fn bias_partials(
        &self,
        knee: &KneeJoint,
        s: &LegState,
        drive: &Drive,
    ) -> [[f64; leg_partial::COUNT]; 2] {
        use leg_partial as q;
        let (sin_d, cos_d) = (s.theta1 - s.theta2).sin_cos();
        let (sin1, cos1) = s.theta1.sin_cos();
        let (sin2, cos2) = s.theta2.sin_cos();
        let c = self.m2 * self.l1 * self.r2;
        let s1 = self.m1 * self.r1 + self.m2 * self.l1;
        let s2 = self.m2 * self.r2;
        let (a, f) = ((drive.hip_ax, drive.hip_ay), (drive.f1, drive.f2));
        // ∂fm's friction rows /∂(ω1, ω2).
        let (b2, b1) = (knee.beta2, self.beta1);
        let friction = match self.friction_model {
            FrictionModel::PaperAbsolute => [[b1, 0.0], [0.0, b2]],
            FrictionModel::RelativeKnee => [[b1 + b2, -b2], [-b2, b2]],
        };
        let mut db = [[0.0; q::COUNT]; 2];
        db[0][q::THETA1] =
            c * cos_d * s.omega2 * s.omega2 + s1 * self.g * cos1 + s1 * (-a.0 * sin1 + a.1 * cos1)
                - self.l1 * (-f.0 * sin1 + f.1 * cos1);
        db[0][q::THETA2] = -c * cos_d * s.omega2 * s.omega2;
        db[0][q::OMEGA1] = friction[0][0];
        db[0][q::OMEGA2] = 2.0 * c * sin_d * s.omega2 + friction[0][1];
        db[0][q::HIP_AX] = s1 * cos1;
        db[0][q::HIP_AY] = s1 * sin1;
        db[0][q::F1] = -self.l1 * cos1;
        db[0][q::F2] = -self.l1 * sin1;
        db[1][q::THETA1] = -c * cos_d * s.omega1 * s.omega1;
        db[1][q::THETA2] =
            c * cos_d * s.omega1 * s.omega1 + s2 * self.g * cos2 + s2 * (-a.0 * sin2 + a.1 * cos2);
        db[1][q::OMEGA1] = -2.0 * c * sin_d * s.omega1 + friction[1][0];
        db[1][q::OMEGA2] = friction[1][1];
        db[1][q::HIP_AX] = s2 * cos2;
        db[1][q::HIP_AY] = s2 * sin2;
        match self.grf_point {
            GrfPoint::FootPoint => {
                db[1][q::THETA2] -= self.l2 * (-f.0 * sin2 + f.1 * cos2);
                db[1][q::F1] = -self.l2 * cos2;
                db[1][q::F2] = -self.l2 * sin2;
            }
            GrfPoint::Given => {
                db[1][q::F1] = drive.cop_dy;
                db[1][q::F2] = -drive.cop_dx;
                db[1][q::COP_DX] = -f.1;
                db[1][q::COP_DY] = f.0;
            }
        }
        // τ2 = knee torque + k (φ − φ0) acts +τ2 on the shank, −τ2 on the
        // thigh; the hip torque on the thigh.
        let k = knee.stiffness;
        let mut dr = [[0.0; q::COUNT]; 2];
        for (row, sign) in [(0, -1.0), (1, 1.0)] {
            dr[row][q::THETA1] = sign * k;
            dr[row][q::THETA2] = -sign * k;
            dr[row][q::KNEE_TORQUE] = sign;
        }
        dr[0][q::HIP_TORQUE] = 1.0;
        for (r, b) in dr.iter_mut().zip(&db) {
            for (x, y) in r.iter_mut().zip(b) {
                *x -= y;
            }
        }
        dr
    }

    /// ∂(α1, α2)/∂(the states and inputs of [`leg_partial`]) with both
    /// segments free, in the knee's mode: free, α = M⁻¹ r differentiated,
    /// ∂α = M⁻¹ (∂r − ∂M α) (M depends on θ1 − θ2 through M12 = c cos(θ1 −
    /// θ2)); locked, α1 = α2 = a of the summed rows (`Self::locked_leg`),
    /// ∂a = (∂r1 + ∂r2 − a ∂ΣM) / ΣM.
    pub fn leg_acceleration_partials(
        &self,
        knee: &KneeJoint,
        s: &LegState,
        drive: &Drive,
        locked: bool,
    ) -> [[f64; leg_partial::COUNT]; 2] {
        use leg_partial as q;
        let dr = self.bias_partials(knee, s, drive);
        let m = self.mass_matrix(s.theta1, s.theta2);
        let dm12 = -self.m2 * self.l1 * self.r2 * (s.theta1 - s.theta2).sin();
        let mut out = [[0.0; q::COUNT]; 2];
        if locked {
            let sum = m[(0, 0)] + 2.0 * m[(0, 1)] + m[(1, 1)];
            let ([a, _], _) = self.locked_leg(knee, s, None, drive);
            for j in 0..q::COUNT {
                let dsum = match j {
                    q::THETA1 => 2.0 * dm12,
                    q::THETA2 => -2.0 * dm12,
                    _ => 0.0,
                };
                let da = (dr[0][j] + dr[1][j] - a * dsum) / sum;
                out[0][j] = da;
                out[1][j] = da;
            }
            return out;
        }
        let [a1, a2] = self.leg_accelerations(knee, s, drive);
        for j in 0..q::COUNT {
            // ∂M/∂θ1 = [[0, dm12], [dm12, 0]], ∂M/∂θ2 = −∂M/∂θ1.
            let sign = match j {
                q::THETA1 => 1.0,
                q::THETA2 => -1.0,
                _ => 0.0,
            };
            let rhs = Vector2::new(dr[0][j] - sign * dm12 * a2, dr[1][j] - sign * dm12 * a1);
            let d = solve2(&m, &rhs);
            out[0][j] = d[0];
            out[1][j] = d[1];
        }
        out
    }

    /// A locked knee: the accelerations (α2 = α1) and the stop's reaction
    /// torque on the shank λ (extension positive). With the thigh
    /// prescribed `alpha1` is given; with both free (`alpha1` None) the
    /// leg turns as one body under the hip torque. The knee stays locked at
    /// the extension stop while λ ≤ 0 (the stop pushes into flexion) and at
    /// the flexion stop while λ ≥ 0.
    pub fn locked_leg(
        &self,
        knee: &KneeJoint,
        s: &LegState,
        alpha1: Option<f64>,
        drive: &Drive,
    ) -> ([f64; 2], f64) {
        let tau2 = knee.applied_torque(drive, s.flexion().0);
        if let Some(alpha) = alpha1 {
            let (m21, m22, bias) = self.shank_row(knee, s, drive);
            return ([alpha, alpha], (m21 + m22) * alpha + bias - tau2);
        }
        let m = self.mass_matrix(s.theta1, s.theta2);
        let bias = self.bias(knee, s, drive);
        // Both free, the rows summed: the constraint's reaction cancels,
        // τ1 + τ2 = τ_hip.
        let alpha =
            (drive.hip_torque - bias[0] - bias[1]) / (m[(0, 0)] + 2.0 * m[(0, 1)] + m[(1, 1)]);
        let reaction = (m[(1, 0)] + m[(1, 1)]) * alpha + bias[1] - tau2;
        ([alpha, alpha], reaction)
    }

    /// Whether a locked knee stays locked with the stop's reaction λ: while
    /// the stop pushes, or pulls by no more than [`STOP_HOLD`].
    pub fn stays_locked(mode: KneeMode, reaction: f64) -> bool {
        match mode {
            KneeMode::Free => false,
            KneeMode::AtExtensionStop => reaction <= STOP_HOLD,
            KneeMode::AtFlexionStop => reaction >= -STOP_HOLD,
        }
    }

    /// The velocities after an impact on a stop (the knee moving into it):
    /// the relative velocity φ̇ = ω1 − ω2 becomes −e φ̇. With the thigh
    /// prescribed only ω2 changes; with both free a generalized impulse
    /// along the knee's constraint, Jᵀ Λ with J = [1, −1], changes both:
    /// M Δω = Jᵀ Λ, which keeps the sum of the generalized momenta (the
    /// leg's angular momentum about the hip, whose torque is finite) and,
    /// for e = 0, loses kinetic energy.
    pub fn knee_impact(&self, knee: &KneeJoint, s: &LegState, thigh_prescribed: bool) -> LegState {
        let e = knee.restitution;
        let (_, rate) = s.flexion();
        if thigh_prescribed {
            return LegState {
                omega2: s.omega1 + e * rate,
                ..*s
            };
        }
        let m = self.mass_matrix(s.theta1, s.theta2);
        let j = Vector2::new(1.0, -1.0);
        let minv_jt = solve2(&m, &j);
        let impulse = -(1.0 + e) * rate / j.dot(&minv_jt);
        LegState {
            omega1: s.omega1 + minv_jt[0] * impulse,
            omega2: s.omega2 + minv_jt[1] * impulse,
            ..*s
        }
    }

    /// Kinetic and potential energy of the leg with the hip fixed, J: ½ ωᵀMω
    /// and the potential whose gradient is G (zero with both segments
    /// hanging).
    pub fn leg_energy(&self, s: &LegState) -> f64 {
        let m = self.mass_matrix(s.theta1, s.theta2);
        let w = Vector2::new(s.omega1, s.omega2);
        let s1 = self.m1 * self.r1 + self.m2 * self.l1;
        let potential =
            self.g * (s1 * (1.0 - s.theta1.cos()) + self.m2 * self.r2 * (1.0 - s.theta2.cos()));
        0.5 * w.dot(&(m * w)) + potential
    }
}

/// M⁻¹ b for the symmetric positive definite 2 × 2 mass matrix (Cramer's
/// rule: exact to rounding, no factorization to keep).
fn solve2(m: &Matrix2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vector2::new(
        (m[(1, 1)] * b[0] - m[(0, 1)] * b[1]) / det,
        (m[(0, 0)] * b[1] - m[(1, 0)] * b[0]) / det,
    )
}
