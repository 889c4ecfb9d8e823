//! The prosthesis in the loop, natively: a trial's record moves the thigh
//! of the leg as a plant (TransfemoralLeg's model), the knee controller
//! (KneeController's) closes the loop around the plant's knee, or the knee
//! is passive. The models are the FMUs' own, stepped through the FMI
//! layer's instances in Rust (no FFI, no importer): a run here equals the
//! same loop over the FMUs in any master that exchanges as it does
//! (`tests/python/test_closed_loop.py` holds it bit for bit against FMPy).
//!
//! The exchange at each communication point t_k = start + k h
//! (Gauss–Seidel): the record at the playback's time, t_(k−1) + h as an
//! FMU's time runs (GaitPlayback's natural cubic spline, the one its
//! `interpolation` = 3 plays) and α1's time derivative to the plant; the plant's knee angle and velocity, the thigh's angle and
//! velocity and the load (F2, where the record has force) to the
//! controller, which steps; its torque to the plant, which steps.

use crate::Params;
use crate::controller_fmu::KneeController;
use crate::fmi::instance::{Instance, InterfaceType};
use crate::fmi::model::Model;
use crate::fmi::status::Failure;
use crate::fmi::variables::Kind;
use crate::leg_fmu::Leg;
use crate::model::gait_phase::{NormalGait, PhaseGains};
use crate::playback::variables::SIGNALS;
use crate::playback::{Interpolation, Record};

/// What the loop runs on: the record, the window, the subject.
#[derive(Debug, Clone, Copy)]
pub struct LoopTrial<'a> {
    pub record: &'a Record,
    /// The window, s: from a heel strike to a later one.
    pub start: f64,
    pub end: f64,
    /// The subject's segments (the plant's m1 … L2), None for the plant's
    /// defaults.
    pub params: Option<&'a Params>,
    /// The body mass the controller's load thresholds are fractions of
    /// the weight of, kg (None: the controller's default).
    pub body_mass: Option<f64>,
    /// Whether the record's force drives the plant (grf_point = 2) and is
    /// the controller's load.
    pub force: bool,
}

/// The knee in the loop.
#[derive(Debug, Clone, PartialEq)]
pub enum LoopKnee {
    /// KneeController in a mode (1: phase-based, 2: finite-state) with its
    /// defaults but for `parameters` (by name), no damper on the plant.
    Controlled {
        mode: i32,
        parameters: Vec<(&'static str, f64)>,
    },
    /// No actuator: a damper β2 (N·m·s/rad) on the plant, no torque.
    Passive { beta2: f64 },
}

/// One communication point's results, after the step that ends there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopRow {
    pub time: f64,
    pub knee_angle: f64,
    pub knee_torque: f64,
    /// The controller's phase code (1–4) and gait phase (rad).
    pub phase: i32,
    pub gait_phase: f64,
}

/// Why a loop could not run: the call and the model's own words.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the closed loop: {0}")]
pub struct LoopError(String);

impl From<Failure> for LoopError {
    fn from(f: Failure) -> Self {
        LoopError(f.message)
    }
}

/// The column of a played signal in a record.
fn column(name: &str) -> usize {
    SIGNALS
        .iter()
        .position(|s| s.name == name)
        .expect("a played signal")
}

/// Sets a variable of `M` by name (a Real, or an Integer code).
fn set<M: Model>(instance: &mut Instance<M>, name: &str, value: f64) -> Result<(), LoopError> {
    let table = M::VARIABLES;
    let v = table
        .by_name(name)
        .ok_or_else(|| LoopError(format!("no variable {name}")))?;
    let vr = table.value_reference(v);
    match v.kind {
        Kind::Choice { .. } => instance.set_integer(&[vr], &[value as i32])?,
        _ => instance.set_real(&[vr], &[value])?,
    };
    Ok(())
}

/// The value references of variables of `M`'s table, by name.
fn references<M: Model, const N: usize>(names: [&str; N]) -> [u32; N] {
    let table = M::VARIABLES;
    names.map(|n| table.value_reference(table.by_name(n).expect("a variable of the table")))
}

/// The signals the record plays into the plant, in the plant's names; the
/// first five move the thigh, the last four are the ground's force.
const PLAYED: [&str; 9] = [
    "theta1", "omega1", "alpha1", "hip_ax", "hip_ay", "F1", "F2", "cop_dx", "cop_dy",
];
const THIGH: usize = 5;
/// Where in [`PLAYED`] θ1, ω1, α1 and F2 are.
const THETA1: usize = 0;
const OMEGA1: usize = 1;
const ALPHA1: usize = 2;
const F2: usize = 6;

