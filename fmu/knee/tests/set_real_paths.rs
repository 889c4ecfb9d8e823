//! fmi2SetReal has a fast path for the usual call (all inputs, in their
//! order) beside the general one. Both must behave as the variable table
//! says: a call is accepted only when every value is finite and within its
//! variable's bounds, and a rejected call names the first offending variable
//! and changes nothing. The oracle below reads the bounds from the public
//! variable table; the two paths are also compared with each other.

mod common;

use proptest::prelude::*;
use std::sync::{Arc, Mutex};
use transfemoral_knee::Inputs;
use transfemoral_knee::fmi::instance::{InterfaceType, Status};
use transfemoral_knee::knee_fmu::Knee;

type Instance = transfemoral_knee::fmi::instance::Instance<Knee>;
use transfemoral_knee::variables;

/// An instance whose log lines are collected.
fn instance(phase: u8) -> (Instance, Arc<Mutex<Vec<String>>>) {
    let log = Arc::new(Mutex::new(Vec::new()));
    let sink = log.clone();
    let mut inst = Instance::new(
        "paths",
        InterfaceType::CoSimulation,
        false,
        Box::new(move |_status, _category, message| sink.lock().unwrap().push(message.into())),
    );
    if phase >= 1 {
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
    }
    if phase >= 2 {
        inst.exit_initialization_mode().unwrap();
    }
    (inst, log)
}

/// Whether the variable table accepts `value` for input `i`.
fn table_accepts(i: usize, value: f64) -> bool {
    let v = variables::by_name(Inputs::NAMES[i]).unwrap();
    let r = v.real().unwrap();
    value.is_finite() && r.min.is_none_or(|m| value >= m) && r.max.is_none_or(|m| value <= m)
}

fn serialized(inst: &Instance) -> Vec<u8> {
    inst.serialize(&inst.get_fmu_state())
}

fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        12 => -3.0..3.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(-1.0), // below beta2's minimum
        1 => Just(1e300),
        1 => Just(f64::MAX),
        1 => Just(-0.0),
    ]
}

proptest! {
    #![proptest_config(common::proptest_config(20_000))]

    #[test]
    fn all_inputs_at_once_follow_the_variable_table(
        phase in 0u8..3,
        values in prop::array::uniform13(any_value()),
        keys in prop::array::uniform13(any::<u32>()),
    ) {
        let vrs = common::input_vrs();
        // The same assignment in input order (the fast path) and in a random
        // order (the general path).
        let mut order: Vec<usize> = (0..Inputs::COUNT).collect();
        order.sort_by_key(|&i| keys[i]);
        let permuted_vrs: Vec<u32> = order.iter().map(|&i| vrs[i]).collect();
        let permuted_values: Vec<f64> = order.iter().map(|&i| values[i]).collect();

        let (mut fast, fast_log) = instance(phase);
        let (mut general, general_log) = instance(phase);
        let before = serialized(&fast);
        let fast_result = fast.set_real(&vrs, &values);
        let general_result = general.set_real(&permuted_vrs, &permuted_values);

        let valid = (0..Inputs::COUNT).all(|i| table_accepts(i, values[i]));
        if valid {
            prop_assert_eq!(fast_result, Ok(Status::Ok));
            prop_assert_eq!(general_result, Ok(Status::Ok));
            let mut back = [0.0; Inputs::COUNT];
            fast.get_real(&vrs, &mut back).unwrap();
            for i in 0..Inputs::COUNT {
                prop_assert_eq!(back[i].to_bits(), values[i].to_bits(), "{}", Inputs::NAMES[i]);
            }
        } else {
            let fast_failure = fast_result.unwrap_err();
            let general_failure = general_result.unwrap_err();
            prop_assert_eq!(fast_failure.status, Status::Error);
            prop_assert_eq!(general_failure.status, Status::Error);
            // Each names the first value it rejects, in the order of its call.
            let first_bad = (0..Inputs::COUNT).find(|&i| !table_accepts(i, values[i])).unwrap();
            let first_bad_permuted = order.iter().copied().find(|&i| !table_accepts(i, values[i])).unwrap();
            let named = |message: &str, i: usize| message.contains(&format!("{} = ", Inputs::NAMES[i]));
            prop_assert!(named(&fast_failure.message, first_bad), "{}", fast_failure.message);
            prop_assert!(named(&general_failure.message, first_bad_permuted), "{}", general_failure.message);
            prop_assert_eq!(serialized(&fast), before.clone(), "a rejected call changed the instance");
        }
        // Both paths leave the same instance behind.
        prop_assert_eq!(serialized(&fast), serialized(&general));
        // Set calls log nothing themselves: the FFI layer logs failures.
        prop_assert!(fast_log.lock().unwrap().is_empty());
        prop_assert!(general_log.lock().unwrap().is_empty());
    }

    /// Eleven value references that are not exactly the inputs in order
    /// (a parameter or an output among them) take the general path and are
    /// judged per variable.
    #[test]
    fn eleven_values_that_are_not_the_inputs(
        phase in 0u8..3,
        slot in 0usize..Inputs::COUNT,
        other in prop_oneof![Just("m2"), Just("tau2"), Just("friction_model"), Just("theta1")],
        value in 0.5..2.0f64,
    ) {
        let mut vrs = common::input_vrs();
        vrs[slot] = common::vr(other);
        let values = [value; Inputs::COUNT];
        let (mut inst, _) = instance(phase);
        let before = serialized(&inst);
        let result = inst.set_real(&vrs, &values);
        let expect_ok = match other {
            "m2" => phase < 2, // a fixed parameter: until initialization ends
            "theta1" => true,  // θ1 twice: the later value wins
            _ => false,        // an output, an enumeration
        };
        prop_assert_eq!(result.is_ok(), expect_ok, "{:?}", result);
        if !expect_ok {
            prop_assert_eq!(serialized(&inst), before);
        } else {
            let mut back = [0.0];
            inst.get_real(&[common::vr(other)], &mut back).unwrap();
            prop_assert_eq!(back[0], value);
        }
    }
}

