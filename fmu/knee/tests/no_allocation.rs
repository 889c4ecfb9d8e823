//! The co-simulation hot path (fmi2SetReal of the inputs, fmi2DoStep,
//! fmi2GetReal of outputs) makes no heap allocation: a counting global
//! allocator sees none during 10 000 steps. It counts on the test's own
//! thread only: the test harness's threads allocate now and then (a first
//! version counted them too, and failed about one run in four).

mod common;

#[path = "../../../tests/support/counting_allocator.rs"]
mod counting;
use transfemoral_knee_fmu::*;

use counting::{allocations, count, reset};

#[test]
fn set_step_get_do_not_allocate() {
    // control: the counter does see an allocation
    count(true);
    let probe = std::hint::black_box(vec![1u8; 16]);
    count(false);
    drop(probe);
    assert!(allocations() > 0);

    let inputs = common::input_vrs();
    let all_outputs: Vec<u32> = (0..transfemoral_knee::Outputs::COUNT)
        .map(transfemoral_knee::variables::output_value_reference)
        .collect();
    // (which inputs, in what order; one call or one per value; how many outputs)
    let shapes: Vec<(Vec<usize>, bool, usize)> = vec![
        ((0..13).collect(), true, 2),
        ((0..11).collect(), true, 2),
        ((0..13).rev().collect(), true, 2),
        (vec![9, 10], true, 2),
        ((0..11).collect(), false, 2),
        ((0..13).collect(), true, all_outputs.len()),
    ];
    for (shape, one_call, n_outputs) in &shapes {
        let vrs: Vec<u32> = shape.iter().map(|&i| inputs[i]).collect();
        let outputs = &all_outputs[..*n_outputs];
        for kind in [1, 0] {
            // SAFETY: valid arguments throughout; the instance is freed at the end.
            unsafe {
                let c = common::instantiate("no-alloc", kind);
                common::initialize(c, &[]);
                let mut values = vec![0.0; vrs.len()];
                let mut out = vec![0.0; outputs.len()];
                let dt = 1e-3;
                reset();
                count(true);
                for k in 0..10_000 {
                    let t = k as f64 * dt;
                    for (v, &i) in values.iter_mut().zip(shape) {
                        // beta2 (input 8) >= 0
                        *v = (t * (i + 1) as f64).sin().abs();
                    }
                    if *one_call {
                        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()), 0);
                    } else {
                        for (vr, v) in vrs.iter().zip(&values) {
                            assert_eq!(fmi2SetReal(c, vr, 1, v), 0);
                        }
                    }
                    if kind == 1 {
                        assert_eq!(fmi2DoStep(c, t, dt, 1), 0);
                    } else {
                        assert_eq!(fmi2SetTime(c, t), 0);
                    }
                    assert_eq!(
                        fmi2GetReal(c, outputs.as_ptr(), outputs.len(), out.as_mut_ptr()),
                        0
                    );
                }
                count(false);
                assert_eq!(
                    allocations(),
                    0,
                    "allocations in the step path (fmuType {kind}, inputs {shape:?}, one call: {one_call}, {n_outputs} outputs)"
                );
                assert!(out.iter().all(|v| v.is_finite()));
                fmi2FreeInstance(c);
            }
        }
    }
}
