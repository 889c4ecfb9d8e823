//! Many instances in many threads at once give exactly the results of
//! sequential runs: instances share no mutable state.

use std::ffi::CString;
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::variables::{self, by_name};

/// A Co-Simulation run of `steps` steps whose inputs depend on `seed`;
/// returns every tau2 and tau_hip bit pattern.
fn run(seed: u64, steps: usize) -> Vec<u64> {
    let name = CString::new(format!("thread-{seed}")).unwrap();
    let guid = CString::new(variables::guid()).unwrap();
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let inputs: Vec<u32> = transfemoral_knee::Inputs::NAMES
        .iter()
        .map(|n| by_name(n).unwrap().value_reference())
        .collect();
    let outputs = [
        by_name("tau2").unwrap().value_reference(),
        by_name("tau_hip").unwrap().value_reference(),
    ];
    let source = by_name("derivative_source").unwrap().value_reference();
    let mut result = Vec::with_capacity(2 * steps);
    // SAFETY: valid arguments throughout; the instance is freed at the end.
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        // odd seeds differentiate θ: the history is per instance
        assert_eq!(
            fmi2SetInteger(c, &source, 1, &(1 + 2 * (seed % 2) as i32)),
            0
        );
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        let dt = 0.01;
        let mut x = [0.0; 11];
        let mut y = [0.0; 2];
        for k in 0..steps {
            let t = k as f64 * dt;
            for (i, v) in x.iter_mut().enumerate() {
                *v = ((seed as f64 + 1.0) * 0.37 * (i + 1) as f64 * t).sin();
            }
            x[8] = x[8].abs();
            assert_eq!(fmi2SetReal(c, inputs.as_ptr(), 11, x.as_ptr()), 0);
            assert_eq!(fmi2GetReal(c, outputs.as_ptr(), 2, y.as_mut_ptr()), 0);
            result.extend(y.iter().map(|v| v.to_bits()));
            assert_eq!(fmi2DoStep(c, t, dt, 1), 0);
        }
        fmi2FreeInstance(c);
    }
    result
}

#[test]
fn parallel_runs_equal_sequential_runs() {
    let seeds: Vec<u64> = (0..32).collect();
    let sequential: Vec<Vec<u64>> = seeds.iter().map(|&s| run(s, 2000)).collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .iter()
            .map(|&s| scope.spawn(move || run(s, 2000)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
    // and the runs differ from each other (the comparison is not vacuous)
    assert_ne!(sequential[0], sequential[2]);
    assert_ne!(sequential[0], sequential[1]);
}
