//! The leg as a plant (`model::forward`) against independent references:
//! the inverse model (an inverse step and a forward step are exact
//! inverses), the energy of a hand-written Lagrangian (conserved without
//! friction, torque or force), the impact's conservation laws, and the
//! stops' lock and release by the sign of the reaction.

use rand::{RngExt, SeedableRng, rngs::StdRng};
use transfemoral_knee::model::{
    Drive, FrictionModel, GrfPoint, Inputs, KneeJoint, KneeMode, LegState, Params,
};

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
        cop_dx: r(-0.3, 0.3),
        cop_dy: r(-0.6, -0.3),
    }
}

fn state_of(x: &Inputs) -> LegState {
    LegState {
        theta1: x.theta1,
        theta2: x.theta2,
        omega1: x.omega1,
        omega2: x.omega2,
    }
}

fn drive_of(x: &Inputs, knee_torque: f64, hip_torque: f64) -> Drive {
    Drive {
        knee_torque,
        hip_torque,
        hip_ax: x.hip_ax,
        hip_ay: x.hip_ay,
        f1: x.f1,
        f2: x.f2,
        cop_dx: x.cop_dx,
        cop_dy: x.cop_dy,
    }
}

fn all_params() -> Vec<Params> {
    let mut out = Vec::new();
    for friction_model in [FrictionModel::PaperAbsolute, FrictionModel::RelativeKnee] {
        for grf_point in [GrfPoint::FootPoint, GrfPoint::Given] {
            out.push(Params {
                friction_model,
                grf_point,
                beta1: 0.2,
                ..Params::default()
            });
        }
    }
    out
}

/// The knee model's torques at (θ, ω, α), fed to the plant at (θ, ω),
/// give α back: in both configurations, both friction models, both force
/// points, with a spring whose torque the actuator's makes up for.
#[test]
fn an_inverse_step_and_a_forward_step_are_exact_inverses() {
    let mut rng = StdRng::seed_from_u64(25);
    for p in all_params() {
        for _ in 0..2000 {
            let x = random_inputs(&mut rng);
            let out = p.evaluate_unchecked(&x);
            let spring = KneeJoint {
                beta2: x.beta2,
                stiffness: 40.0,
                rest_flexion: 0.2,
                ..KneeJoint::default()
            };
            let s = state_of(&x);
            let actuator = out.tau2 - spring.stiffness * (s.flexion().0 - spring.rest_flexion);
            let drive = drive_of(&x, actuator, out.tau_hip);
            let scale = 1.0 + x.alpha2.abs();
            let alpha2 = p.shank_acceleration(&spring, &s, x.alpha1, &drive);
            assert!(
                (alpha2 - x.alpha2).abs() <= 1e-9 * scale,
                "{alpha2} vs {}",
                x.alpha2
            );
            let [a1, a2] = p.leg_accelerations(&spring, &s, &drive);
            assert!(
                (a1 - x.alpha1).abs() <= 1e-9 * (1.0 + x.alpha1.abs()),
                "{a1} vs {}",
                x.alpha1
            );
            assert!(
                (a2 - x.alpha2).abs() <= 1e-9 * scale,
                "{a2} vs {}",
                x.alpha2
            );
        }
    }
}

