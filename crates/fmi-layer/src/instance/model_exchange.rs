//! Model Exchange (FMI 2.0 chapter 3): the time, the event and
//! continuous-time modes, the continuous states and their derivatives, the
//! event indicators and event handling, for any model: the array sizes are
//! checked against the numbers the model declares (0 for a model without
//! states, whose arrays must then be empty), the values the importer sets
//! for finiteness, and the model is asked only with arrays of its sizes.

use super::{CallResult, Failure, Function, Instance, ModelState, Status};
use crate::model::{EventUpdate, Model};

/// The arrays of Model Exchange whose size the model declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Array {
    /// The continuous states, their derivatives and nominals (`nx`).
    States,
    /// The event indicators (`ni`).
    EventIndicators,
}

impl<M: Model> Instance<M> {
    /// Any finite time is accepted, also past the stop time: integrators
    /// step past the end and interpolate back (CVode in FMPy's default run
    /// does), and the FMI community reads the stop time as a promise of the
    /// master, not a limit the FMU enforces on the time
    /// (modelica/fmi-standard#575, modelica/fmi-cross-check#64). A
    /// Co-Simulation step past it stays an error (`co_simulation.rs`).
    pub fn set_time(&mut self, time: f64) -> CallResult {
        if !time.is_finite() {
            return Err(Failure::error(format!(
                "fmi2SetTime: time = {time} must be finite"
            )));
        }
        self.ctx.time = time;
        self.outputs_changed();
        Ok(Status::Ok)
    }

    pub fn enter_event_mode(&mut self) -> CallResult {
        self.set_state(ModelState::EventMode);
        Ok(Status::Ok)
    }

    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.set_state(ModelState::ContinuousTimeMode);
        Ok(Status::Ok)
    }

    /// The size the model declares of a state array or of the event
    /// indicators (fmi3GetNumberOfContinuousStates,
    /// fmi3GetNumberOfEventIndicators).
    pub fn number_of(&self, array: Array) -> usize {
        match array {
            Array::States => M::CONTINUOUS_STATES,
            Array::EventIndicators => M::EVENT_INDICATORS,
        }
    }

    /// Checks that a state array (`nx`) or the event-indicator array (`ni`)
    /// has the size the model declares.
    #[inline]
    pub fn check_size(&self, f: Function, array: Array, n: usize) -> CallResult {
        let expected = self.number_of(array);
        if n == expected {
            return Ok(Status::Ok);
        }
        Err(Self::wrong_size(f, array, n, expected))
    }

    /// The refusal of [`Self::check_size`], apart: the check runs in every
    /// call of an integrator's right-hand side, the words only when a size
    /// is wrong.
    #[cold]
    #[inline(never)]
    fn wrong_size(f: Function, array: Array, n: usize, expected: usize) -> Failure {
        let (what, declared) = match array {
            Array::States => ("nx", format!("{} <Derivatives>", M::CONTINUOUS_STATES)),
            Array::EventIndicators => (
                "ni",
                format!("numberOfEventIndicators = {}", M::EVENT_INDICATORS),
            ),
        };
        Failure::error(if M::CONTINUOUS_STATES == 0 && M::EVENT_INDICATORS == 0 {
            format!(
                "{}: {what} = {n}, but this FMU has no continuous states and no event indicators (numberOfEventIndicators = 0): pass 0",
                f.name()
            )
        } else {
            format!(
                "{}: {what} = {n}, but this FMU has {expected} ({declared} in its modelDescription.xml): pass {expected}",
                f.name()
            )
        })
    }

    /// fmi2GetContinuousStates.
    pub fn get_continuous_states(&self, x: &mut [f64]) -> CallResult {
        self.check_size(Function::GetContinuousStates, Array::States, x.len())?;
        self.model.continuous_states(x);
        Ok(Status::Ok)
    }

    /// fmi2SetContinuousStates: every value finite, or nothing is set.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        let f = Function::SetContinuousStates;
        self.check_size(f, Array::States, x.len())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "{}: x[{i}] = {:?} rejected: the states must be finite; nothing was set",
                f.name(),
                x[i]
            )));
        }
        self.model
            .set_continuous_states(&self.ctx, x)
            .map_err(|e| e.in_call(f))?;
        self.outputs_changed();
        Ok(Status::Ok)
    }

    /// fmi2GetDerivatives.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> CallResult {
        let f = Function::GetDerivatives;
        self.check_size(f, Array::States, dx.len())?;
        let ctx = &self.ctx;
        self.model
            .derivatives(ctx, dx)
            .map_err(|e| e.in_call(f).as_returned_by(f, ctx.interface))?;
        Ok(Status::Ok)
    }

    /// fmi2GetNominalsOfContinuousStates.
    pub fn get_nominals(&self, nominals: &mut [f64]) -> CallResult {
        self.check_size(
            Function::GetNominalsOfContinuousStates,
            Array::States,
            nominals.len(),
        )?;
        self.model.nominals(nominals);
        Ok(Status::Ok)
    }

    /// fmi2GetEventIndicators.
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> CallResult {
        let f = Function::GetEventIndicators;
        self.check_size(f, Array::EventIndicators, z.len())?;
        let ctx = &self.ctx;
        self.model
            .event_indicators(ctx, z)
            .map_err(|e| e.in_call(f).as_returned_by(f, ctx.interface))?;
        Ok(Status::Ok)
    }

    /// fmi2NewDiscreteStates: the model handles the event.
    pub fn new_discrete_states(&mut self) -> CallResult<EventUpdate> {
        let f = Function::NewDiscreteStates;
        let update = self
            .model
            .update_discrete_states(&self.ctx)
            .map_err(|e| e.in_call(f))?;
        self.outputs_changed();
        Ok(update)
    }

    /// fmi2CompletedIntegratorStep: whether to enter event mode (a step
    /// event of the model); the simulation never asks to terminate here.
    pub fn completed_integrator_step(&mut self) -> CallResult<bool> {
        let f = Function::CompletedIntegratorStep;
        self.model
            .completed_integrator_step(&self.ctx)
            .map_err(|e| e.in_call(f))
    }
}

