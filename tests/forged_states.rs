//! A state read back is accepted only when a run could have made it: each
//! field passes the check of the call that sets it (docs/reliability.md).
//! The legs and the controller take their own payloads through the same
//! rule as the knee: a forged payload (the checksum recomputed by whoever
//! forged it) is refused by `Model::restored`, which fmi2DeSerializeFMUstate
//! and fmi3DeserializeFMUState call.

use transfemoral_knee::controller_fmu::KneeController;
use transfemoral_knee::fmi::instance::{Instance, InterfaceType};
use transfemoral_knee::fmi::model::{Context, FmiVersion, Model, Phase};
use transfemoral_knee::fmi::variables::Storage;
use transfemoral_knee::free_leg_fmu::FreeLegInstance;
use transfemoral_knee::leg_fmu::Leg;

fn ctx(phase: Phase) -> Context {
    Context {
        interface: InterfaceType::CoSimulation,
        version: FmiVersion::Fmi2,
        phase,
        time: 0.0,
        early_return_allowed: false,
        event_mode_used: false,
    }
}

fn index<M: Model>(name: &str) -> Storage {
    M::VARIABLES.by_name(name).expect("a variable").storage
}

/// A model after initialization and a few steps (its own state).
fn running<M: Model>() -> M {
    let mut i: Instance<M> = Instance::new(
        "forged",
        InterfaceType::CoSimulation,
        false,
        Box::new(|_, _, _| {}),
    );
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    for k in 0..5 {
        i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    i.model().clone()
}

macro_rules! assert_refused {
    ($model:expr, $payload:expr, $phase:expr, $words:expr) => {{
        let Err(why) = $model.restored(&$payload, &ctx($phase)) else {
            panic!("a forged state is refused: {}", $words)
        };
        assert!(why.contains($words), "{why}");
    }};
}

#[test]
fn the_legs_refuse_forged_parameters_and_states() {
    fn check<M: Model>(
        payload_of: impl Fn(&M) -> M::Payload,
        set: impl Fn(&mut M::Payload, Storage, f64),
        theta2: Option<usize>,
    ) where
        M::Payload: Copy,
    {
        let model = running::<M>();
        let own = payload_of(&model);
        assert!(
            model.restored(&own, &ctx(Phase::Running)).is_ok(),
            "its own state reads back"
        );
        for (name, value, words) in [
            ("restitution", -0.5, "restitution = -0.5"),
            ("restitution", 1.5, "restitution = 1.5"),
            ("max_substep", 0.0, "max_substep = 0.0"),
            ("max_substep", -1e-3, "max_substep = -0.001"),
            ("m2", -3.5, "m2 = -3.5"),
            ("m2", 0.0, "m2 = 0.0"),
        ] {
            let mut forged = own;
            set(&mut forged, index::<M>(name), value);
            assert_refused!(model, forged, Phase::Running, words);
        }
        // Segments fmi2SetReal takes one by one but initialization refuses
        // together (r2 beyond L2): refused past initialization only.
        let mut forged = own;
        set(&mut forged, index::<M>("r2"), 0.9);
        assert!(model.restored(&forged, &ctx(Phase::Initialization)).is_ok());
        assert_refused!(model, forged, Phase::Running, "r2");
        // The shank beyond either stop, where the states alone say it
        // (both segments free; a thigh set as an input may put the knee
        // past a stop until the next step settles it).
        if let Some(theta2) = theta2 {
            for theta in [0.5, -3.0] {
                let mut forged = own;
                set(&mut forged, Storage::State(theta2), theta);
                assert_refused!(model, forged, Phase::Running, "beyond its stops");
            }
        }
    }
    check::<Leg>(
        |m| m.payload(),
        |p, storage, v| match storage {
            Storage::Parameter(i) => p.parameters[i] = v,
            Storage::State(i) => p.states[i] = v,
            _ => unreachable!(),
        },
        None,
    );
    check::<FreeLegInstance>(
        |m| m.payload(),
        |p, storage, v| match storage {
            Storage::Parameter(i) => p.parameters[i] = v,
            Storage::State(i) => p.states[i] = v,
            _ => unreachable!(),
        },
        Some(1),
    );
}

#[test]
fn the_controller_refuses_forged_parameters_and_phases() {
    let model = running::<KneeController>();
    let own = model.payload();
    assert!(model.restored(&own, &ctx(Phase::Running)).is_ok());
    let Storage::Parameter(stiffness) = index::<KneeController>("stiffness_early_stance") else {
        panic!("a parameter")
    };
    let Storage::Parameter(min_time) = index::<KneeController>("min_phase_time") else {
        panic!("a parameter")
    };
    let mut forged = own;
    forged.parameters[stiffness] = -123.0;
    assert_refused!(
        model,
        forged,
        Phase::Running,
        "stiffness_early_stance = -123.0"
    );
    let mut forged = own;
    forged.parameters[min_time] = -1.0;
    assert_refused!(model, forged, Phase::Running, "min_phase_time = -1.0");
    let mut forged = own;
    forged.initial_phase = 9;
    assert_refused!(model, forged, Phase::Running, "initial_phase = 9");
    let mut forged = own;
    forged.time_in_phase = -5.0;
    assert_refused!(model, forged, Phase::Running, "time_in_phase = -5.0");
    // The phase-based mode's estimate and its held torque.
    type Forge = fn(&mut <KneeController as Model>::Payload);
    let forgeries: [(Forge, &str); 8] = [
        (|p| p.mode = 7, "mode = 7"),
        (|p| p.stride_fraction = 1.5, "stride fraction 1.5"),
        (|p| p.stride_frequency = 40.0, "stride frequency 40.0"),
        (|p| p.gait_phase_index = 4, "gait phase index 4"),
        (|p| p.walking = 2, "walking = 2"),
        (|p| p.loaded = 3, "loaded = 3"),
        (
            |p| p.since_heel_strike = -0.5,
            "time since heel strike -0.5",
        ),
        (|p| p.torque = 1e4, "torque 10000.0 N.m beyond torque_limit"),
    ];
    for (forge, words) in forgeries {
        let mut forged = own;
        forge(&mut forged);
        assert_refused!(model, forged, Phase::Running, words);
    }
}