/// A locked knee: the inverse model at α1 = α2 = the plant's, with the
/// segments in line, needs the hip torque given and, at the knee, the
/// applied torque plus the stop's reaction.
#[test]
fn a_locked_leg_turns_as_one_body_and_its_reaction_closes_the_knee_equation() {
    let mut rng = StdRng::seed_from_u64(26);
    let p = Params::default();
    let knee = KneeJoint::default();
    for _ in 0..500 {
        let mut x = random_inputs(&mut rng);
        x.theta2 = x.theta1;
        x.omega2 = x.omega1;
        let s = state_of(&x);
        let drive = drive_of(
            &x,
            rng.random_range(-30.0..30.0),
            rng.random_range(-60.0..60.0),
        );
        let ([a1, a2], reaction) = p.locked_leg(&knee, &s, None, &drive);
        assert_eq!(a1, a2);
        let inverse = p.evaluate_unchecked(&Inputs {
            alpha1: a1,
            alpha2: a2,
            beta2: knee.beta2,
            ..x
        });
        let scale = 1.0 + drive.hip_torque.abs() + inverse.tau1.abs() + inverse.tau2.abs();
        assert!((inverse.tau_hip - drive.hip_torque).abs() <= 1e-9 * scale);
        let applied = knee.applied_torque(&drive, 0.0);
        assert!((inverse.tau2 - (applied + reaction)).abs() <= 1e-9 * scale);
        // The thigh prescribed: the same closure with its α1.
        let ([b1, b2], r) = p.locked_leg(&knee, &s, Some(x.alpha1), &drive);
        assert_eq!((b1, b2), (x.alpha1, x.alpha1));
        let inverse = p.evaluate_unchecked(&Inputs {
            alpha2: x.alpha1,
            beta2: knee.beta2,
            ..x
        });
        assert!((inverse.tau2 - (applied + r)).abs() <= 1e-9 * (1.0 + inverse.tau2.abs()));
    }
}