#[cfg(test)]
mod tests {
    use super::super::InterfaceType;
    use super::super::test_model::instance;
    use super::*;

    #[test]
    fn set_time_refuses_non_finite_times_only_and_goes_past_the_stop_time() {
        let (mut i, _) = instance(InterfaceType::ModelExchange);
        i.setup_experiment(None, 0.0, Some(1.0)).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.set_time(0.5).unwrap();
        assert!(i.set_time(f64::NAN).is_err());
        assert!(i.set_time(f64::INFINITY).is_err());
        assert_eq!(i.time(), 0.5);
        // CVode's last internal step ends past the stop time.
        i.set_time(1.0 + 2e-3).unwrap();
        assert_eq!(i.time(), 1.0 + 2e-3);
        // ... and that state serializes and reads back.
        let saved = i.get_fmu_state();
        assert_eq!(i.deserialize(&i.serialize(&saved)).unwrap(), saved);
        i.set_time(1.0).unwrap();
        assert_eq!(i.time(), 1.0);
        i.enter_continuous_time_mode().unwrap();
        assert_eq!(i.state(), ModelState::ContinuousTimeMode);
        assert!(
            i.check_size(Function::GetDerivatives, Array::States, 1)
                .is_err()
        );
        i.check_size(Function::GetDerivatives, Array::States, 0)
            .unwrap();
    }

    use super::super::test_ball::{Ball, G, ball};

    fn initialized() -> Instance<Ball> {
        let mut i = ball();
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.enter_continuous_time_mode().unwrap();
        i
    }

    #[test]
    fn the_state_counts_come_from_the_table_and_the_sizes_are_checked() {
        assert_eq!(Ball::CONTINUOUS_STATES, 2);
        assert_eq!(
            Ball::VARIABLES.derivatives().collect::<Vec<_>>(),
            [(1, 0), (2, 1)]
        );
        let mut i = initialized();
        let mut x = [0.0; 3];
        let message = i.get_continuous_states(&mut x).unwrap_err().message;
        assert!(
            message.contains(
                "nx = 3, but this FMU has 2 (2 <Derivatives> in its modelDescription.xml): pass 2"
            ),
            "{message}"
        );
        let message = i.get_event_indicators(&mut []).unwrap_err().message;
        assert!(message.contains("ni = 0, but this FMU has 1"), "{message}");
        i.get_continuous_states(&mut x[..2]).unwrap();
        assert_eq!(x[..2], [1.0, 0.0]);
        let mut nominals = [0.0; 2];
        i.get_nominals(&mut nominals).unwrap();
        assert_eq!(nominals, [1.0, 1.0]);
    }

