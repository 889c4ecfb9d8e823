//! The model's equations against hand-computed values and against an
//! independent derivation: finite differences of the Lagrangian.

use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::f64::consts::FRAC_PI_2;
use transfemoral_knee::model::{FrictionModel, GrfPoint, Inputs, ModelError, Params};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn random_inputs(rng: &mut StdRng) -> Inputs {
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    Inputs {
        theta1: r(-1.5, 1.5),
        theta2: r(-1.5, 1.5),
        omega1: r(-8.0, 8.0),
        omega2: r(-8.0, 8.0),
        alpha1: r(-60.0, 60.0),
        alpha2: r(-60.0, 60.0),
        hip_ax: r(-5.0, 5.0),
        hip_ay: r(-5.0, 5.0),
        beta2: r(0.0, 2.0),
        f1: r(-300.0, 300.0),
        f2: r(0.0, 900.0),
        // a centre of pressure 30-60 cm below the knee, ahead of or behind it
        cop_dx: r(-0.3, 0.3),
        cop_dy: r(-0.6, -0.3),
    }
}

/// Both points where the ground force may act.
const POINTS: [GrfPoint; 2] = [GrfPoint::FootPoint, GrfPoint::Given];

fn random_params(rng: &mut StdRng, friction_model: FrictionModel) -> Params {
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let (l1, l2) = (r(0.2, 0.5), r(0.3, 0.6));
    Params {
        m1: r(4.0, 12.0),
        r1: r(0.3, 0.6) * l1,
        i1: r(0.03, 0.2),
        l1,
        m2: r(2.0, 6.0),
        r2: r(0.3, 0.7) * l2,
        i2: r(0.03, 0.2),
        l2,
        g: 9.81,
        beta1: r(0.0, 1.0),
        friction_model,
        grf_point: GrfPoint::FootPoint,
    }
}

// Hand-computed with the default parameters: m2 = 3.46, r2 = 0.2576,
// I2 = 0.108, L1 = 0.314, L2 = 0.425, m1 = 8, r1 = 0.433·0.314 = 0.135962,
// I1 = 8·(0.323·0.314)² = 8·0.101422² = 0.0822925...
const K: f64 = 0.279_866_944; // m2 L1 r2 = 3.46 · 0.314 · 0.2576

#[test]
fn inertial_terms_at_straight_leg() {
    let p = Params::default();
    let out = p.evaluate(&Inputs {
        alpha2: 1.0,
        beta2: 0.0,
        ..Inputs::default()
    });
    let out = out.unwrap();
    // I2 + m2 r2² = 0.108 + 3.46 · 0.06635776
    assert!(close(out.tau2, 0.337_597_849_6, 1e-12), "{}", out.tau2);
    assert!(close(out.tau1, K, 1e-12), "{}", out.tau1);
    let out = p
        .evaluate(&Inputs {
            alpha1: 1.0,
            ..Inputs::default()
        })
        .unwrap();
    // I1 + m1 r1² + m2 L1² = 0.0822925 + 8·0.0184856... + 3.46·0.098596
    let j1 = 8.0 * (0.323f64 * 0.314).powi(2) + 8.0 * 0.135_962f64.powi(2) + 3.46 * 0.098_596;
    assert!(close(out.tau1, j1, 1e-12), "{} vs {j1}", out.tau1);
    assert!(close(out.tau2, K, 1e-12));
}

#[test]
fn centripetal_terms_at_right_angle() {
    // θ1 − θ2 = π/2: sin = 1, cos = 0; ω1 = 2, ω2 = 3.
    let p = Params::default();
    let out = p
        .evaluate(&Inputs {
            theta1: FRAC_PI_2,
            omega1: 2.0,
            omega2: 3.0,
            beta2: 0.0,
            ..Inputs::default()
        })
        .unwrap();
    let c = out.tau2_components;
    assert!(close(c.centripetal, -K * 4.0, 1e-12));
    // τ1 = K ω2² + (m1 r1 + m2 L1) g sin θ1 (gravity at θ1 = π/2)
    let s1 = 8.0 * 0.135_962 + 3.46 * 0.314;
    assert!(close(out.tau1, K * 9.0 + s1 * 9.81, 1e-12), "{}", out.tau1);
}