/// Classical Runge–Kutta on the leg, both segments free (a test-side
/// integrator: the energy it keeps checks the plant's equations against
/// the energy written by hand, not the integrator).
fn rk4_leg(p: &Params, knee: &KneeJoint, s: LegState, h: f64) -> LegState {
    let f = |s: &LegState| {
        let [a1, a2] = p.leg_accelerations(knee, s, &Drive::default());
        [s.omega1, s.omega2, a1, a2]
    };
    let add = |s: &LegState, k: &[f64; 4], c: f64| LegState {
        theta1: s.theta1 + c * k[0],
        theta2: s.theta2 + c * k[1],
        omega1: s.omega1 + c * k[2],
        omega2: s.omega2 + c * k[3],
    };
    let k1 = f(&s);
    let k2 = f(&add(&s, &k1, h / 2.0));
    let k3 = f(&add(&s, &k2, h / 2.0));
    let k4 = f(&add(&s, &k3, h));
    let k: [f64; 4] = std::array::from_fn(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
    add(&s, &k, h)
}

/// β2 = 0, no torque, no force, the hip fixed, 5 s from (θ1, θ2) =
/// (0.6, −0.4) rad without stops: the energy ½ωᵀMω + V, with V written by
/// hand from the segments' heights, drifts by less than 1e-9.
#[test]
fn without_friction_torque_or_force_the_double_pendulum_keeps_its_energy() {
    let p = Params {
        beta1: 0.0,
        ..Params::default()
    };
    let knee = KneeJoint {
        beta2: 0.0,
        extension_stop: None,
        ..KneeJoint::default()
    };
    let mut s = LegState {
        theta1: 0.6,
        theta2: -0.4,
        omega1: 0.0,
        omega2: 0.0,
    };
    // V by hand: the thigh's centre r1 and the knee L1 below the hip, the
    // shank's centre r2 below the knee, zero with both hanging.
    let energy = |s: &LegState| {
        let m = p.mass_matrix(s.theta1, s.theta2);
        let kinetic = 0.5
            * (m[(0, 0)] * s.omega1 * s.omega1
                + 2.0 * m[(0, 1)] * s.omega1 * s.omega2
                + m[(1, 1)] * s.omega2 * s.omega2);
        let heights = p.m1 * p.r1 * (1.0 - s.theta1.cos())
            + p.m2 * (p.l1 * (1.0 - s.theta1.cos()) + p.r2 * (1.0 - s.theta2.cos()));
        kinetic + p.g * heights
    };
    let e0 = energy(&s);
    assert!((p.leg_energy(&s) - e0).abs() <= 1e-12 * e0);
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for _ in 0..50_000 {
        s = rk4_leg(&p, &knee, s, h);
        worst = worst.max((energy(&s) - e0).abs() / e0);
    }
    assert!(worst <= 1e-9, "relative energy drift {worst:e}");
    // It moved: not a trivial conservation.
    assert!(s.omega1.abs() + s.omega2.abs() > 0.1);
}

/// The thigh prescribed and fixed: the shank alone, a pendulum about the
/// knee, keeps ½ M22 ω2² + m2 g r2 (1 − cos θ2).
#[test]
fn with_the_thigh_fixed_the_shank_keeps_its_energy() {
    let p = Params::default();
    let knee = KneeJoint {
        beta2: 0.0,
        extension_stop: None,
        ..KneeJoint::default()
    };
    let theta1 = 0.3;
    let (mut theta2, mut omega2) = (theta1 - 1.0, 0.0);
    let energy = |theta2: f64, omega2: f64| {
        let m22 = p.i2 + p.m2 * p.r2 * p.r2;
        0.5 * m22 * omega2 * omega2 + p.m2 * p.g * p.r2 * (1.0 - theta2.cos())
    };
    let e0 = energy(theta2, omega2);
    let alpha = |theta2: f64, omega2: f64| {
        let s = LegState {
            theta1,
            theta2,
            omega1: 0.0,
            omega2,
        };
        p.shank_acceleration(&knee, &s, 0.0, &Drive::default())
    };
    let h = 1e-4;
    for _ in 0..20_000 {
        let k1 = (omega2, alpha(theta2, omega2));
        let k2 = (
            omega2 + h / 2.0 * k1.1,
            alpha(theta2 + h / 2.0 * k1.0, omega2 + h / 2.0 * k1.1),
        );
        let k3 = (
            omega2 + h / 2.0 * k2.1,
            alpha(theta2 + h / 2.0 * k2.0, omega2 + h / 2.0 * k2.1),
        );
        let k4 = (
            omega2 + h * k3.1,
            alpha(theta2 + h * k3.0, omega2 + h * k3.1),
        );
        theta2 += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        omega2 += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
    }
    assert!((energy(theta2, omega2) - e0).abs() <= 1e-10 * e0);
}

/// An impact on the stop: the relative velocity reverses times e; with both
/// segments free the sum of the generalized momenta (the angular momentum
/// about the fixed hip) is kept, a plastic impact loses energy and an
/// elastic one keeps it.
#[test]
fn an_impact_reverses_the_knee_velocity_times_the_restitution_and_keeps_the_momentum() {
    let p = Params::default();
    let s = LegState {
        theta1: 0.2,
        theta2: 0.2,
        omega1: 1.0,
        omega2: 4.0, // extending into the stop: φ̇ = −3
    };
    for e in [0.0, 0.4, 1.0] {
        let knee = KneeJoint {
            restitution: e,
            ..KneeJoint::default()
        };
        let after = p.knee_impact(&knee, &s, true);
        assert_eq!(after.omega1, s.omega1);
        assert!((after.flexion().1 - (-e * s.flexion().1)).abs() <= 1e-15);
        let after = p.knee_impact(&knee, &s, false);
        assert!((after.flexion().1 - (-e * s.flexion().1)).abs() <= 1e-12);
        let momentum = |s: &LegState| {
            let m = p.mass_matrix(s.theta1, s.theta2);
            (m[(0, 0)] + m[(1, 0)]) * s.omega1 + (m[(0, 1)] + m[(1, 1)]) * s.omega2
        };
        assert!((momentum(&after) - momentum(&s)).abs() <= 1e-12 * momentum(&s).abs());
        let (before, after) = (p.leg_energy(&s), p.leg_energy(&after));
        if e == 1.0 {
            assert!((after - before).abs() <= 1e-12 * before);
        } else {
            assert!(after < before);
        }
    }
}

/// At the extension stop the knee stays locked while its reaction pushes
/// into flexion (λ ≤ 0) and unlocks when the torques would flex it: the
/// thigh behind the hip (the shank's weight extends the knee) holds it; a
/// flexing actuator torque or the thigh ahead (the weight flexes it)
/// releases it.
#[test]
fn the_extension_stop_holds_while_the_torques_extend_and_releases_when_they_flex() {
    let p = Params::default();
    let knee = KneeJoint::default();
    let locked_at = |theta1: f64| LegState {
        theta1,
        theta2: theta1,
        omega1: 0.0,
        omega2: 0.0,
    };
    let hold = |s: &LegState, drive: &Drive| {
        let (_, reaction) = p.locked_leg(&knee, s, Some(0.0), drive);
        Params::stays_locked(KneeMode::AtExtensionStop, reaction)
    };
    let behind = locked_at(-0.3);
    assert!(hold(&behind, &Drive::default()));
    // The reaction is the shank's weight about the knee, m2 g r2 sin θ2.
    let (_, reaction) = p.locked_leg(&knee, &behind, Some(0.0), &Drive::default());
    assert!((reaction - p.m2 * p.g * p.r2 * (-0.3f64).sin()).abs() <= 1e-12);
    let flexing = Drive {
        knee_torque: -10.0,
        ..Drive::default()
    };
    assert!(!hold(&behind, &flexing));
    assert!(!hold(&locked_at(0.3), &Drive::default()));
    // Released, the free knee flexes: the shank turns back relative to the thigh.
    let alpha2 = p.shank_acceleration(&knee, &locked_at(0.3), 0.0, &Drive::default());
    assert!(alpha2 < 0.0);
    // A flexion stop holds the other way.
    assert!(Params::stays_locked(KneeMode::AtFlexionStop, 1.0));
    assert!(!Params::stays_locked(KneeMode::AtFlexionStop, -1.0));
    assert_eq!(knee.stop_flexion(KneeMode::AtExtensionStop), Some(0.0));
}

/// The free shank's hand-derived ∂α2/∂(state, inputs) against central
/// differences of `shank_acceleration` itself, on 500 random states for
/// both friction models and both force points: within 1e-6 of the
/// derivative's scale (a difference step of 1e-6 of each quantity's size).
#[test]
fn the_shank_accelerations_partials_are_its_derivatives() {
    let mut rng = StdRng::seed_from_u64(7);
    for p in all_params() {
        for _ in 0..500 {
            let x = random_inputs(&mut rng);
            let knee = KneeJoint {
                beta2: x.beta2,
                stiffness: 40.0,
                rest_flexion: 0.3,
                ..KneeJoint::default()
            };
            let torque = rng.random_range(-50.0..50.0);
            let partials = p.shank_acceleration_partials(
                &knee,
                &state_of(&x),
                x.alpha1,
                &drive_of(&x, torque, 0.0),
            );
            // (the analytic value, how the quantity moves in (x, torque), its size)
            type Nudge = fn(&mut Inputs, &mut f64, f64);
            let cases: [(f64, Nudge, f64); 12] = [
                (partials.theta2, |x, _, h| x.theta2 += h, 1.0),
                (partials.omega2, |x, _, h| x.omega2 += h, 1.0),
                (partials.theta1, |x, _, h| x.theta1 += h, 1.0),
                (partials.omega1, |x, _, h| x.omega1 += h, 1.0),
                (partials.alpha1, |x, _, h| x.alpha1 += h, 10.0),
                (partials.hip_ax, |x, _, h| x.hip_ax += h, 1.0),
                (partials.hip_ay, |x, _, h| x.hip_ay += h, 1.0),
                (partials.f1, |x, _, h| x.f1 += h, 100.0),
                (partials.f2, |x, _, h| x.f2 += h, 100.0),
                (partials.cop_dx, |x, _, h| x.cop_dx += h, 0.1),
                (partials.cop_dy, |x, _, h| x.cop_dy += h, 0.1),
                (partials.knee_torque, |_, t, h| *t += h, 10.0),
            ];
            for (i, (analytic, nudge, size)) in cases.into_iter().enumerate() {
                let h = 1e-6 * size;
                let at = |sign: f64| {
                    let (mut y, mut t) = (x, torque);
                    nudge(&mut y, &mut t, sign * h);
                    p.shank_acceleration(&knee, &state_of(&y), y.alpha1, &drive_of(&y, t, 0.0))
                };
                let numeric = (at(1.0) - at(-1.0)) / (2.0 * h);
                let scale = 1.0 + numeric.abs();
                assert!(
                    (analytic - numeric).abs() <= 1e-6 * scale,
                    "partial {i} ({:?}, {:?}): {analytic} vs {numeric}",
                    p.friction_model,
                    p.grf_point
                );
            }
        }
    }
}

/// Both segments free: the hand-derived ∂(α1, α2)/∂(states, inputs) against
/// central differences of `leg_accelerations` (free) and of `locked_leg`'s
/// common acceleration (locked), on 300 random states for both friction
/// models and both force points: within 1e-6 of the derivative's scale.
#[test]
fn the_free_legs_acceleration_partials_are_its_derivatives() {
    use transfemoral_knee::model::leg_partial as q;
    let mut rng = StdRng::seed_from_u64(11);
    for p in all_params() {
        for _ in 0..300 {
            let x = random_inputs(&mut rng);
            let knee = KneeJoint {
                beta2: x.beta2,
                stiffness: 40.0,
                rest_flexion: 0.3,
                ..KneeJoint::default()
            };
            let (knee_torque, hip_torque) = (
                rng.random_range(-50.0..50.0),
                rng.random_range(-100.0..100.0),
            );
            for locked in [false, true] {
                let accelerations = |x: &Inputs, torques: [f64; 2]| {
                    let (s, d) = (state_of(x), drive_of(x, torques[0], torques[1]));
                    if locked {
                        p.locked_leg(&knee, &s, None, &d).0
                    } else {
                        p.leg_accelerations(&knee, &s, &d)
                    }
                };
                let partials = p.leg_acceleration_partials(
                    &knee,
                    &state_of(&x),
                    &drive_of(&x, knee_torque, hip_torque),
                    locked,
                );
                type Nudge = fn(&mut Inputs, &mut [f64; 2], f64);
                let cases: [(usize, Nudge, f64); q::COUNT] = [
                    (q::THETA1, |x, _, h| x.theta1 += h, 1.0),
                    (q::THETA2, |x, _, h| x.theta2 += h, 1.0),
                    (q::OMEGA1, |x, _, h| x.omega1 += h, 1.0),
                    (q::OMEGA2, |x, _, h| x.omega2 += h, 1.0),
                    (q::HIP_AX, |x, _, h| x.hip_ax += h, 1.0),
                    (q::HIP_AY, |x, _, h| x.hip_ay += h, 1.0),
                    (q::F1, |x, _, h| x.f1 += h, 100.0),
                    (q::F2, |x, _, h| x.f2 += h, 100.0),
                    (q::COP_DX, |x, _, h| x.cop_dx += h, 0.1),
                    (q::COP_DY, |x, _, h| x.cop_dy += h, 0.1),
                    (q::KNEE_TORQUE, |_, t, h| t[0] += h, 10.0),
                    (q::HIP_TORQUE, |_, t, h| t[1] += h, 10.0),
                ];
                for (j, nudge, size) in cases {
                    let h = 1e-6 * size;
                    let at = |sign: f64| {
                        let (mut y, mut t) = (x, [knee_torque, hip_torque]);
                        nudge(&mut y, &mut t, sign * h);
                        accelerations(&y, t)
                    };
                    let (plus, minus) = (at(1.0), at(-1.0));
                    for row in 0..2 {
                        let numeric = (plus[row] - minus[row]) / (2.0 * h);
                        let analytic = partials[row][j];
                        assert!(
                            (analytic - numeric).abs() <= 1e-6 * (1.0 + numeric.abs()),
                            "∂α{}/∂[{j}] ({:?}, {:?}, locked {locked}): {analytic} vs {numeric}",
                            row + 1,
                            p.friction_model,
                            p.grf_point
                        );
                    }
                }
            }
        }
    }
}