    #[test]
    fn non_finite_states_are_refused_and_nothing_is_set() {
        let mut i = initialized();
        let failure = i.set_continuous_states(&[0.5, f64::NAN]).unwrap_err();
        assert_eq!(failure.status, Status::Error);
        assert!(
            failure.message.contains("x[1] = NaN rejected"),
            "{}",
            failure.message
        );
        assert_eq!((i.model().h, i.model().v), (1.0, 0.0));
    }

    #[test]
    fn a_state_output_takes_its_start_before_initialization_ends_only() {
        let mut i = ball();
        i.set_real(&[0], &[2.0]).unwrap();
        assert_eq!(i.model().h, 2.0);
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        let message = i.set_real(&[0], &[3.0]).unwrap_err().message;
        assert!(message.contains("h is a continuous state"), "{message}");
        assert!(message.contains("fmi2SetContinuousStates"), "{message}");
        assert!(i.set_real(&[2], &[0.0]).is_err(), "a derivative is not set");
    }

    #[test]
    fn a_derivative_outside_the_domain_is_a_discard_in_model_exchange() {
        let mut i = initialized();
        i.set_continuous_states(&[-2.0, 0.0]).unwrap();
        let failure = i.get_derivatives(&mut [0.0; 2]).unwrap_err();
        assert_eq!(failure.status, Status::Discard);
        assert!(failure.message.starts_with("fmi2GetDerivatives: "));
    }

    /// A master's loop (explicit Euler, the event located by bisection on
    /// the indicator's sign) against the bounce time sqrt(2 h0 / g) and
    /// the velocity after it, -e times the velocity before.
    #[test]
    fn a_model_exchange_loop_finds_the_bounce_and_the_event_reverses_the_velocity() {
        let mut i = initialized();
        let (mut t, h) = (0.0, 1e-4);
        let mut x = [0.0; 2];
        let mut dx = [0.0; 2];
        let mut z = [0.0];
        i.get_continuous_states(&mut x).unwrap();
        loop {
            i.get_derivatives(&mut dx).unwrap();
            let next = [x[0] + h * dx[0], x[1] + h * dx[1]];
            i.set_time(t + h).unwrap();
            i.set_continuous_states(&next).unwrap();
            i.get_event_indicators(&mut z).unwrap();
            t += h;
            x = next;
            if z[0] <= 0.0 {
                break;
            }
        }
        let exact = (2.0 / G).sqrt();
        assert!((t - exact).abs() < 2.0 * h, "{t} against {exact}");
        let before = x[1];
        i.enter_event_mode().unwrap();
        let update = i.new_discrete_states().unwrap();
        assert!(update.states_changed && !update.new_discrete_states_needed);
        assert_eq!(update.next_event_time, None);
        i.get_continuous_states(&mut x).unwrap();
        assert_eq!(x[1], -0.5 * before);
        assert_eq!(i.model().bounces, 1);
        // A second round at the same time changes nothing (moving up).
        assert!(!i.new_discrete_states().unwrap().states_changed);
        assert!(!i.completed_integrator_step().unwrap());
    }

    #[test]
    fn the_states_are_in_the_fmu_state_and_its_serialization() {
        let mut i = initialized();
        i.set_continuous_states(&[0.25, -1.5]).unwrap();
        let saved = i.get_fmu_state();
        let bytes = i.serialize(&saved);
        i.set_continuous_states(&[0.75, 2.0]).unwrap();
        i.set_fmu_state(&i.deserialize(&bytes).unwrap()).unwrap();
        let mut x = [0.0; 2];
        i.get_continuous_states(&mut x).unwrap();
        assert_eq!(x, [0.25, -1.5]);
    }
}