/// The subject's segments as the plant's parameters, by name.
pub fn segment_values(p: &Params) -> [(&'static str, f64); 8] {
    [
        ("m1", p.m1),
        ("r1", p.r1),
        ("I1", p.i1),
        ("L1", p.l1),
        ("m2", p.m2),
        ("r2", p.r2),
        ("I2", p.i2),
        ("L2", p.l2),
    ]
}

/// The plant's start at a time of the record: the thigh's angle, the
/// shank's angle and velocity (the record's, played as the loop plays it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantStart {
    pub theta1: f64,
    pub theta2: f64,
    pub omega2: f64,
}

impl PlantStart {
    /// The start at `t`: the record's thigh and shank; a prosthesis cannot
    /// hyperextend, so a recorded knee below 0 starts on its stop.
    pub fn of(record: &Record, t: f64) -> Self {
        let at = |name: &str| record.at(column(name), t, Interpolation::Cubic)[0];
        let theta1 = at("theta1");
        let knee = (theta1 - at("theta2")).max(0.0);
        PlantStart {
            theta1,
            theta2: theta1 - knee,
            omega2: at("omega2"),
        }
    }
}

/// The loop over the window at communication step `step` (s).
pub fn run(trial: &LoopTrial, knee_setup: &LoopKnee, step: f64) -> Result<Vec<LoopRow>, LoopError> {
    let record = trial.record;
    let quiet = || Box::new(|_, _: &str, _: &str| {});
    let mut plant: Instance<Leg> =
        Instance::new("leg", InterfaceType::CoSimulation, false, quiet());
    let mut controller: Instance<KneeController> =
        Instance::new("controller", InterfaceType::CoSimulation, false, quiet());
    let start = trial.start;
    plant.setup_experiment(None, start, None)?;
    controller.setup_experiment(None, start, None)?;
    let PlantStart {
        theta1,
        theta2,
        omega2,
    } = PlantStart::of(record, start);
    let beta2 = match knee_setup {
        LoopKnee::Controlled { .. } => 0.0,
        LoopKnee::Passive { beta2 } => *beta2,
    };
    let mut plant_values = vec![
        ("theta1", theta1),
        ("theta2_start", theta2),
        ("omega2_start", omega2),
        ("beta2", beta2),
    ];
    if let Some(p) = trial.params {
        plant_values.extend(segment_values(p));
    }
    if trial.force {
        plant_values.push(("grf_point", 2.0));
    }
    for (name, value) in plant_values {
        set(&mut plant, name, value)?;
    }
    if let LoopKnee::Controlled { mode, parameters } = knee_setup {
        set(&mut controller, "mode", f64::from(*mode))?;
        for &(name, value) in parameters {
            set(&mut controller, name, value)?;
        }
    }
    if let Some(mass) = trial.body_mass {
        set(&mut controller, "body_mass", mass)?;
    }
    plant.enter_initialization_mode()?;
    controller.enter_initialization_mode()?;
    plant.exit_initialization_mode()?;
    controller.exit_initialization_mode()?;

    // Everything looked up by name once: the loop runs thousands of steps
    // (and a tuning hundreds of loops).
    let played_signals = if trial.force { PLAYED.len() } else { THIGH };
    let columns = PLAYED.map(column);
    let plant_inputs = references::<Leg, 9>(PLAYED);
    let [knee_angle, knee_velocity, knee_torque_input] =
        references::<Leg, 3>(["knee_angle", "knee_velocity", "knee_torque"]);
    let controller_inputs = references::<KneeController, 5>([
        "knee_angle",
        "knee_velocity",
        "load",
        "thigh_angle",
        "thigh_velocity",
    ]);
    let [knee_torque, gait_phase] = references::<KneeController, 2>(["knee_torque", "gait_phase"]);
    let [phase_vr] = references::<KneeController, 1>(["phase"]);
    let steps = ((trial.end - start) / step).round() as usize;
    let mut rows = Vec::with_capacity(steps);
    // The record is played at the playback's time, which runs as an FMU's
    // does: the communication point before plus the step (in the last bits
    // not start + k h, the master's point).
    let mut played = start;
    let (mut knee, mut one) = ([0.0; 2], [0.0]);
    for k in 0..steps {
        let now = start + k as f64 * step;
        let samples = columns.map(|c| record.at(c, played, Interpolation::Cubic));
        let values = samples.map(|s| s[0]);
        plant.set_real(&plant_inputs[..played_signals], &values[..played_signals])?;
        plant.set_real_input_derivatives(&[plant_inputs[ALPHA1]], &[1], &[samples[ALPHA1][1]])?;
        plant.get_real(&[knee_angle, knee_velocity], &mut knee)?;
        let load = if trial.force { values[F2] } else { 0.0 };
        controller.set_real(
            &controller_inputs,
            &[knee[0], knee[1], load, values[THETA1], values[OMEGA1]],
        )?;
        controller.do_step(now, step)?;
        let torque = match knee_setup {
            LoopKnee::Controlled { .. } => {
                controller.get_real(&[knee_torque], &mut one)?;
                one[0]
            }
            LoopKnee::Passive { .. } => 0.0,
        };
        plant.set_real(&[knee_torque_input], &[torque])?;
        plant.do_step(now, step)?;
        played = now + step;
        let mut phase = [0];
        controller.get_integer(&[phase_vr], &mut phase)?;
        plant.get_real(&[knee_angle], &mut one)?;
        let angle = one[0];
        controller.get_real(&[gait_phase], &mut one)?;
        rows.push(LoopRow {
            time: now + step,
            knee_angle: angle,
            knee_torque: torque,
            phase: phase[0],
            gait_phase: one[0],
        });
    }
    Ok(rows)
}

