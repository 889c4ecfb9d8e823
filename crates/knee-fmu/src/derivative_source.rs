//! Where ω and α come from (`derivative_source`), in one place: given as
//! inputs; the first and second time derivatives of θ set with
//! fmi2SetRealInputDerivatives; or differences of the θ samples — the values
//! the master set, at the FMU times it set them. The effective inputs and
//! the chain rule of the Jacobian both follow from here.

use super::Knee;
use super::variables::{CHOICES, DERIVATIVE_SOURCE, DerivativeSource};
use fmi_layer::instance::InterfaceType;
use fmi_layer::model::Context;
use knee_model::input_index::{ALPHA1, ALPHA2, OMEGA1, OMEGA2, THETA1, THETA2};
use knee_model::{Inputs, Outputs};
use nalgebra::SMatrix;

/// The inputs that carry a derivative of another: (θ, ω, α) per segment.
const RATES: [(usize, usize, usize); 2] = [(THETA1, OMEGA1, ALPHA1), (THETA2, OMEGA2, ALPHA2)];

/// The θ samples of the `differentiate` mode: the values the master set,
/// at the FMU times it set them. The newest sample is the stored θ input,
/// set at [`History::current_time`]; the two before it are kept here.
/// Setting θ again at the same time replaces the newest sample, so the
/// samples have strictly increasing times.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct History {
    /// Number of samples before the current one (0, 1 or 2), the newest last.
    pub len: usize,
    pub time: [f64; 2],
    pub theta: [[f64; 2]; 2],
    /// When the current θ was set.
    pub current_time: f64,
}

impl History {
    /// No sample but the current θ, set at `time`.
    pub(crate) fn starting_at(time: f64) -> Self {
        History {
            current_time: time,
            ..History::default()
        }
    }

    /// θ is set at `now`; `replaced` is the θ it replaces. A new time makes
    /// the replaced value a past sample.
    #[inline]
    pub fn record(&mut self, now: f64, replaced: [f64; 2]) {
        if now == self.current_time {
            return;
        }
        if self.len == 2 {
            self.time[0] = self.time[1];
            self.theta[0] = self.theta[1];
            self.len = 1;
        }
        self.time[self.len] = self.current_time;
        self.theta[self.len] = replaced;
        self.len += 1;
        self.current_time = now;
    }

    /// Weights (w_current, w_previous, w_before) of the backward-difference
    /// first and second derivatives at the current sample, exact for
    /// quadratics on any grid: with one sample ω = α = 0, with two a first
    /// difference and α = 0.
    fn weights(&self) -> ([f64; 3], [f64; 3]) {
        let now = self.current_time;
        match self.len {
            0 => ([0.0; 3], [0.0; 3]),
            1 => {
                let h = now - self.time[0];
                ([1.0 / h, -1.0 / h, 0.0], [0.0; 3])
            }
            _ => {
                let h1 = self.time[1] - self.time[0];
                let h2 = now - self.time[1];
                let s = h1 + h2;
                (
                    [(2.0 * h2 + h1) / (h2 * s), -s / (h1 * h2), h2 / (h1 * s)],
                    [2.0 / (h2 * s), -2.0 / (h1 * h2), 2.0 / (h1 * s)],
                )
            }
        }
    }

    /// Why these samples cannot come from a run at FMU time `time` (None:
    /// no bound by the time), if they cannot.
    pub(crate) fn invalid_reason(&self, time: Option<f64>) -> Option<String> {
        if self.len > 2 {
            return Some(format!("{} past θ samples (at most 2)", self.len));
        }
        let used = &self.time[..self.len];
        let unused_clear = self.time[self.len..].iter().all(|t| *t == 0.0)
            && self.theta[self.len..].iter().flatten().all(|v| *v == 0.0);
        let times: Vec<f64> = used.iter().copied().chain([self.current_time]).collect();
        let finite = times.iter().all(|t| t.is_finite())
            && self.theta[..self.len]
                .iter()
                .flatten()
                .all(|v| v.is_finite());
        let increasing = times.windows(2).all(|w| w[0] < w[1]);
        if !(finite && increasing && unused_clear) {
            return Some(format!(
                "θ sample times {used:?} then {:?}: finite, strictly increasing and unused slots zero are required",
                self.current_time
            ));
        }
        match time {
            Some(time) if self.current_time > time => Some(format!(
                "θ sample time {:?} is after the FMU's time {time:?}",
                self.current_time
            )),
            _ => None,
        }
    }
}