#[test]
fn hip_acceleration_gravity_friction_and_grf_terms() {
    let p = Params::default();
    // θ2 = π/2: the shank horizontal, foot ahead.
    let x = Inputs {
        theta2: FRAC_PI_2,
        omega2: 2.0,
        hip_ax: 1.0,
        hip_ay: 2.0,
        beta2: 0.5,
        f1: 100.0,
        f2: 400.0,
        ..Inputs::default()
    };
    let c = p.evaluate(&x).unwrap().tau2_components;
    let m2r2 = 3.46 * 0.2576; // 0.891296
    assert!(close(c.hip_acceleration, m2r2 * 2.0, 1e-12)); // ÿh sin θ2
    assert!(close(c.gravity, m2r2 * 9.81, 1e-12));
    assert!(close(c.friction, 0.5 * 2.0, 1e-15));
    assert!(close(c.grf, -0.425 * 400.0, 1e-12)); // F2 sin θ2
    assert!(c.inertial.abs() < 1e-15 && c.centripetal.abs() < 1e-15);

    let relative = Params {
        friction_model: FrictionModel::RelativeKnee,
        ..p
    };
    let out = relative.evaluate(&Inputs { omega1: 0.5, ..x }).unwrap();
    assert!(close(
        out.tau2_components.friction,
        0.5 * (2.0 - 0.5),
        1e-15
    ));
}

#[test]
fn static_pose_is_gravity_minus_ground_reaction() {
    let p = Params::default();
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..200 {
        let theta2 = rng.random_range(-1.5..1.5);
        let (f1, f2) = (
            rng.random_range(-300.0..300.0),
            rng.random_range(0.0..900.0),
        );
        let x = Inputs {
            theta1: rng.random_range(-1.0..1.0),
            theta2,
            beta2: 0.7,
            f1,
            f2,
            ..Inputs::default()
        };
        let expected =
            3.46 * 9.81 * 0.2576 * theta2.sin() - 0.425 * (f1 * theta2.cos() + f2 * theta2.sin());
        let out = p.evaluate(&x).unwrap();
        assert!(close(out.tau2, expected, 1e-12));
        assert!(close(p.steady_state_tau2(theta2, f1, f2), expected, 1e-12));
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..500 {
        let p = random_params(&mut rng, FrictionModel::PaperAbsolute);
        let m = p.mass_matrix(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        assert_eq!(m[(0, 1)], m[(1, 0)]);
        assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0, "{m}");
    }
}

#[test]
fn components_sum_to_tau2_exactly_and_outputs_are_consistent() {
    let mut rng = StdRng::seed_from_u64(11);
    for model in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee] {
        let p = random_params(&mut rng, model);
        for _ in 0..500 {
            let x = random_inputs(&mut rng);
            let out = p.evaluate(&x).unwrap();
            assert_eq!(out.tau2_components.sum(), out.tau2);
            assert_eq!(out.tau_hip, out.tau1 + out.tau2);
            assert_eq!(out.knee_angle, x.theta1 - x.theta2);
            assert_eq!(out.knee_power, out.tau2 * (x.omega2 - x.omega1));
        }
    }
}