/// A loop's knee angle against the record's over a window: RMSE, the
/// largest difference and where (as a fraction of the window), rad.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Score {
    pub rmse: f64,
    pub largest: f64,
    pub largest_at: f64,
}

/// The record's knee angle θ1 − θ2 at t (linear between its samples).
pub fn recorded_knee(record: &Record, t: f64) -> f64 {
    record.at(column("theta1"), t, Interpolation::Linear)[0]
        - record.at(column("theta2"), t, Interpolation::Linear)[0]
}

/// The rows' knee angle against the record's, over [from, to].
pub fn score(record: &Record, rows: &[LoopRow], from: f64, to: f64) -> Score {
    let mut sum = 0.0;
    let mut n = 0usize;
    let (mut largest, mut largest_at) = (0.0f64, 0.0);
    for r in rows.iter().filter(|r| r.time >= from && r.time <= to) {
        let e = r.knee_angle - recorded_knee(record, r.time);
        sum += e * e;
        n += 1;
        if e.abs() > largest {
            largest = e.abs();
            largest_at = (r.time - from) / (to - from);
        }
    }
    Score {
        rmse: (sum / n.max(1) as f64).sqrt(),
        largest,
        largest_at,
    }
}

/// The normal-gait floor of a stride [heel strike, next heel strike]:
/// Winter's normal knee over the stride, shifted by at most ±10 % of it to
/// fit the record's knee best, sampled every `step`; its RMSE, rad. No
/// controller that tracks a normal curve without knowing the patient comes
/// closer.
pub fn normal_floor(record: &Record, from: f64, to: f64, step: f64) -> f64 {
    let normal = NormalGait::winter();
    let n = ((to - from) / step).round() as usize;
    // The record's knee and its stride fraction at each sample, once for
    // all 81 shifts.
    let samples: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let t = from + k as f64 * step;
            ((t - from) / (to - from), recorded_knee(record, t))
        })
        .collect();
    (0..=80)
        .map(|i| {
            let shift = -0.1 + 0.2 * i as f64 / 80.0;
            let sum: f64 = samples
                .iter()
                .map(|&(u, knee)| (normal.knee_at((u + shift).rem_euclid(1.0)).0 - knee).powi(2))
                .sum();
            (sum / (n + 1) as f64).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The phase changes of the rows in a window, in order: the phases the
/// controller went through.
pub fn phases(rows: &[LoopRow], from: f64, to: f64) -> Vec<i32> {
    let mut out: Vec<i32> = Vec::new();
    for r in rows.iter().filter(|r| r.time >= from && r.time <= to) {
        if out.last() != Some(&r.phase) {
            out.push(r.phase);
        }
    }
    out
}

/// The controller parameters tuning fits, with their bounds: the
/// impedance's stiffness and damping, and the reference knee's scale and
/// shift along the stride (the patient's knee against the normal one).
pub const TUNED: [(&str, f64, f64); 4] = [
    ("phase_stiffness", 50.0, 3000.0),
    ("phase_damping", 0.5, 60.0),
    ("reference_scale", 0.5, 1.5),
    ("reference_shift", -0.2, 0.2),
];

/// The start of the tuning: the controller's defaults, in [`TUNED`]'s order.
const TUNED_START: [f64; 4] = {
    let d = PhaseGains::DEFAULT;
    [d.stiffness, d.damping, d.reference_scale, d.reference_shift]
};

/// A tuning's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Tuning {
    /// The fitted parameters, by name.
    pub parameters: Vec<(&'static str, f64)>,
    /// The objective at the start and at the fit: the mean over the trials
    /// of the knee angle's RMSE over their fitted strides, rad.
    pub start_rmse: f64,
    pub rmse: f64,
    pub evaluations: usize,
}

/// The most loops a tuning runs by default.
pub const TUNING_EVALUATIONS: usize = 200;

/// A trial and the window tuning fits it on (heel strike to a later one).
#[derive(Debug, Clone, Copy)]
pub struct FitWindow<'a> {
    pub trial: LoopTrial<'a>,
    pub from: f64,
    pub to: f64,
}

/// The strides a tuning fits and those it judges the fit on: the first
/// half of the complete strides fitted (the first, with two), the others
/// judged; where there is one stride, it is both (the error is then the
/// fit's own, not a prediction).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StrideSplit {
    pub fitted: Vec<(f64, f64)>,
    pub judged: Vec<(f64, f64)>,
}

