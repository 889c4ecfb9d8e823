//! NRMSE, friction threshold and optimum: definitions checked directly
//! (recomputed NRMSE, perturbation of the optimum, NRMSE at β2,th ± δ).

use std::path::Path;
use transfemoral_knee::analysis::{
    AffineTau2, AnalysisError, Bound, Coefficients, Tracking, nrmse,
};
use transfemoral_knee::gait::{GaitEvents, Kinematics, Markers};
use transfemoral_knee::model::{FrictionModel, Params};

fn winter() -> (Kinematics, GaitEvents) {
    let m = Markers::read(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/WinterTableA1.txt"
    )))
    .unwrap();
    (
        Kinematics::from_markers(&m, true).unwrap(),
        GaitEvents::detect(&m).unwrap(),
    )
}

#[test]
fn nrmse_by_hand() {
    // errors 1, −1, 1, −1 → RMSE 1; desired range 4 − 0 = 4 → 25 %
    let desired = [0.0, 4.0, 2.0, 1.0];
    let actual = [1.0, 3.0, 3.0, 0.0];
    assert!((nrmse(&actual, &desired).unwrap() - 25.0).abs() < 1e-12);
}

#[test]
fn nrmse_errors() {
    assert_eq!(nrmse(&[], &[]), Err(AnalysisError::Empty));
    assert_eq!(
        nrmse(&[1.0], &[1.0, 2.0]),
        Err(AnalysisError::LengthMismatch {
            actual: 1,
            desired: 2
        })
    );
    assert_eq!(
        nrmse(&[1.0, 2.0], &[3.0, 3.0]),
        Err(AnalysisError::ZeroRange { value: 3.0 })
    );
    assert!(matches!(
        nrmse(&[1.0, f64::NAN], &[0.0, 1.0]),
        Err(AnalysisError::NonFinite {
            series: "actual",
            index: 1,
            ..
        })
    ));
}

fn tracking(model: FrictionModel, stance_only: bool) -> Tracking {
    let (kin, events) = winter();
    let stride = events.first_stride().unwrap();
    let mask = events.stance_mask(kin.len());
    let window = kin.window(stride.clone());
    let params = Params {
        friction_model: model,
        ..Params::default()
    };
    let scale = stance_only.then(|| mask[stride].to_vec());
    let affine = AffineTau2::new(
        &params,
        &window.inputs(0.0, 0.0, 0.0, None),
        scale.as_deref(),
    )
    .unwrap();
    Tracking::against_zero_friction_and_force(affine).unwrap()
}

#[test]
fn affine_decomposition_matches_direct_evaluation() {
    let (kin, _) = winter();
    let p = Params::default();
    let affine = AffineTau2::new(&p, &kin.inputs(0.0, 0.0, 0.0, None), None).unwrap();
    let k = Coefficients {
        beta2: 0.7,
        f1: 210.0,
        f2: -130.0,
    };
    let tau2 = affine.tau2(&k);
    for (i, x) in kin.inputs(k.beta2, k.f1, k.f2, None).iter().enumerate() {
        let direct = p.evaluate(x).unwrap().tau2;
        assert!((tau2[i] - direct).abs() < 1e-9, "{} vs {direct}", tau2[i]);
    }
}

#[test]
fn threshold_bounds_the_admissible_friction() {
    for model in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee] {
        for stance in [false, true] {
            let t = tracking(model, stance);
            // with no force, NRMSE = 100 β2 rms(a)/range: an interval [0, β2,th]
            for tol in [0.5, 1.0, 5.0] {
                let th = t.friction_threshold(0.0, 0.0, tol).unwrap().unwrap();
                assert_eq!(th.lower, 0.0);
                let at = |b: f64| {
                    t.nrmse(&Coefficients {
                        beta2: b,
                        f1: 0.0,
                        f2: 0.0,
                    })
                    .unwrap()
                };
                assert!(
                    (at(th.upper) - tol).abs() < 1e-9 * tol,
                    "{} vs {tol}",
                    at(th.upper)
                );
                assert!(at(th.upper * (1.0 - 1e-6)) < tol);
                assert!(at(th.upper * (1.0 + 1e-6)) > tol);
            }
            // a force large enough to exceed the tolerance by itself: none
            assert_eq!(t.friction_threshold(0.0, 800.0, 1.0).unwrap(), None);
        }
    }
}