/// Independent derivation: the Lagrangian L = T − P built from the point
/// positions, the dissipation D and the virtual work of the ground reaction
/// force, all differentiated numerically along a trajectory through the state.
fn lagrangian_torques(p: &Params, x: &Inputs) -> [f64; 2] {
    // positions of both centres of mass and the foot for generalized
    // coordinates q = (θ1, θ2) and hip position h
    let points = |q: [f64; 2], h: [f64; 2]| {
        let (x1, y1) = (h[0] + p.r1 * q[0].sin(), h[1] - p.r1 * q[0].cos());
        let (kx, ky) = (h[0] + p.l1 * q[0].sin(), h[1] - p.l1 * q[0].cos());
        let (x2, y2) = (kx + p.r2 * q[1].sin(), ky - p.r2 * q[1].cos());
        let (xe, ye) = (kx + p.l2 * q[1].sin(), ky - p.l2 * q[1].cos());
        [x1, y1, x2, y2, xe, ye]
    };
    // velocities of the centres of mass by the chain rule
    let lagrangian = |q: [f64; 2], qd: [f64; 2], h: [f64; 2], hd: [f64; 2]| {
        let (c1, s1, c2, s2) = (q[0].cos(), q[0].sin(), q[1].cos(), q[1].sin());
        let v = [
            hd[0] + p.r1 * c1 * qd[0],
            hd[1] + p.r1 * s1 * qd[0],
            hd[0] + p.l1 * c1 * qd[0] + p.r2 * c2 * qd[1],
            hd[1] + p.l1 * s1 * qd[0] + p.r2 * s2 * qd[1],
        ];
        let pos = points(q, h);
        let t = 0.5 * p.m1 * (v[0] * v[0] + v[1] * v[1])
            + 0.5 * p.i1 * qd[0] * qd[0]
            + 0.5 * p.m2 * (v[2] * v[2] + v[3] * v[3])
            + 0.5 * p.i2 * qd[1] * qd[1];
        let potential = p.m1 * p.g * pos[1] + p.m2 * p.g * pos[3];
        t - potential
    };
    let dissipation = |qd: [f64; 2]| match p.friction_model {
        FrictionModel::PaperAbsolute => {
            0.5 * p.beta1 * qd[0].powi(2) + 0.5 * x.beta2 * qd[1].powi(2)
        }
        FrictionModel::RelativeKnee => {
            0.5 * p.beta1 * qd[0].powi(2) + 0.5 * x.beta2 * (qd[1] - qd[0]).powi(2)
        }
    };
    // trajectory through the state at t = 0 (hip starts at rest at an
    // arbitrary place; its velocity does not enter the torques)
    let q_at = |t: f64| {
        [
            x.theta1 + x.omega1 * t + 0.5 * x.alpha1 * t * t,
            x.theta2 + x.omega2 * t + 0.5 * x.alpha2 * t * t,
        ]
    };
    let qd_at = |t: f64| [x.omega1 + x.alpha1 * t, x.omega2 + x.alpha2 * t];
    let h_at = |t: f64| {
        [
            0.3 + 0.8 * t + 0.5 * x.hip_ax * t * t,
            0.9 - 0.1 * t + 0.5 * x.hip_ay * t * t,
        ]
    };
    let hd_at = |t: f64| [0.8 + x.hip_ax * t, -0.1 + x.hip_ay * t];
    let e = 1e-5;
    let unit = |i: usize, s: f64| if i == 0 { [s, 0.0] } else { [0.0, s] };
    let add = |a: [f64; 2], b: [f64; 2]| [a[0] + b[0], a[1] + b[1]];
    let momentum = |i: usize, t: f64| {
        let (q, qd, h, hd) = (q_at(t), qd_at(t), h_at(t), hd_at(t));
        (lagrangian(q, add(qd, unit(i, e)), h, hd) - lagrangian(q, add(qd, unit(i, -e)), h, hd))
            / (2.0 * e)
    };
    let mut tau = [0.0; 2];
    for (i, slot) in tau.iter_mut().enumerate() {
        // fourth-order central difference in time
        let dt = 1e-3;
        let d_momentum = (-momentum(i, 2.0 * dt) + 8.0 * momentum(i, dt) - 8.0 * momentum(i, -dt)
            + momentum(i, -2.0 * dt))
            / (12.0 * dt);
        let (q, qd, h, hd) = (q_at(0.0), qd_at(0.0), h_at(0.0), hd_at(0.0));
        let d_l_dq = (lagrangian(add(q, unit(i, e)), qd, h, hd)
            - lagrangian(add(q, unit(i, -e)), qd, h, hd))
            / (2.0 * e);
        let d_d_dqd =
            (dissipation(add(qd, unit(i, e))) - dissipation(add(qd, unit(i, -e)))) / (2.0 * e);
        // virtual work of the ground force at its point, a point of the
        // shank: the foot point, or the given d from the knee turning with
        // the shank (d at θ2 = x.theta2, rotated by q2 − x.theta2)
        let work = |q: [f64; 2]| {
            let pt = points(q, h);
            let (px, py) = match p.grf_point {
                GrfPoint::FootPoint => (pt[4], pt[5]),
                GrfPoint::Given => {
                    let (kx, ky) = (h[0] + p.l1 * q[0].sin(), h[1] - p.l1 * q[0].cos());
                    let (s, c) = (q[1] - x.theta2).sin_cos();
                    (
                        kx + c * x.cop_dx - s * x.cop_dy,
                        ky + s * x.cop_dx + c * x.cop_dy,
                    )
                }
            };
            x.f1 * px + x.f2 * py
        };
        let generalized_force = (work(add(q, unit(i, e))) - work(add(q, unit(i, -e)))) / (2.0 * e);
        *slot = d_momentum - d_l_dq + d_d_dqd - generalized_force;
    }
    tau
}