impl StrideSplit {
    /// The split of `strides` (heel strike, next heel strike), None
    /// without one.
    pub fn of(strides: &[(f64, f64)]) -> Option<Self> {
        let split = (strides.len() / 2).max(1);
        let fitted = strides.get(..split)?.to_vec();
        let judged = match &strides[split..] {
            [] => fitted.clone(),
            rest => rest.to_vec(),
        };
        Some(StrideSplit { fitted, judged })
    }

    /// Whether the judged strides are the fitted ones (one stride).
    pub fn judged_is_fitted(&self) -> bool {
        self.judged == self.fitted
    }

    fn window(strides: &[(f64, f64)]) -> (f64, f64) {
        (strides[0].0, strides[strides.len() - 1].1)
    }
}

/// A fitted trial's scores with the fit: over its fitted and its judged
/// strides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judged {
    pub fitted: Score,
    pub judged: Score,
}

/// [`tune`] over every trial's fitted strides together, then each trial
/// run with the fit and scored over its fitted and its judged strides.
pub fn tune_and_judge(
    trials: &[(LoopTrial, &StrideSplit)],
    step: f64,
    max_evaluations: usize,
) -> Result<(Tuning, Vec<Judged>), LoopError> {
    let windows: Vec<FitWindow> = trials
        .iter()
        .map(|&(trial, split)| {
            let (from, to) = StrideSplit::window(&split.fitted);
            FitWindow { trial, from, to }
        })
        .collect();
    let fit = tune(&windows, step, max_evaluations)?;
    let knee = LoopKnee::Controlled {
        mode: 1,
        parameters: fit.parameters.clone(),
    };
    let mut judged = Vec::with_capacity(trials.len());
    for &(trial, split) in trials {
        let (fitted_from, fitted_to) = StrideSplit::window(&split.fitted);
        let (judged_from, judged_to) = StrideSplit::window(&split.judged);
        let trial = LoopTrial {
            end: fitted_to.max(judged_to),
            ..trial
        };
        let rows = run(&trial, &knee, step)?;
        judged.push(Judged {
            fitted: score(trial.record, &rows, fitted_from, fitted_to),
            judged: score(trial.record, &rows, judged_from, judged_to),
        });
    }
    Ok((fit, judged))
}

/// What [`tune`] fits and how, in words (for a report).
pub fn tuning_method(step: f64, max_evaluations: usize) -> String {
    let ranges: Vec<String> = TUNED
        .iter()
        .map(|(name, lo, hi)| {
            let unit = KneeController::VARIABLES
                .by_name(name)
                .and_then(|v| v.real())
                .map_or("", |r| r.unit);
            let unit = if unit == "1" {
                String::new()
            } else {
                format!(" {unit}")
            };
            format!("{name} in [{lo}, {hi}]{unit}")
        })
        .collect();
    format!(
        "Nelder-Mead on the knee angle's RMSE over the fitted strides, the phase-based mode in the loop at {} ms, {} (the shift in strides), from the defaults, at most {max_evaluations} loops; deterministic (no random seed)",
        step * 1e3,
        ranges.join(", ")
    )
}

