//! Shared by the benchmarks: the varied inputs. The FMU's shared library is
//! built and loaded by build-fmu's importer (`build_fmu::importer`), with the
//! cargo invocation that packages it.

use transfemoral_knee::model::{Inputs, Params};
use transfemoral_knee::study::Study;

/// Varied inputs (Winter's kinematics with varying forces), cycled through.
pub(crate) fn samples(n: usize) -> Vec<Inputs> {
    let study = Study::winter(Params::default()).unwrap();
    let base = study.kinematics.inputs(0.3, 0.0, 0.0, None);
    (0..n)
        .map(|i| {
            let x = base[i % base.len()];
            Inputs {
                beta2: 0.3 + 0.001 * (i % 97) as f64,
                f1: 150.0 + (i % 31) as f64,
                f2: 400.0 + (i % 53) as f64,
                ..x
            }
        })
        .collect()
}
