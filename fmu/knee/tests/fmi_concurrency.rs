//! Many instances in many threads at once give exactly the results of
//! sequential runs: instances share no mutable state.

mod common;

use transfemoral_knee_fmu::*;

/// A Co-Simulation run of `steps` steps whose inputs depend on `seed`;
/// returns every tau2 and tau_hip bit pattern.
fn run(seed: u64, steps: usize) -> Vec<u64> {
    let inputs = common::input_vrs();
    let outputs = [common::vr("tau2"), common::vr("tau_hip")];
    // odd seeds differentiate θ: the history is per instance
    let source = (common::vr("derivative_source"), 1 + 2 * (seed % 2) as i32);
    let mut result = Vec::with_capacity(2 * steps);
    // SAFETY: valid arguments throughout; the instance is freed at the end.
    unsafe {
        let c = common::instantiate(&format!("thread-{seed}"), 1);
        common::initialize(c, &[source]);
        let dt = 0.01;
        let mut x = [0.0; transfemoral_knee::Inputs::COUNT];
        let mut y = [0.0; 2];
        for k in 0..steps {
            let t = k as f64 * dt;
            for (i, v) in x.iter_mut().enumerate() {
                *v = ((seed as f64 + 1.0) * 0.37 * (i + 1) as f64 * t).sin();
            }
            x[8] = x[8].abs();
            assert_eq!(fmi2SetReal(c, inputs.as_ptr(), inputs.len(), x.as_ptr()), 0);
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