/// Fits [`TUNED`] to the knee of every window's trial through the loop
/// (the phase-based mode at communication step `step`): Nelder–Mead on
/// the mean RMSE, in coordinates scaled to the bounds (each from 0 to 1,
/// clamped), from the defaults, an initial simplex of a tenth of each
/// range, at most `max_evaluations` loops per trial; no randomness, so one
/// input gives one result. The trials of an evaluation run on threads.
pub fn tune(windows: &[FitWindow], step: f64, max_evaluations: usize) -> Result<Tuning, LoopError> {
    let to_value = |x: &[f64; 4]| -> Vec<(&'static str, f64)> {
        TUNED
            .iter()
            .zip(x)
            .map(|(&(name, lo, hi), &u)| (name, lo + u.clamp(0.0, 1.0) * (hi - lo)))
            .collect()
    };
    let objective = |x: &[f64; 4]| -> Result<f64, LoopError> {
        let knee = LoopKnee::Controlled {
            mode: 1,
            parameters: to_value(x),
        };
        let scores: Vec<Result<f64, LoopError>> = std::thread::scope(|scope| {
            let handles: Vec<_> = windows
                .iter()
                .map(|w| {
                    let knee = &knee;
                    scope.spawn(move || {
                        let trial = LoopTrial {
                            end: w.to,
                            ..w.trial
                        };
                        let rows = run(&trial, knee, step)?;
                        Ok(score(w.trial.record, &rows, w.from, w.to).rmse)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a loop does not panic"))
                .collect()
        });
        let mut sum = 0.0;
        for s in scores {
            sum += s?;
        }
        Ok(sum / windows.len().max(1) as f64)
    };
    let start: [f64; 4] = std::array::from_fn(|i| {
        let (_, lo, hi) = TUNED[i];
        (TUNED_START[i] - lo) / (hi - lo)
    });
    let start_rmse = objective(&start)?;
    let (best, rmse, evaluations) = nelder_mead(start, start_rmse, objective, max_evaluations)?;
    Ok(Tuning {
        parameters: to_value(&best),
        start_rmse,
        rmse,
        evaluations,
    })
}

/// Nelder–Mead (reflection 1, expansion 2, contraction ½, shrink ½) from
/// `start` (its value `f0`) with a simplex of 0.1 along each axis, until
/// the values span less than 1e-7 or `max` evaluations. Written here: a
/// four-parameter fit needs no optimisation crate, and this one stops on
/// the loop's own errors.
fn nelder_mead<const N: usize>(
    start: [f64; N],
    f0: f64,
    mut f: impl FnMut(&[f64; N]) -> Result<f64, LoopError>,
    max: usize,
) -> Result<([f64; N], f64, usize), LoopError> {
    let mut simplex: Vec<([f64; N], f64)> = vec![(start, f0)];
    for i in 0..N {
        let mut x = start;
        x[i] = if x[i] + 0.1 <= 1.0 {
            x[i] + 0.1
        } else {
            x[i] - 0.1
        };
        simplex.push((x, f(&x)?));
    }
    let mut evaluations = N + 1;
    let along = |a: &[f64; N], b: &[f64; N], t: f64| -> [f64; N] {
        std::array::from_fn(|i| (a[i] + t * (b[i] - a[i])).clamp(0.0, 1.0))
    };
    while evaluations < max {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if simplex[N].1 - simplex[0].1 < 1e-7 {
            break;
        }
        let centroid: [f64; N] =
            std::array::from_fn(|i| simplex[..N].iter().map(|p| p.0[i]).sum::<f64>() / N as f64);
        let worst = simplex[N];
        let reflected = along(&centroid, &worst.0, -1.0);
        let fr = f(&reflected)?;
        evaluations += 1;
        if fr < simplex[0].1 {
            let expanded = along(&centroid, &worst.0, -2.0);
            let fe = f(&expanded)?;
            evaluations += 1;
            simplex[N] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < simplex[N - 1].1 {
            simplex[N] = (reflected, fr);
        } else {
            let contracted = along(&centroid, &worst.0, 0.5);
            let fc = f(&contracted)?;
            evaluations += 1;
            if fc < worst.1 {
                simplex[N] = (contracted, fc);
            } else {
                let best = simplex[0].0;
                for p in simplex.iter_mut().skip(1) {
                    p.0 = along(&best, &p.0, 0.5);
                    p.1 = f(&p.0)?;
                    evaluations += 1;
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok((simplex[0].0, simplex[0].1, evaluations))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nelder–Mead finds a quadratic's minimum inside the box.
    #[test]
    fn nelder_mead_finds_a_quadratics_minimum() {
        let target = [0.3, 0.7];
        let f = |x: &[f64; 2]| -> Result<f64, LoopError> {
            Ok((x[0] - target[0]).powi(2) + 4.0 * (x[1] - target[1]).powi(2))
        };
        let start = [0.5, 0.5];
        let (x, value, n) = nelder_mead(start, f(&start).unwrap(), f, 400).unwrap();
        assert!(
            (x[0] - 0.3).abs() < 1e-3 && (x[1] - 0.7).abs() < 1e-3,
            "{x:?} after {n}"
        );
        assert!(value < 1e-6);
    }
}
