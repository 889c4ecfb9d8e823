//! The paper's analysis: tracking error (NRMSE, eq. 20), the friction
//! threshold (eq. 19) and the least-squares optimum of (β2, F1, F2).
//!
//! The knee torque is affine in (β2, F1, F2):
//! τ2(t) = base(t) + β2·a(t) + F1·b(t) + F2·c(t),
//! so the threshold is the root of a quadratic and the optimum a bounded
//! linear least-squares problem; both are solved in closed form here.

use crate::model::{Inputs, ModelError, Params};
use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Errors of the analysis functions.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    #[error("empty trajectory: the tracking error needs at least one sample")]
    Empty,
    #[error("length mismatch: {actual} actual samples but {desired} desired samples")]
    LengthMismatch { actual: usize, desired: usize },
    #[error(
        "the desired trajectory has zero range (every sample is {value}): the NRMSE is undefined"
    )]
    ZeroRange { value: f64 },
    #[error("{series} sample {index} is not finite ({value})")]
    NonFinite {
        series: &'static str,
        index: usize,
        value: f64,
    },
    #[error("invalid {name} = {value}: {reason}")]
    InvalidArgument {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(transparent)]
    Model(#[from] ModelError),
}

fn check_series(series: &'static str, values: &[f64]) -> Result<(), AnalysisError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(AnalysisError::NonFinite {
            series,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// max − min of a non-empty, finite series.
fn range(values: &[f64]) -> f64 {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    max - min
}

/// NRMSE in percent (paper eq. 20):
/// 100 · sqrt(mean((actual − desired)²)) / (max desired − min desired).
pub fn nrmse(actual: &[f64], desired: &[f64]) -> Result<f64, AnalysisError> {
    if actual.len() != desired.len() {
        return Err(AnalysisError::LengthMismatch {
            actual: actual.len(),
            desired: desired.len(),
        });
    }
    if desired.is_empty() {
        return Err(AnalysisError::Empty);
    }
    check_series("actual", actual)?;
    check_series("desired", desired)?;
    let span = range(desired);
    if span == 0.0 {
        return Err(AnalysisError::ZeroRange { value: desired[0] });
    }
    let mean_square = actual
        .iter()
        .zip(desired)
        .map(|(a, d)| (a - d) * (a - d))
        .sum::<f64>()
        / desired.len() as f64;
    Ok(100.0 * mean_square.sqrt() / span)
}

/// The values of the three tunable quantities of the knee torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// β2, N·m·s/rad.
    pub beta2: f64,
    /// F1, N.
    pub f1: f64,
    /// F2, N.
    pub f2: f64,
}

/// τ2 over a trajectory as an affine function of (β2, F1, F2).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineTau2 {
    /// τ2 with β2 = F1 = F2 = 0.
    pub base: Vec<f64>,
    /// ∂τ2/∂β2 per sample.
    pub per_beta2: Vec<f64>,
    /// ∂τ2/∂F1 per sample (zero where the force is not applied).
    pub per_f1: Vec<f64>,
    /// ∂τ2/∂F2 per sample.
    pub per_f2: Vec<f64>,
}

impl AffineTau2 {
    /// Decomposes τ2 on the kinematics `samples` (whose β2, F1, F2 are
    /// ignored). `grf_scale[t]` multiplies the force at sample t (1 in stance,
    /// 0 in swing, say); `None` applies it throughout, as the paper does.
    pub fn new(
        params: &Params,
        samples: &[Inputs],
        grf_scale: Option<&[f64]>,
    ) -> Result<Self, AnalysisError> {
        params.validate()?;
        if let Some(scale) = grf_scale {
            if scale.len() != samples.len() {
                return Err(AnalysisError::LengthMismatch {
                    actual: samples.len(),
                    desired: scale.len(),
                });
            }
            check_series("grf_scale", scale)?;
        }
        let n = samples.len();
        let mut out = AffineTau2 {
            base: Vec::with_capacity(n),
            per_beta2: Vec::with_capacity(n),
            per_f1: Vec::with_capacity(n),
            per_f2: Vec::with_capacity(n),
        };
        for (t, sample) in samples.iter().enumerate() {
            let scale = grf_scale.map_or(1.0, |s| s[t]);
            // Unit β2 and F1 give ∂τ2/∂β2 and ∂τ2/∂F1 as the friction and
            // GRF components; a second evaluation gives ∂τ2/∂F2.
            let unit_f1 = Inputs {
                beta2: 1.0,
                f1: scale,
                f2: 0.0,
                ..*sample
            };
            let unit_f2 = Inputs {
                beta2: 0.0,
                f1: 0.0,
                f2: scale,
                ..*sample
            };
            let c = params.evaluate(&unit_f1)?.tau2_components;
            let c2 = params.evaluate(&unit_f2)?.tau2_components;
            out.base
                .push(c.inertial + c.centripetal + c.hip_acceleration + c.gravity);
            out.per_beta2.push(c.friction);
            out.per_f1.push(c.grf);
            out.per_f2.push(c2.grf);
        }
        Ok(out)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.base.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.base.is_empty()
    }