/// Why `source` cannot be used by the instance `ctx` stands for, if it
/// cannot: Model Exchange takes ω and α as inputs only, and input
/// derivatives need an importer that can set them (FMI 2.0 Co-Simulation;
/// FMI 3.0 has no such call, and ω and α would silently stay 0).
pub(super) fn source_unavailable(ctx: &Context, source: DerivativeSource) -> Option<String> {
    let item = CHOICES[DERIVATIVE_SOURCE].items[source as usize - 1].0;
    let code = source as i32;
    if ctx.interface == InterfaceType::ModelExchange && source != DerivativeSource::Inputs {
        return Some(format!(
            "derivative_source = {code} ({item}) is available in Co-Simulation only; in Model Exchange omega1, omega2, alpha1, alpha2 are inputs (derivative_source = 1, inputs)"
        ));
    }
    (source == DerivativeSource::InputDerivatives && !ctx.sets_input_derivatives()).then(|| {
        format!(
            "derivative_source = {code} ({item}) takes omega and alpha from input derivatives, which {} cannot set (only FMI 2.0 Co-Simulation has a call for them); give omega1, omega2, alpha1, alpha2 as inputs (derivative_source = 1) or let the FMU difference theta1, theta2 over the communication points (derivative_source = 3)",
            ctx.version.name()
        )
    })
}

impl Knee {
    /// The stored θ1, θ2.
    #[inline]
    pub(super) fn theta(&self) -> [f64; 2] {
        [self.inputs[THETA1], self.inputs[THETA2]]
    }

    /// θ was set at `now`, replacing `replaced`: in the `differentiate` mode a
    /// new sample.
    #[inline]
    pub(super) fn theta_set(&mut self, now: f64, replaced: [f64; 2]) {
        if self.derivative_source == DerivativeSource::Differentiate {
            self.history.record(now, replaced);
        }
    }

    /// The model inputs with ω and α taken from the configured source.
    pub(super) fn effective_inputs(&self) -> Inputs {
        effective_inputs_of(
            self.derivative_source,
            &self.inputs,
            &self.input_derivatives,
            &self.history,
        )
    }

    /// ∂outputs/∂inputs of the current configuration, including the chain
    /// rule through ω and α when they are not inputs.
    pub(super) fn effective_jacobian(&self) -> SMatrix<f64, { Outputs::COUNT }, { Inputs::COUNT }> {
        let x = self.effective_inputs();
        let mut jac = self.params.jacobian(&x);
        match self.derivative_source {
            DerivativeSource::Inputs => {}
            DerivativeSource::InputDerivatives => {
                for (_, omega, alpha) in RATES {
                    jac.column_mut(omega).fill(0.0);
                    jac.column_mut(alpha).fill(0.0);
                }
            }
            DerivativeSource::Differentiate => {
                let (w1, w2) = self.history.weights();
                for (theta, omega, alpha) in RATES {
                    let through = jac.column(omega) * w1[0] + jac.column(alpha) * w2[0];
                    let mut col = jac.column_mut(theta);
                    col += through;
                    jac.column_mut(omega).fill(0.0);
                    jac.column_mut(alpha).fill(0.0);
                }
            }
        }
        jac
    }
}

