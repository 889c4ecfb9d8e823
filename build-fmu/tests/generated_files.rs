//! The committed generated files are current, and the model structure they
//! declare agrees with finite differences of the model.

use build_fmu::knee::{DependencyKind, output_dependencies};
use build_fmu::package::{Entry, write_fmu};
use build_fmu::{generated_files, repository_root};
use transfemoral_knee::model::{FrictionModel, Inputs, Outputs, Params};

#[test]
fn committed_generated_files_are_up_to_date() {
    let root = repository_root();
    for (path, contents) in generated_files(&root).unwrap() {
        let committed = std::fs::read_to_string(root.join(&path))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            committed == contents,
            "{} is stale: run `cargo run --release -p build-fmu` and commit the result",
            path.display()
        );
    }
}

#[test]
fn declared_dependencies_cover_every_finite_difference_sensitivity() {
    let deps = output_dependencies();
    let mut seed = 99u64;
    let mut next = |lo: f64, hi: f64| {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    for model in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee] {
        let p = Params {
            friction_model: model,
            beta1: 0.4,
            ..Params::default()
        };
        for _ in 0..50 {
            let x: [f64; Inputs::COUNT] = std::array::from_fn(|_| next(-1.5, 1.5));
            for j in 0..Inputs::COUNT {
                let h = 1e-6;
                let mut a = x;
                a[j] += h;
                let up = p.evaluate_unchecked(&Inputs::from_array(a)).to_array();
                a[j] -= 2.0 * h;
                let down = p.evaluate_unchecked(&Inputs::from_array(a)).to_array();
                for i in 0..Outputs::COUNT {
                    let fd = (up[i] - down[i]) / (2.0 * h);
                    if fd.abs() > 1e-9 {
                        assert!(
                            deps[i].iter().any(|(k, _)| *k == j),
                            "{} depends on {} (finite difference {fd}) but the dependency is not declared",
                            Outputs::NAMES[i],
                            Inputs::NAMES[j]
                        );
                    }
                }
            }
        }
    }
    // spot checks of the kinds against the equations
    let kind = |out: &str, inp: &str| {
        let i = Outputs::NAMES.iter().position(|n| *n == out).unwrap();
        let j = Inputs::NAMES.iter().position(|n| *n == inp).unwrap();
        deps[i].iter().find(|(k, _)| *k == j).map(|(_, kind)| *kind)
    };
    assert_eq!(kind("knee_angle", "theta1"), Some(DependencyKind::Constant));
    assert_eq!(kind("tau2", "alpha2"), Some(DependencyKind::Fixed)); // I2 + m2 r2²
    assert_eq!(kind("tau2", "alpha1"), Some(DependencyKind::Dependent)); // cos(θ1 − θ2)
    assert_eq!(kind("tau2_grf", "omega1"), None);
    assert_eq!(kind("tau2_gravity", "F1"), None);
}

#[test]
fn packaging_is_reproducible() {
    let dir = std::env::temp_dir().join(format!("build-fmu-test-{}", std::process::id()));
    let entries = [
        Entry {
            path: "modelDescription.xml".into(),
            contents: b"<x/>".to_vec(),
            executable: false,
        },
        Entry {
            path: "binaries/linux64/a.so".into(),
            contents: vec![7; 1000],
            executable: true,
        },
    ];
    let (a, b) = (dir.join("a.fmu"), dir.join("b.fmu"));
    write_fmu(&a, &entries).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    write_fmu(&b, &entries).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}