    /// τ2(t) for the given coefficients.
    pub fn tau2(&self, k: &Coefficients) -> Vec<f64> {
        (0..self.len())
            .map(|t| {
                self.base[t]
                    + k.beta2 * self.per_beta2[t]
                    + k.f1 * self.per_f1[t]
                    + k.f2 * self.per_f2[t]
            })
            .collect()
    }
}

/// The admissible range of β2 for a tolerance on the NRMSE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionThreshold {
    /// The smallest admissible β2 ≥ 0 (0 unless β2 = 0 itself exceeds the
    /// tolerance while larger values do not).
    pub lower: f64,
    /// β2,th: the largest admissible β2 (+∞ when β2 has no effect).
    pub upper: f64,
}

/// A bound on one coefficient of the optimisation: `lower == upper` fixes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub lower: f64,
    pub upper: f64,
}

impl Bound {
    /// No bound.
    pub const FREE: Bound = Bound {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
    };
    /// Held at `value`.
    pub fn fixed(value: f64) -> Bound {
        Bound {
            lower: value,
            upper: value,
        }
    }
    /// `value ≥ lower`.
    pub fn at_least(lower: f64) -> Bound {
        Bound {
            lower,
            upper: f64::INFINITY,
        }
    }
}

/// The result of [`Tracking::optimize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Optimum {
    pub coefficients: Coefficients,
    /// The NRMSE at the optimum, %.
    pub nrmse: f64,
}

/// A tracking problem: the affine τ2 model against a desired trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    pub model: AffineTau2,
    pub desired: Vec<f64>,
    span: f64,
}

impl Tracking {
    /// Validates lengths, finiteness and a non-zero desired range.
    pub fn new(model: AffineTau2, desired: Vec<f64>) -> Result<Self, AnalysisError> {
        if model.len() != desired.len() {
            return Err(AnalysisError::LengthMismatch {
                actual: model.len(),
                desired: desired.len(),
            });
        }
        if desired.is_empty() {
            return Err(AnalysisError::Empty);
        }
        check_series("desired", &desired)?;
        let span = range(&desired);
        if span == 0.0 {
            return Err(AnalysisError::ZeroRange { value: desired[0] });
        }
        Ok(Tracking {
            model,
            desired,
            span,
        })
    }

    /// The paper's setting: the desired trajectory is the same model with
    /// β2 = F1 = F2 = 0 on the same kinematics.
    pub fn against_zero_friction_and_force(model: AffineTau2) -> Result<Self, AnalysisError> {
        let desired = model.base.clone();
        Self::new(model, desired)
    }

    /// NRMSE (%) for the coefficients.
    pub fn nrmse(&self, k: &Coefficients) -> Result<f64, AnalysisError> {
        nrmse(&self.model.tau2(k), &self.desired)
    }

    /// Residual r(t) = τ2(t; β2 = 0) − desired(t) for the given forces.
    fn residual_without_friction(&self, f1: f64, f2: f64) -> Vec<f64> {
        let m = &self.model;
        (0..m.len())
            .map(|t| m.base[t] + f1 * m.per_f1[t] + f2 * m.per_f2[t] - self.desired[t])
            .collect()
    }

