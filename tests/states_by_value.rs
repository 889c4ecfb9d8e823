//! fmi2SetReal of a continuous-time state in Continuous-Time Mode: FMI
//! 2.0.4 section 3.2.3 allows it (condition 5 of the table, as 2.0.1
//! clarified it), and it sets the state as fmi2SetContinuousStates does.
//! FMI 3.0.1 allows fmi3SetFloat64 there for continuous inputs only, and
//! neither version lets a state be set by value in Event Mode or after a
//! Co-Simulation step.

use transfemoral_knee::fmi::instance::{FmiVersion, Instance, InterfaceType, ModelState};
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::free_leg_fmu::FreeLegInstance;
use transfemoral_knee::leg_fmu::Leg;

fn vr<M: Model>(name: &str) -> u32 {
    M::VARIABLES.value_reference(M::VARIABLES.by_name(name).expect("a variable"))
}

fn in_continuous_time<M: Model>(version: FmiVersion) -> Instance<M> {
    let mut i: Instance<M> = Instance::new(
        "states",
        InterfaceType::ModelExchange,
        false,
        Box::new(|_, _, _| {}),
    )
    .in_version(version);
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.new_discrete_states().unwrap();
    i.enter_continuous_time_mode().unwrap();
    assert_eq!(i.state(), ModelState::ContinuousTimeMode);
    i
}

fn check<M: Model>(states: usize, theta2_index: usize) {
    let theta2 = vr::<M>("theta2");
    // FMI 2.0: set as fmi2SetContinuousStates would, read back both ways.
    let mut i = in_continuous_time::<M>(FmiVersion::Fmi2);
    i.set_real(&[theta2], &[-0.25]).unwrap();
    let mut x = vec![0.0; states];
    i.get_continuous_states(&mut x).unwrap();
    assert_eq!(x[theta2_index], -0.25);
    let mut value = [0.0];
    i.get_real(&[theta2], &mut value).unwrap();
    assert_eq!(value, [-0.25]);
    // Still finite values only, and still not in Event Mode.
    assert!(i.set_real(&[theta2], &[f64::NAN]).is_err());
    i.enter_event_mode().unwrap();
    let refused = i.set_real(&[theta2], &[-0.3]).unwrap_err();
    assert!(refused.message.contains("theta2"), "{}", refused.message);
    // FMI 3.0: refused in Continuous-Time Mode, the state kept.
    let mut i = in_continuous_time::<M>(FmiVersion::Fmi3);
    let before = {
        let mut x = vec![0.0; states];
        i.get_continuous_states(&mut x).unwrap();
        x
    };
    assert!(i.set_real(&[theta2], &[-0.25]).is_err());
    let mut x = vec![0.0; states];
    i.get_continuous_states(&mut x).unwrap();
    assert_eq!(x, before);
}

#[test]
fn fmi2_sets_the_legs_states_by_value_in_continuous_time_mode() {
    check::<Leg>(2, 0);
    check::<FreeLegInstance>(4, 1);
}