/// `inputs` with ω and α taken from `source`.
pub(super) fn effective_inputs_of(
    source: DerivativeSource,
    inputs: &[f64; Inputs::COUNT],
    derivatives: &[[f64; 2]; Inputs::COUNT],
    history: &History,
) -> Inputs {
    let mut x = *inputs;
    match source {
        DerivativeSource::Inputs => {}
        DerivativeSource::InputDerivatives => {
            for (theta, omega, alpha) in RATES {
                x[omega] = derivatives[theta][0];
                x[alpha] = derivatives[theta][1];
            }
        }
        DerivativeSource::Differentiate => {
            let (w1, w2) = history.weights();
            let h = history;
            for (k, (theta, omega, alpha)) in RATES.into_iter().enumerate() {
                let previous = if h.len >= 1 {
                    h.theta[h.len - 1][k]
                } else {
                    0.0
                };
                let before = if h.len >= 2 { h.theta[0][k] } else { 0.0 };
                let now = x[theta];
                x[omega] = w1[0] * now + w1[1] * previous + w1[2] * before;
                x[alpha] = w2[0] * now + w2[1] * previous + w2[2] * before;
            }
        }
    }
    Inputs::from_array(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// θ = a + b t + c t² sampled on an uneven grid: ω and α exact at the
    /// newest sample from the third one on.
    #[test]
    fn differences_are_exact_for_quadratics_on_an_uneven_grid() {
        let (a, b, c) = (0.3, -1.2, 2.5);
        let theta = |t: f64| a + b * t + c * t * t;
        let mut history = History::starting_at(0.0);
        let mut current = [theta(0.0), 0.0];
        for t in [0.013, 0.031, 0.04, 0.07] {
            history.record(t, current);
            current = [theta(t), 0.0];
            let mut inputs = [0.0; Inputs::COUNT];
            inputs[THETA1] = current[0];
            let x = effective_inputs_of(
                DerivativeSource::Differentiate,
                &inputs,
                &[[0.0; 2]; Inputs::COUNT],
                &history,
            );
            if history.len == 2 {
                assert!((x.omega1 - (b + 2.0 * c * t)).abs() < 1e-9, "{t}");
                assert!((x.alpha1 - 2.0 * c).abs() < 1e-7, "{t}");
            }
        }
    }

    #[test]
    fn a_value_set_again_at_the_same_time_replaces_the_sample() {
        let mut history = History::starting_at(0.0);
        history.record(0.0, [5.0, 5.0]);
        assert_eq!(history, History::starting_at(0.0));
        history.record(0.1, [1.0, 2.0]);
        history.record(0.1, [9.0, 9.0]);
        assert_eq!(history.len, 1);
        assert_eq!(history.theta[0], [1.0, 2.0]);
        assert_eq!(history.current_time, 0.1);
    }

    #[test]
    fn each_source_where_its_importer_can_feed_it() {
        use DerivativeSource::*;
        use fmi_layer::model::{FmiVersion, Phase};
        let ctx = |interface, version| Context {
            interface,
            version,
            phase: Phase::Instantiated,
            time: 0.0,
            early_return_allowed: false,
            event_mode_used: false,
        };
        for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
            for source in [Inputs, InputDerivatives, Differentiate] {
                let me = source_unavailable(&ctx(InterfaceType::ModelExchange, version), source);
                assert_eq!(me.is_some(), source != Inputs, "{version:?} {source:?}");
                let cs = source_unavailable(&ctx(InterfaceType::CoSimulation, version), source);
                let refused = version == FmiVersion::Fmi3 && source == InputDerivatives;
                assert_eq!(cs.is_some(), refused, "{version:?} {source:?}");
            }
        }
        let why = source_unavailable(
            &ctx(InterfaceType::CoSimulation, FmiVersion::Fmi3),
            InputDerivatives,
        )
        .unwrap();
        assert!(why.contains("FMI 3.0 cannot set"), "{why}");
        assert!(why.contains("derivative_source = 3"), "{why}");
    }
}
