//! Directional derivatives of the knee: ∂outputs/∂inputs (with the chain
//! rule of the derivative source), and in Initialization Mode also
//! ∂outputs/∂parameters, as the InitialUnknowns of the model description
//! declare.

use super::Knee;
use super::access::{describe, variable};
use super::variables::{self, Storage};
use fmi_layer::model::{Context, Phase};
use fmi_layer::status::{CallResult, Failure, Status};

/// A column of the derivative: an input or a real parameter.
#[derive(Clone, Copy)]
enum Known {
    Input(usize),
    Parameter(usize),
}

impl Knee {
    pub(super) fn derivative(
        &mut self,
        ctx: &Context,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> CallResult {
        let initializing = ctx.phase == Phase::Initialization;
        let mut rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            match variable(vr)?.storage {
                Storage::Output(i) => rows.push(i),
                _ => {
                    return Err(Failure::error(format!(
                        "unknown {} is not an output; directional derivatives are of outputs with respect to inputs",
                        describe(vr)
                    )));
                }
            }
        }
        let mut columns = Vec::with_capacity(knowns.len());
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = variable(vr)?;
            match v.storage {
                Storage::Input(j) => columns.push(Known::Input(j)),
                Storage::Parameter(j) if initializing => columns.push(Known::Parameter(j)),
                Storage::Parameter(_) => {
                    return Err(Failure::error(format!(
                        "known {} is a parameter: parameters are fixed after initialization, so derivatives with respect to them are given in Initialization Mode only; the knowns now are the inputs",
                        describe(vr)
                    )));
                }
                _ => {
                    return Err(Failure::error(format!(
                        "known {} is not a Real input{}: directional derivatives are with respect to Real inputs{}",
                        describe(vr),
                        if initializing { " or parameter" } else { "" },
                        if initializing { " and parameters" } else { "" },
                    )));
                }
            }
            if !dv.is_finite() {
                return Err(Failure::error(format!(
                    "seed for {} is {dv}: it must be finite",
                    describe(vr)
                )));
            }
        }
        if initializing {
            self.refresh_params_for_initialization()?;
        }
        let jac = self.effective_jacobian();
        let parameter_jac = columns
            .iter()
            .any(|c| matches!(c, Known::Parameter(_)))
            .then(|| self.params.parameter_jacobian(&self.effective_inputs()));
        let mut finite = true;
        for (k, &i) in rows.iter().enumerate() {
            let d: f64 = columns
                .iter()
                .zip(dv_known)
                .map(|(&column, dv)| match (column, &parameter_jac) {
                    (Known::Input(j), _) => jac[(i, j)] * dv,
                    (Known::Parameter(j), Some(p)) => p[(i, j)] * dv,
                    (Known::Parameter(_), None) => {
                        unreachable!("computed when a parameter is known")
                    }
                })
                .sum();
            dv_unknown[k] = d;
            finite &= d.is_finite();
        }
        if !finite {
            let names: Vec<u32> = rows
                .iter()
                .map(|&i| variables::output_value_reference(i))
                .collect();
            return Err(self.non_finite_read("the derivative of ", &names, dv_unknown));
        }
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::KneeVariable;
    use fmi_layer::instance::InterfaceType;
    use fmi_layer::model::Model;

    fn vr(name: &str) -> u32 {
        variables::by_name(name).unwrap().value_reference()
    }

    #[test]
    fn derivatives_with_closed_forms() {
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
        knee.inputs[knee_model::input_index::OMEGA2] = 1.5;
        let mut out = [0.0; 2];
        // knee_angle = θ1 − θ2; tau2_friction = β2 ω2 (paper model)
        knee.derivative(
            &ctx,
            &[vr("knee_angle"), vr("tau2_friction")],
            &[vr("theta1"), vr("beta2")],
            &[1.0, 2.0],
            &mut out,
        )
        .unwrap();
        assert_eq!(out, [1.0, 2.0 * 1.5]);
        // parameters only in Initialization Mode
        let failure = knee
            .derivative(&ctx, &[vr("tau2")], &[vr("m2")], &[1.0], &mut out[..1])
            .unwrap_err();
        assert!(failure.message.contains("Initialization Mode only"));
        let init = Context {
            phase: Phase::Initialization,
            ..ctx
        };
        knee.derivative(&init, &[vr("tau2_grf")], &[vr("L2")], &[1.0], &mut out[..1])
            .unwrap();
        // tau2_grf = −L2 (F1 cos θ2 + F2 sin θ2) with F1 = F2 = 0
        assert_eq!(out[0], 0.0);
    }

    /// An overflowing derivative is a Warning in both interfaces: FMI 2.0.4
    /// section 2.1.3 does not list fmi2GetDirectionalDerivative among the
    /// functions that may return fmi2Discard. fmi2GetReal in Model Exchange
    /// may, and does. (The model says Discard, outside its domain; the layer
    /// returns what each function may: through an instance.)
    #[test]
    fn an_overflowing_derivative_is_a_warning_in_either_interface() {
        use fmi_layer::instance::Instance;
        for interface in [InterfaceType::ModelExchange, InterfaceType::CoSimulation] {
            let mut i = Instance::<Knee>::new("test", interface, false, Box::new(|_, _, _| {}));
            i.setup_experiment(None, 0.0, None).unwrap();
            i.enter_initialization_mode().unwrap();
            i.exit_initialization_mode().unwrap();
            i.set_real(&[vr("theta1"), vr("omega1")], &[0.5, 1e200])
                .unwrap();
            let mut out = [0.0];
            let failure = i
                .get_directional_derivative(&[vr("tau2")], &[vr("omega1")], &[1e300], &mut out)
                .unwrap_err();
            assert_eq!(failure.status, Status::Warning, "{interface:?}");
            assert!(
                failure.message.contains("not finite"),
                "{}",
                failure.message
            );
            let mut value = [0.0];
            let read = i.get_real(&[vr("tau2")], &mut value).unwrap_err();
            let expected = match interface {
                InterfaceType::ModelExchange => Status::Discard,
                InterfaceType::CoSimulation => Status::Warning,
            };
            assert_eq!(read.status, expected);
        }
    }
}