#[test]
fn closed_form_agrees_with_finite_differences_of_the_lagrangian() {
    let mut rng = StdRng::seed_from_u64(2024);
    for (model, point) in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee]
        .into_iter()
        .flat_map(|m| POINTS.map(|p| (m, p)))
    {
        for _ in 0..300 {
            let p = Params {
                grf_point: point,
                ..random_params(&mut rng, model)
            };
            let x = random_inputs(&mut rng);
            let out = p.evaluate(&x).unwrap();
            let [tau1, tau2] = lagrangian_torques(&p, &x);
            let scale = 1.0 + out.tau1.abs().max(out.tau2.abs());
            assert!(
                (out.tau1 - tau1).abs() <= 1e-6 * scale,
                "{model:?} τ1 {} vs {tau1} at {x:?}",
                out.tau1
            );
            assert!(
                (out.tau2 - tau2).abs() <= 1e-6 * scale,
                "τ2 {} vs {tau2} at {x:?}",
                out.tau2
            );
        }
    }
}

#[test]
fn jacobian_agrees_with_central_differences() {
    let mut rng = StdRng::seed_from_u64(5);
    for (model, point) in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee]
        .into_iter()
        .flat_map(|m| POINTS.map(|p| (m, p)))
    {
        let p = Params {
            grf_point: point,
            ..random_params(&mut rng, model)
        };
        for _ in 0..100 {
            let x = random_inputs(&mut rng);
            let jac = p.jacobian(&x);
            for j in 0..Inputs::COUNT {
                let mut a = x.to_array();
                let h = 1e-6 * (1.0 + a[j].abs());
                a[j] += h;
                let up = p.evaluate(&Inputs::from_array(a)).unwrap().to_array();
                a[j] -= 2.0 * h;
                let down = p.evaluate(&Inputs::from_array(a)).unwrap().to_array();
                for i in 0..up.len() {
                    let fd = (up[i] - down[i]) / (2.0 * h);
                    let scale = 1.0 + fd.abs().max(up[i].abs());
                    assert!(
                        (jac[(i, j)] - fd).abs() <= 1e-6 * scale,
                        "d{}/d{}: analytic {} vs fd {fd}",
                        transfemoral_knee::Outputs::NAMES[i],
                        Inputs::NAMES[j],
                        jac[(i, j)]
                    );
                }
            }
        }
    }
}

#[test]
fn invalid_parameters_are_named_with_value_and_reason() {
    let d = Params::default();
    let cases = [
        (Params { m2: -1.0, ..d }, "m2", -1.0),
        (Params { l1: 0.0, ..d }, "L1", 0.0),
        (Params { i2: f64::NAN, ..d }, "I2", f64::NAN),
        (Params { beta1: -0.2, ..d }, "beta1", -0.2),
        (
            Params {
                g: f64::INFINITY,
                ..d
            },
            "g",
            f64::INFINITY,
        ),
    ];
    for (p, name, value) in cases {
        match p.validate() {
            Err(ModelError::InvalidParameter {
                name: n,
                value: v,
                reason,
            }) => {
                assert_eq!(n, name);
                assert!(v == value || (v.is_nan() && value.is_nan()));
                assert!(!reason.is_empty());
            }
            other => panic!("{name}: expected InvalidParameter, got {other:?}"),
        }
    }
    // A centre of mass off its segment names the segment length and its value.
    for (p, name, value, length_name, length) in [
        (Params { r2: 0.5, ..d }, "r2", 0.5, "L2", d.l2),
        (Params { r1: -0.1, ..d }, "r1", -0.1, "L1", d.l1),
    ] {
        let err = p.validate().unwrap_err();
        assert_eq!(
            err,
            ModelError::OffSegment {
                name,
                value,
                length_name,
                length
            }
        );
        let text = err.to_string();
        assert!(
            text.contains(&format!("{length_name} = {length:?}")),
            "{text}"
        );
    }
    assert!(d.validate().is_ok());
}

#[test]
fn non_finite_inputs_and_outputs_are_named() {
    let p = Params::default();
    let err = p
        .evaluate(&Inputs {
            omega2: f64::NAN,
            ..Inputs::default()
        })
        .unwrap_err();
    assert!(
        matches!(err, ModelError::NonFiniteInput { name: "omega2", .. }),
        "{err}"
    );
    let err = p
        .evaluate(&Inputs {
            theta1: 1.0,
            omega1: 1e200,
            ..Inputs::default()
        })
        .unwrap_err();
    assert!(matches!(err, ModelError::NonFiniteOutput { .. }), "{err}");
}