#[test]
fn threshold_rejects_bad_tolerance() {
    let t = tracking(FrictionModel::PaperAbsolute, false);
    assert!(matches!(
        t.friction_threshold(0.0, 0.0, -1.0),
        Err(AnalysisError::InvalidArgument {
            name: "tolerance",
            ..
        })
    ));
    assert!(matches!(
        t.friction_threshold(f64::NAN, 0.0, 1.0),
        Err(AnalysisError::InvalidArgument { name: "F1", .. })
    ));
}

fn assert_local_minimum(t: &Tracking, best: Coefficients, bounds: [Bound; 3]) {
    let f = |k: &Coefficients| t.nrmse(k).unwrap();
    let at_best = f(&best);
    for i in 0..3 {
        if bounds[i].lower == bounds[i].upper {
            continue;
        }
        for step in [1e-3, -1e-3, 1.0, -1.0] {
            let mut v = [best.beta2, best.f1, best.f2];
            v[i] += step;
            if v[i] < bounds[i].lower || v[i] > bounds[i].upper {
                continue;
            }
            let k = Coefficients {
                beta2: v[0],
                f1: v[1],
                f2: v[2],
            };
            assert!(
                f(&k) >= at_best - 1e-12,
                "perturbing {i} by {step} lowers the NRMSE"
            );
        }
    }
}

#[test]
fn optimum_fixed_and_free() {
    let t = tracking(FrictionModel::PaperAbsolute, false);
    // the paper's setting: F1 = 320 N, β2 = 0.3 fixed, best F2
    let bounds = [Bound::fixed(0.3), Bound::fixed(320.0), Bound::FREE];
    let opt = t.optimize(bounds).unwrap();
    assert_eq!(opt.coefficients.beta2, 0.3);
    assert_eq!(opt.coefficients.f1, 320.0);
    assert_local_minimum(&t, opt.coefficients, bounds);
    // the desired trajectory is the model with β2 = F = 0: the free optimum is 0
    let free = t.optimize([Bound::FREE; 3]).unwrap();
    assert!(free.nrmse < 1e-9, "{free:?}");
    // bounds active: β2 ≥ 0.5 forces the friction to its bound
    let bounds = [Bound::at_least(0.5), Bound::FREE, Bound::FREE];
    let opt = t.optimize(bounds).unwrap();
    assert!((opt.coefficients.beta2 - 0.5).abs() < 1e-12, "{opt:?}");
    assert_local_minimum(&t, opt.coefficients, bounds);
}

#[test]
fn optimum_against_a_measured_desired_trajectory() {
    // a desired trajectory that is not in the model's span: compare the
    // optimum with the perturbation test only
    let (kin, _) = winter();
    let p = Params::default();
    let affine = AffineTau2::new(&p, &kin.inputs(0.0, 0.0, 0.0, None), None).unwrap();
    let desired: Vec<f64> = affine
        .base
        .iter()
        .enumerate()
        .map(|(i, b)| b + 5.0 * (i as f64 * 0.3).sin())
        .collect();
    let t = Tracking::new(affine, desired).unwrap();
    for bounds in [
        [Bound::FREE; 3],
        [Bound::at_least(0.0), Bound::FREE, Bound::at_least(0.0)],
        [
            Bound::fixed(0.3),
            Bound {
                lower: -50.0,
                upper: 50.0,
            },
            Bound::FREE,
        ],
    ] {
        let opt = t.optimize(bounds).unwrap();
        assert_local_minimum(&t, opt.coefficients, bounds);
    }
    assert!(matches!(
        t.optimize([
            Bound {
                lower: 1.0,
                upper: 0.0
            },
            Bound::FREE,
            Bound::FREE
        ]),
        Err(AnalysisError::InvalidArgument { name: "beta2", .. })
    ));
}
