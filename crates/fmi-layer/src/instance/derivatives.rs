//! fmi2GetDirectionalDerivative: the model gives ∂unknowns/∂knowns · seed.

use super::{CallResult, Failure, Function, Instance};
use crate::model::Model;

impl<M: Model> Instance<M> {
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seeds: &[f64],
        out: &mut [f64],
    ) -> CallResult {
        let f = Function::GetDirectionalDerivative;
        if !M::CAPABILITIES.provides_directional_derivative {
            return Err(Failure::error(
                "this FMU provides no directional derivatives (providesDirectionalDerivative is false)",
            )
            .in_call(f));
        }
        let ctx = &self.ctx;
        self.model
            .directional_derivative(ctx, unknowns, knowns, seeds, out)
            .map_err(|e| e.in_call(f).as_returned_by(f, ctx.interface))
    }
}

#[cfg(test)]
mod tests {
    use super::super::InterfaceType;
    use super::super::test_model::instance;

    #[test]
    fn directional_derivatives_come_from_the_model() {
        let (mut i, _) = instance(InterfaceType::ModelExchange);
        let mut out = [0.0];
        i.get_directional_derivative(&[1], &[0], &[0.5], &mut out)
            .unwrap();
        assert_eq!(out, [1.0]);
    }
}