    /// The friction threshold (paper eq. 19): the β2 ≥ 0 with NRMSE ≤
    /// `tolerance` (%) for the given forces. `None` when no β2 ≥ 0 is
    /// admissible. The NRMSE² is a quadratic in β2, so this is exact.
    pub fn friction_threshold(
        &self,
        f1: f64,
        f2: f64,
        tolerance: f64,
    ) -> Result<Option<FrictionThreshold>, AnalysisError> {
        for (name, value) in [("F1", f1), ("F2", f2), ("tolerance", tolerance)] {
            if !value.is_finite() {
                return Err(AnalysisError::InvalidArgument {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if tolerance <= 0.0 {
            return Err(AnalysisError::InvalidArgument {
                name: "tolerance",
                value: tolerance,
                reason: "must be > 0 (percent)",
            });
        }
        let n = self.desired.len() as f64;
        let a = &self.model.per_beta2;
        let r = self.residual_without_friction(f1, f2);
        // mean((β a + r)²) = A β² + 2 B β + C ≤ T
        let qa = a.iter().map(|v| v * v).sum::<f64>() / n;
        let qb = a.iter().zip(&r).map(|(x, y)| x * y).sum::<f64>() / n;
        let qc = r.iter().map(|v| v * v).sum::<f64>() / n;
        let limit = (tolerance / 100.0 * self.span).powi(2);
        if qa == 0.0 {
            return Ok((qc <= limit).then_some(FrictionThreshold {
                lower: 0.0,
                upper: f64::INFINITY,
            }));
        }
        let disc = qb * qb - qa * (qc - limit);
        if disc < 0.0 {
            return Ok(None);
        }
        // Stable roots of A β² + 2 B β + (C − T).
        let q = -(qb + qb.signum() * disc.sqrt());
        let (r1, r2) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            (q / qa, (qc - limit) / q)
        };
        let (lo, hi) = (r1.min(r2), r1.max(r2));
        if hi < 0.0 {
            return Ok(None);
        }
        Ok(Some(FrictionThreshold {
            lower: lo.max(0.0),
            upper: hi,
        }))
    }

    /// Minimises the NRMSE over (β2, F1, F2) within the bounds (a fixed
    /// coefficient has `lower == upper`). Exact for this convex problem: every
    /// face of the box is tried and the best feasible stationary point kept.
    pub fn optimize(&self, bounds: [Bound; 3]) -> Result<Optimum, AnalysisError> {
        let names = ["beta2", "F1", "F2"];
        for (name, b) in names.iter().zip(&bounds) {
            if b.lower.is_nan() || b.upper.is_nan() || b.lower > b.upper {
                return Err(AnalysisError::InvalidArgument {
                    name,
                    value: if b.lower.is_nan() { b.lower } else { b.upper },
                    reason: "bounds must satisfy lower <= upper",
                });
            }
            if b.lower == b.upper && !b.lower.is_finite() {
                return Err(AnalysisError::InvalidArgument {
                    name,
                    value: b.lower,
                    reason: "a fixed value must be finite",
                });
            }
        }
        let m = &self.model;
        let columns = [&m.per_beta2, &m.per_f1, &m.per_f2];
        let target: Vec<f64> = (0..m.len()).map(|t| self.desired[t] - m.base[t]).collect();

        // Each coefficient is free, at its lower bound or at its upper bound.
        let mut best: Option<(f64, [f64; 3])> = None;
        for combo in 0..27usize {
            let states = [combo % 3, (combo / 3) % 3, combo / 9];
            let mut value = [0.0; 3];
            let mut free = Vec::new();
            let mut possible = true;
            for i in 0..3 {
                let b = bounds[i];
                if b.lower == b.upper {
                    // A fixed coefficient takes one state only.
                    possible &= states[i] == 1;
                    value[i] = b.lower;
                    continue;
                }
                match states[i] {
                    0 => free.push(i),
                    1 if b.lower.is_finite() => value[i] = b.lower,
                    2 if b.upper.is_finite() => value[i] = b.upper,
                    _ => possible = false,
                }
            }
            if !possible {
                continue;
            }
            if !free.is_empty() {
                let rhs = DVector::from_iterator(
                    m.len(),
                    (0..m.len())
                        .map(|t| target[t] - (0..3).map(|i| value[i] * columns[i][t]).sum::<f64>()),
                );
                let a = DMatrix::from_fn(m.len(), free.len(), |t, j| columns[free[j]][t]);
                let solution = a
                    .svd(true, true)
                    .solve(&rhs, 1e-12)
                    .expect("U and V were computed");
                for (j, &i) in free.iter().enumerate() {
                    value[i] = solution[j];
                }
            }
            let feasible = (0..3).all(|i| {
                let tol = 1e-9 * (1.0 + value[i].abs());
                value[i] >= bounds[i].lower - tol && value[i] <= bounds[i].upper + tol
            });
            if !feasible {
                continue;
            }
            for i in 0..3 {
                value[i] = value[i].clamp(bounds[i].lower, bounds[i].upper);
            }
            let k = Coefficients {
                beta2: value[0],
                f1: value[1],
                f2: value[2],
            };
            let objective = self.nrmse(&k)?;
            if best.is_none_or(|(b, _)| objective < b) {
                best = Some((objective, value));
            }
        }
        let (nrmse, v) = best.expect("the all-free or all-fixed face is always feasible");
        Ok(Optimum {
            coefficients: Coefficients {
                beta2: v[0],
                f1: v[1],
                f2: v[2],
            },
            nrmse,
        })
    }
}
