//! Model Exchange (FMI 2.0 chapter 3): the time, the event and
//! continuous-time modes. The FMI layer supports models without continuous
//! states and event indicators: their arrays must be empty.

use super::{CallResult, Failure, Function, Instance, ModelState, Status};
use crate::fmi::model::Model;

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

    /// Checks that a state or event-indicator array has the FMU's size, 0.
    pub fn check_no_states(&self, f: Function, what: &str, n: usize) -> CallResult {
        if n != 0 {
            return Err(Failure::error(format!(
                "{}: {what} = {n}, but this FMU has no continuous states and no event indicators (numberOfEventIndicators = 0): pass 0",
                f.name()
            )));
        }
        Ok(Status::Ok)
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
            i.check_no_states(Function::GetDerivatives, "nx", 1)
                .is_err()
        );
        i.check_no_states(Function::GetDerivatives, "nx", 0)
            .unwrap();
    }
}