#[test]
fn parameter_jacobian_agrees_with_central_differences() {
    let mut rng = StdRng::seed_from_u64(6);
    for (model, point) in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee]
        .into_iter()
        .flat_map(|m| POINTS.map(|p| (m, p)))
    {
        for _ in 0..20 {
            let p = Params {
                grf_point: point,
                ..random_params(&mut rng, model)
            };
            let values = [p.m1, p.r1, p.i1, p.l1, p.m2, p.r2, p.i2, p.l2, p.g, p.beta1];
            let with = |k: usize, v: f64| {
                let mut q = values;
                q[k] = v;
                transfemoral_knee::variables::params_from_values(&q, model, point)
            };
            for _ in 0..20 {
                let x = random_inputs(&mut rng);
                let jac = p.parameter_jacobian(&x);
                for (k, &value) in values.iter().enumerate() {
                    let h = 1e-6 * (1.0 + value.abs());
                    let up = with(k, value + h).evaluate_unchecked(&x).to_array();
                    let down = with(k, value - h).evaluate_unchecked(&x).to_array();
                    for i in 0..up.len() {
                        let fd = (up[i] - down[i]) / (2.0 * h);
                        let scale = 1.0 + fd.abs().max(up[i].abs());
                        assert!(
                            (jac[(i, k)] - fd).abs() <= 1e-6 * scale,
                            "d{}/d(parameter {k}): analytic {} vs fd {fd}",
                            transfemoral_knee::Outputs::NAMES[i],
                            jac[(i, k)]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn at_rest_the_force_at_a_given_point_acts_through_its_lever() {
    // ω = α = 0 and no hip acceleration: τ2 = m2 g r2 sin θ2 − (d_x F2 − d_y F1)
    let p = Params {
        grf_point: GrfPoint::Given,
        ..Params::default()
    };
    let (theta2, f1, f2, d) = (0.3, 80.0, 650.0, [0.12, -0.47]);
    let x = Inputs {
        theta1: 0.1,
        theta2,
        f1,
        f2,
        cop_dx: d[0],
        cop_dy: d[1],
        ..Inputs::default()
    };
    let expected = 3.46 * 9.81 * 0.2576 * theta2.sin() - (d[0] * f2 - d[1] * f1);
    assert!(close(p.evaluate(&x).unwrap().tau2, expected, 1e-12));
    assert!(close(
        p.steady_state_tau2_at(theta2, f1, f2, d),
        expected,
        1e-12
    ));
    // the paper's point is the special case d = L2 (sin θ2, −cos θ2)
    let foot = [0.425 * theta2.sin(), -0.425 * theta2.cos()];
    assert!(close(
        p.steady_state_tau2_at(theta2, f1, f2, foot),
        Params::default().steady_state_tau2(theta2, f1, f2),
        1e-12
    ));
}

/// The paper's matrix form, eq. 17, composed from the model's matrices:
/// τ = M(θ)α + C(θ, ω) + G(θ) + B(θ)[ẍh, ÿh]ᵀ + fm.
fn matrix_form(p: &Params, x: &Inputs) -> [f64; 2] {
    use nalgebra::Vector2;
    let tau = p.mass_matrix(x.theta1, x.theta2) * Vector2::new(x.alpha1, x.alpha2)
        + p.centripetal(x.theta1, x.theta2, x.omega1, x.omega2)
        + p.hip_matrix(x.theta1, x.theta2) * Vector2::new(x.hip_ax, x.hip_ay)
        + p.gravity(x.theta1, x.theta2)
        + p.friction(x.omega1, x.omega2, x.beta2)
        + p.ground_reaction(x);
    [tau[0], tau[1]]
}

/// The evaluation (sines and cosines first, parameter products computed
/// once) gives the matrix form's torques bit for bit, also where inputs are
/// zero or negative zero (where a sum's order decides the sign of a zero).
#[test]
fn evaluation_equals_the_matrix_form_bit_for_bit() {
    let mut rng = StdRng::seed_from_u64(17);
    for case in 0..50_000 {
        let friction = [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee][case % 2];
        let mut p = random_params(&mut rng, friction);
        p.grf_point = POINTS[(case / 2) % 2];
        let mut x = random_inputs(&mut rng).to_array();
        // Some inputs exactly zero, of either sign.
        for v in x.iter_mut() {
            match rng.random_range(0..8) {
                0 => *v = 0.0,
                1 => *v = -0.0,
                _ => {}
            }
        }
        let x = Inputs::from_array(x);
        let out = p.evaluate_unchecked(&x);
        let expected = matrix_form(&p, &x);
        assert_eq!(
            [out.tau1.to_bits(), out.tau2.to_bits()],
            [expected[0].to_bits(), expected[1].to_bits()],
            "{p:?} {x:?}: {:?} against {expected:?}",
            [out.tau1, out.tau2]
        );
    }
}
