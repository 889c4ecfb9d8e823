//! What goes in and comes out of one sample: the inputs, the outputs and
//! the components of the knee torque, with their names in table order.

use super::ModelError;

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
