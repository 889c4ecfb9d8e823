//! The knee's Co-Simulation step: the inputs follow their Taylor
//! polynomials (fmi2SetRealInputDerivatives) to the end of the step, where
//! the outputs are computed; a non-finite result discards the step and
//! changes nothing. Also the input and output derivatives of the standard.

use super::access::describe_inputs;
use super::dispatch::INPUT_BLOCK;
use super::variables::{self, DerivativeSource, Storage, VARIABLES};
use super::{Knee, derivative_source};
use fmi_layer::status::{CallResult, Failure, Status};
use knee_model::Inputs;
use knee_model::input_index::{THETA1, THETA2};

/// True when every value is finite; branch-free, so it vectorizes.
#[inline]
fn all_finite<const N: usize>(values: &[f64; N]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// An input that the step would take outside its declared range (β2 below
/// 0, extrapolated by its derivatives): a Discard of the step, which
/// changes nothing. The FMU refuses such a value from fmi2SetReal, so it
/// cannot compute with it either; clamping would compute with another
/// input than the master's without the master asking. fmi2Discard is the
/// standard's answer for a step the slave could not complete: the master
/// may roll back (fmi2SetFMUstate) and take a shorter step, over which the
/// extrapolation stays in range. docs/reliability.md, "Inputs that leave
/// their range over a step".
#[cold]
#[inline(never)]
fn out_of_range(x: &Inputs, h: f64, end: f64) -> Failure {
    let values = x.to_array();
    let i = (0..Inputs::COUNT)
        .find(|&i| !(INPUT_BLOCK.min[i] <= values[i] && values[i] <= INPUT_BLOCK.max[i]))
        .expect("called for inputs outside their ranges");
    let range = VARIABLES[variables::input_value_reference(i) as usize]
        .real()
        .expect("inputs are real")
        .range();
    Failure::discard(format!(
        "{} would be {:?} at the step's end t = {end:?} (extrapolated by its input derivatives over h = {h:?}), outside its range {range}: the step is discarded and nothing changed; roll back and take a shorter step, or set input derivatives that keep it in range",
        Inputs::NAMES[i],
        values[i],
    ))
}

impl Knee {
    #[inline(always)]
    pub(super) fn step(&mut self, h: f64, end: f64) -> CallResult {
        if !self.inputs_move && self.derivative_source == DerivativeSource::Inputs {
            // The common case: inputs constant over the step, ω and α given.
            // Nothing but the outputs changes, so nothing is copied.
            let out = self.evaluate(&Inputs::from_array(self.inputs)).to_array();
            if !all_finite(&out) {
                return Err(self.non_finite_step(&self.effective_inputs()));
            }
            self.outputs.0 = out;
            return Ok(Status::Ok);
        }
        self.step_extrapolating(h, end)
    }

    /// [`Knee::step`] with inputs that move over the step (input
    /// derivatives) or derivatives taken from θ: the step works on copies and
    /// commits only when the outputs at its end are finite. Out of line, so
    /// that the common step's frame stays that of its few instructions
    /// (884 -> 881 instructions per step, benches/instructions.sh).
    #[inline(never)]
    fn step_extrapolating(&mut self, h: f64, end: f64) -> CallResult {
        let mut inputs = self.inputs;
        let mut derivatives = self.input_derivatives;
        for i in 0..Inputs::COUNT {
            let [d1, d2] = derivatives[i];
            if d1 != 0.0 || d2 != 0.0 {
                let value = inputs[i] + h * (d1 + 0.5 * h * d2);
                let rate = d1 + h * d2;
                if !value.is_finite() || !rate.is_finite() {
                    return Err(Failure::discard(format!(
                        "input {} extrapolated over the step is not finite ({value:?})",
                        Inputs::NAMES[i]
                    )));
                }
                inputs[i] = value;
                derivatives[i][0] = rate;
            }
        }
        // The inputs' own polynomials give θ at the step's end: a sample there.
        let mut history = self.history;
        let theta_moved =
            inputs[THETA1] != self.inputs[THETA1] || inputs[THETA2] != self.inputs[THETA2];
        if self.derivative_source == DerivativeSource::Differentiate && theta_moved {
            history.record(end, self.theta());
        }
        let x = derivative_source::effective_inputs_of(
            self.derivative_source,
            &inputs,
            &derivatives,
            &history,
        );
        if !INPUT_BLOCK.accepts(&x.to_array()) {
            return Err(out_of_range(&x, h, end));
        }
        let out = self.evaluate(&x).to_array();
        if !all_finite(&out) {
            return Err(self.non_finite_step(&x));
        }
        self.inputs = inputs;
        self.set_input_derivatives(derivatives);
        self.history = history;
        self.outputs.0 = out;
        Ok(Status::Ok)
    }

    /// The step's outputs are not finite: a Discard naming the output and the inputs.
    #[cold]
    #[inline(never)]
    fn non_finite_step(&self, x: &Inputs) -> Failure {
        let reason = match self.evaluate(x).check_finite() {
            Err(e) => e.to_string(),
            Ok(()) => "an output is not finite".into(),
        };
        Failure::discard(format!("{reason}: {}", describe_inputs(x)))
    }

    /// Stores input derivatives the layer has checked (inputs, orders 1 to
    /// `max_input_derivative_order`, finite values).
    pub(super) fn write_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> CallResult {
        let mut derivatives = self.input_derivatives;
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            if let Storage::Input(i) = VARIABLES[vr as usize].storage {
                derivatives[i][order as usize - 1] = value;
            }
        }
        self.set_input_derivatives(derivatives);
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_layer::instance::InterfaceType;
    use fmi_layer::model::{Context, Model, Phase};
    use knee_model::input_index::{OMEGA1, THETA1};

    /// A knee after initialization in Co-Simulation.
    fn stepping() -> Knee {
        let ctx = Context {
            interface: InterfaceType::CoSimulation,
            version: fmi_layer::model::FmiVersion::Fmi2,
            phase: Phase::Running,
            time: 0.0,
            early_return_allowed: false,
            event_mode_used: false,
        };
        let mut knee = Knee::new();
        knee.exit_initialization(&ctx).unwrap();
        knee
    }

    #[test]
    fn inputs_follow_their_taylor_polynomials_over_the_step() {
        let mut knee = stepping();
        let theta1 = crate::variables::input_value_reference(THETA1);
        knee.write_input_derivatives(&[theta1, theta1], &[1, 2], &[2.0, 4.0])
            .unwrap();
        knee.step(0.5, 0.5).unwrap();
        // θ1 + h θ1' + h² θ1'' / 2 and θ1' + h θ1''
        assert_eq!(knee.inputs[THETA1], 0.5 * 2.0 + 0.125 * 4.0);
        assert_eq!(knee.input_derivatives[THETA1], [2.0 + 0.5 * 4.0, 4.0]);
    }

    #[test]
    fn a_discarded_step_changes_nothing() {
        let mut knee = stepping();
        knee.inputs[THETA1] = 0.5;
        knee.inputs[OMEGA1] = 1e200;
        let before = knee;
        let failure = knee.step(0.1, 0.1).unwrap_err();
        assert_eq!(failure.status, Status::Discard);
        assert!(
            failure.message.contains("omega1 = 1e200"),
            "{}",
            failure.message
        );
        assert_eq!(knee, before);
    }

    #[test]
    fn an_input_extrapolated_out_of_its_range_discards_the_step() {
        use knee_model::input_index::BETA2;
        let mut knee = stepping();
        knee.inputs[BETA2] = 0.3;
        let beta2 = crate::variables::input_value_reference(BETA2);
        knee.write_input_derivatives(&[beta2], &[1], &[-1.0])
            .unwrap();
        let before = knee;
        let failure = knee.step(1.0, 1.0).unwrap_err();
        assert_eq!(failure.status, Status::Discard);
        assert!(
            failure.message.contains("beta2 would be -0.7")
                && failure.message.contains("[0.0, inf]"),
            "{}",
            failure.message
        );
        assert_eq!(knee, before);
        // A step short enough stays in range: to 0.0 exactly.
        knee.step(0.3, 0.3).unwrap();
        assert!(knee.inputs[BETA2].abs() < 1e-15);
    }
}
