//! TransfemoralKnee.fmu loaded by the `fmi` crate: Co-Simulation and Model
//! Exchange on Winter's kinematics agree with the model library.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use std::path::Path;
use transfemoral_knee::gait::{Kinematics, Markers};
use transfemoral_knee::model::{Inputs, Outputs, Params};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn import() -> Fmi2Import {
    let fmu = root().join("target/fmu/TransfemoralKnee.fmu");
    fmi::import::from_path(&fmu)
        .unwrap_or_else(|e| panic!("{}: {e} (run build-fmu first)", fmu.display()))
}

fn value_references(import: &Fmi2Import, names: &[&str]) -> Vec<u32> {
    let vars = &import.model_description().model_variables.variables;
    names
        .iter()
        .map(|n| {
            vars.iter()
                .find(|v| v.name == *n)
                .unwrap_or_else(|| panic!("no variable {n}"))
                .value_reference
        })
        .collect()
}

fn winter() -> Vec<Inputs> {
    let markers = Markers::read(&root().join("data/WinterTableA1.txt")).unwrap();
    Kinematics::from_markers(&markers, true)
        .unwrap()
        .inputs(0.7, 180.0, 520.0, None)
}

fn assert_close(got: &[f64], want: &[f64; Outputs::COUNT], k: usize) {
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "sample {k}, {}: {a} vs {b}",
            Outputs::NAMES[i]
        );
    }
}

#[test]
fn co_simulation_through_the_fmi_crate() {
    let import = import();
    assert_eq!(import.model_description().fmi_version, "2.0");
    let inputs = value_references(&import, &Inputs::NAMES);
    let outputs = value_references(&import, &Outputs::NAMES);
    let mut cs = import.instantiate_cs("fmi-crate", false, false).unwrap();
    cs.setup_experiment(None, 0.0, None).unwrap();
    cs.enter_initialization_mode().unwrap();
    cs.exit_initialization_mode().unwrap();
    let params = Params::default();
    let dt = 0.0143;
    let mut values = vec![0.0; outputs.len()];
    for (k, x) in winter().iter().enumerate() {
        cs.set_real(&inputs, &x.to_array()).unwrap();
        cs.get_real(&outputs, &mut values).unwrap();
        assert_close(&values, &params.evaluate(x).unwrap().to_array(), k);
        cs.do_step(k as f64 * dt, dt, true).unwrap();
    }
    cs.terminate().unwrap();
}

#[test]
fn model_exchange_through_the_fmi_crate() {
    let import = import();
    let inputs = value_references(&import, &Inputs::NAMES);
    let outputs = value_references(&import, &Outputs::NAMES);
    let mut me = import.instantiate_me("fmi-crate-me", false, false).unwrap();
    me.setup_experiment(None, 0.0, None).unwrap();
    me.enter_initialization_mode().unwrap();
    me.exit_initialization_mode().unwrap();
    let params = Params::default();
    let mut values = vec![0.0; outputs.len()];
    for (k, x) in winter().iter().enumerate() {
        me.set_real(&inputs, &x.to_array()).unwrap();
        me.get_real(&outputs, &mut values).unwrap();
        assert_close(&values, &params.evaluate(x).unwrap().to_array(), k);
    }
    // a wrong value reference is an error, and the instance goes on
    assert!(me.get_real(&[9999], &mut [0.0]).is_err());
    me.get_real(&outputs, &mut values).unwrap();
}