/// Values for steps: mostly in the model's domain (so that steps succeed),
/// some that fmi2SetReal refuses.
fn step_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        20 => -3.0..3.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1.0), // below beta2's minimum
        1 => Just(-0.0),
    ]
}

/// The library's outputs in [`variables`] order of the outputs' value
/// references, at `x` with the default parameters.
fn library_outputs(x: &[f64; Inputs::COUNT]) -> Vec<u64> {
    transfemoral_knee::Params::default()
        .evaluate_unchecked(&Inputs::from_array(*x))
        .to_array()
        .iter()
        .map(|v| v.to_bits())
        .collect()
}

proptest! {
    #![proptest_config(common::proptest_config(3_000))]

    /// Any call shape a master may use, repeated step after step as masters
    /// do (so that the remembered shape is used): any subset of the inputs,
    /// in any order, with repeats, in one call or in one call per value, in
    /// Co-Simulation and in Model Exchange. Every step's outputs equal the
    /// library's at the inputs an oracle keeps from the variable table's
    /// rules (an accepted call stores its values, the last of a repeated
    /// one winning; a rejected call stores nothing and changes nothing).
    #[test]
    fn every_call_shape_gives_the_library_outputs(
        model_exchange in any::<bool>(),
        one_call in any::<bool>(),
        shape in prop::collection::vec(0usize..Inputs::COUNT, 0..16),
        steps in prop::collection::vec(prop::collection::vec(step_value(), 16), 1..6),
    ) {
        let interface = if model_exchange { InterfaceType::ModelExchange } else { InterfaceType::CoSimulation };
        let mut inst = Instance::new("shapes", interface, false, Box::new(|_, _, _| {}));
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        if model_exchange {
            inst.enter_continuous_time_mode().unwrap();
        }
        let input_vrs = common::input_vrs();
        let output_vrs: Vec<u32> = (0..transfemoral_knee::Outputs::COUNT)
            .map(variables::output_value_reference)
            .collect();
        let vrs: Vec<u32> = shape.iter().map(|&i| input_vrs[i]).collect();
        let mut expected = [0.0; Inputs::COUNT];
        inst.get_real(&input_vrs, &mut expected).unwrap();
        let (mut t, h) = (0.0, 1e-3);
        for values in &steps {
            let values = &values[..shape.len()];
            let calls: Vec<(&[u32], &[f64])> = if one_call {
                vec![(&vrs, values)]
            } else {
                vrs.chunks(1).zip(values.chunks(1)).collect()
            };
            for (call_vrs, call_values) in calls {
                let accepted = call_values.iter().zip(call_vrs).all(|(&v, vr)| {
                    table_accepts(input_vrs.iter().position(|x| x == vr).unwrap(), v)
                });
                let state = serialized(&inst);
                let result = inst.set_real(call_vrs, call_values);
                prop_assert_eq!(result.is_ok(), accepted, "{:?} = {:?}: {:?}", call_vrs, call_values, result);
                if accepted {
                    for (vr, &v) in call_vrs.iter().zip(call_values) {
                        expected[input_vrs.iter().position(|x| x == vr).unwrap()] = v;
                    }
                } else {
                    prop_assert_eq!(serialized(&inst), state, "a rejected call changed the instance");
                }
            }
            if model_exchange {
                t += h;
                inst.set_time(t).unwrap();
            } else {
                inst.do_step(t, h).unwrap();
                t += h;
            }
            let mut outputs = vec![0.0; output_vrs.len()];
            inst.get_real(&output_vrs, &mut outputs).unwrap();
            let got: Vec<u64> = outputs.iter().map(|v| v.to_bits()).collect();
            prop_assert_eq!(got, library_outputs(&expected));
            let mut stored = [0.0; Inputs::COUNT];
            inst.get_real(&input_vrs, &mut stored).unwrap();
            prop_assert_eq!(stored.map(f64::to_bits), expected.map(f64::to_bits));
        }
    }
}
