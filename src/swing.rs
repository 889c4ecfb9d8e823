//! The passive swing study: the leg as a plant ([`crate::plant`]) with the
//! thigh moving as recorded, from toe-off to the next heel strike, the
//! shank swinging under gravity, the thigh's motion and the knee's damper
//! and spring (no force on the foot in swing, no actuator). For each knee
//! it reports what a prosthetist reads off a swing: the peak flexion and
//! its time, the knee angle at heel strike, when the knee reaches full
//! extension, and the error against the recorded knee angle. The round
//! trip feeds the record's own inverse torque (the knee model, the same
//! β2) to the plant and must give the record back.
//!
//! How the record drives the plant between its samples: the thigh's
//! acceleration, the hip's accelerations and the torque move linearly from
//! one sample to the next (a first-order hold, the derivative a forward
//! difference) and the thigh's angle and velocity follow the acceleration
//! from each sample, as `TransfemoralLeg.fmu` takes inputs with their
//! derivatives. The integrator is the FMU's (RK4 on substeps of
//! [`SUBSTEP`], events located to 1e-12 s).

use crate::gait::{GaitEvents, Kinematics};
use crate::model::{KneeJoint, KneeMode, ModelError, Params};
use crate::plant::{self, InputPath, InputValues, Path, Plant, StepFailure, input};
use thiserror::Error;

/// The integrator's substep (s): the FMU's default `max_substep`.
pub(crate) const SUBSTEP: f64 = 5e-4;

/// The dampers `knee swing` tries by default, N·m·s/rad.
pub const STUDY_BETA2: [f64; 7] = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];

/// Output points per record interval: the grid the trajectory and its
/// peak are read on (1.43 ms on Winter's record).
pub(crate) const OUTPUTS_PER_SAMPLE: usize = 10;

/// Why a swing could not be studied.
#[derive(Debug, Error)]
pub enum SwingError {
    /// The record has no toe-off followed by a heel strike.
    #[error("{source_name}: no swing to study: {reason}")]
    NoSwing { source_name: String, reason: String },
    /// A knee setting outside its range.
    #[error("invalid {name} = {value:?}: {reason}")]
    Setting {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The plant could not be integrated.
    #[error("the swing with {knee} could not be integrated: {reason}")]
    Integration { knee: String, reason: String },
}

/// A record with the swing to study: samples `toe_off ..= heel_strike`.
#[derive(Debug, Clone)]
pub struct SwingRecord {
    pub kinematics: Kinematics,
    pub toe_off: usize,
    pub heel_strike: usize,
    /// Where the record came from, for messages.
    pub source_name: String,
}

impl SwingRecord {
    /// The first toe-off that a heel strike follows, and that heel strike.
    pub fn from_events(
        kinematics: Kinematics,
        events: &GaitEvents,
        source_name: &str,
    ) -> Result<Self, SwingError> {
        let heel_strikes = events.heel_strikes();
        let swing = events
            .toe_offs()
            .into_iter()
            .find_map(|t| heel_strikes.iter().find(|&&h| h > t).map(|&h| (t, h)));
        let Some((toe_off, heel_strike)) = swing else {
            return Err(SwingError::NoSwing {
                source_name: source_name.into(),
                reason: format!(
                    "its events are {} toe-off(s) and {} heel strike(s), and no toe-off has a heel strike after it",
                    events.toe_offs().len(),
                    heel_strikes.len()
                ),
            });
        };
        Self::new(kinematics, toe_off, heel_strike, source_name)
    }

    /// The swing between the samples nearest to the times of a toe-off and
    /// the next heel strike (s), e.g. from `knee analyze`'s summary.
    pub fn from_times(
        kinematics: Kinematics,
        toe_off: f64,
        heel_strike: f64,
        source_name: &str,
    ) -> Result<Self, SwingError> {
        let time = &kinematics.time;
        let (first, last) = (time[0], time[time.len() - 1]);
        let nearest = |t: f64| {
            (0..time.len())
                .min_by(|&a, &b| (time[a] - t).abs().total_cmp(&(time[b] - t).abs()))
                .unwrap_or(0)
        };
        for (what, t) in [("toe-off", toe_off), ("heel strike", heel_strike)] {
            if !(t >= first && t <= last) {
                return Err(SwingError::NoSwing {
                    source_name: source_name.into(),
                    reason: format!(
                        "its {what} at t = {t} s is outside the record ({first} s to {last} s)"
                    ),
                });
            }
        }
        let (toe_off, heel_strike) = (nearest(toe_off), nearest(heel_strike));
        Self::new(kinematics, toe_off, heel_strike, source_name)
    }

    fn new(
        kinematics: Kinematics,
        toe_off: usize,
        heel_strike: usize,
        source_name: &str,
    ) -> Result<Self, SwingError> {
        if heel_strike < toe_off + 2 {
            return Err(SwingError::NoSwing {
                source_name: source_name.into(),
                reason: format!(
                    "the swing from sample {toe_off} to {heel_strike} has fewer than 3 samples"
                ),
            });
        }
        Ok(SwingRecord {
            kinematics,
            toe_off,
            heel_strike,
            source_name: source_name.into(),
        })
    }

    /// The swing's sample indices.
    pub fn samples(&self) -> std::ops::RangeInclusive<usize> {
        self.toe_off..=self.heel_strike
    }

    /// The recorded knee flexion φ = θ1 − θ2 over the swing, rad.
    pub fn recorded_flexion(&self) -> Vec<f64> {
        let k = &self.kinematics;
        self.samples().map(|i| k.theta1[i] - k.theta2[i]).collect()
    }

    /// The swing's times after toe-off, s.
    pub fn times(&self) -> Vec<f64> {
        let t = &self.kinematics.time;
        self.samples().map(|i| t[i] - t[self.toe_off]).collect()
    }

    /// The plant's inputs at sample `i` with a knee torque.
    fn inputs(&self, i: usize, torque: f64) -> InputValues {
        let k = &self.kinematics;
        let mut u = [0.0; input::COUNT];
        u[input::THETA1] = k.theta1[i];
        u[input::OMEGA1] = k.omega1[i];
        u[input::ALPHA1] = k.alpha1[i];
        u[input::HIP_AX] = k.hip_ax[i];
        u[input::HIP_AY] = k.hip_ay[i];
        u[input::KNEE_TORQUE] = torque;
        u
    }
}

/// What a swing shows, from a simulated or the recorded knee angle. Times
/// are after toe-off (s), angles knee flexion (rad, 0 at full extension).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingFigures {
    pub peak_flexion: f64,
    pub peak_time: f64,
    /// The knee angle at the heel strike that ends the swing.
    pub flexion_at_heel_strike: f64,
    /// When the knee first reaches full extension after its peak (the
    /// plant: an event on the extension stop, whether it locks there or
    /// not; the record: crosses φ = 0, linearly interpolated); None if not
    /// before heel strike.
    pub full_extension_time: Option<f64>,
}

/// The peak of sampled values (time, value): the largest sample refined by
/// the parabola through it and its neighbours (second order in the grid).
fn peak(points: &[(f64, f64)]) -> (f64, f64) {
    let i = (0..points.len())
        .max_by(|&a, &b| points[a].1.total_cmp(&points[b].1))
        .unwrap_or(0);
    if i == 0 || i + 1 == points.len() {
        return (points[i].0, points[i].1);
    }
    let ((t0, y0), (t1, y1), (t2, y2)) = (points[i - 1], points[i], points[i + 1]);
    // The vertex of the parabola through the three points.
    let (d0, d2) = (t0 - t1, t2 - t1);
    let (s0, s2) = ((y0 - y1) / d0, (y2 - y1) / d2);
    let a = (s2 - s0) / (d2 - d0);
    let b = s0 - a * d0;
    if a >= 0.0 {
        return (t1, y1);
    }
    let dt = (-b / (2.0 * a)).clamp(d0, d2);
    (t1 + dt, y1 + b * dt + a * dt * dt)
}

impl SwingFigures {
    /// The recorded swing's figures.
    pub fn of_record(record: &SwingRecord) -> Self {
        let points: Vec<(f64, f64)> = record
            .times()
            .into_iter()
            .zip(record.recorded_flexion())
            .collect();
        let (peak_time, peak_flexion) = peak(&points);
        let full_extension_time = points
            .windows(2)
            .filter(|w| w[0].0 >= peak_time)
            .find(|w| w[0].1 > 0.0 && w[1].1 <= 0.0)
            .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1));
        SwingFigures {
            peak_flexion,
            peak_time,
            flexion_at_heel_strike: points[points.len() - 1].1,
            full_extension_time,
        }
    }
}

/// One simulated swing.
#[derive(Debug, Clone)]
pub struct Swing {
    pub knee: KneeJoint,
    /// The knee flexion on the output grid: (time after toe-off s, rad).
    pub trajectory: Vec<(f64, f64)>,
    pub figures: SwingFigures,
    /// Against the recorded knee angle at the samples, rad.
    pub rmse: f64,
    pub max_error: f64,
}

/// A knee's settings in words, for messages and tables.
pub fn describe(knee: &KneeJoint) -> String {
    if knee.stiffness == 0.0 {
        format!("beta2 = {}", knee.beta2)
    } else {
        format!(
            "beta2 = {}, stiffness = {} N·m/rad about {} rad",
            knee.beta2, knee.stiffness, knee.rest_flexion
        )
    }
}

fn check(knee: &KneeJoint) -> Result<(), SwingError> {
    let settings = [
        (
            "beta2",
            knee.beta2,
            "the damper must be finite and not negative",
        ),
        (
            "stiffness",
            knee.stiffness,
            "the spring must be finite and not negative",
        ),
        (
            "restitution",
            knee.restitution,
            "must be finite and not negative",
        ),
    ];
    for (name, value, reason) in settings {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SwingError::Setting {
                name,
                value,
                reason,
            });
        }
    }
    if !knee.rest_flexion.is_finite() {
        return Err(SwingError::Setting {
            name: "rest_flexion",
            value: knee.rest_flexion,
            reason: "must be finite",
        });
    }
    if knee.restitution > 1.0 {
        return Err(SwingError::Setting {
            name: "restitution",
            value: knee.restitution,
            reason: "above 1 an impact would add energy",
        });
    }
    Ok(())
}

/// Swings the shank from the record's state at toe-off with the thigh as
/// recorded; `torque` (one value per swing sample) drives the knee, none:
/// a passive knee.
pub fn simulate(
    params: &Params,
    record: &SwingRecord,
    knee: KneeJoint,
    torque: Option<&[f64]>,
) -> Result<Swing, SwingError> {
    params.validate()?;
    check(&knee)?;
    let plant = Plant {
        params: *params,
        knee,
    };
    let k = &record.kinematics;
    let (first, t0) = (record.toe_off, k.time[record.toe_off]);
    let torque_at = |i: usize| torque.map_or(0.0, |t| t[i - first]);
    let fail = |reason: String| SwingError::Integration {
        knee: describe(&knee),
        reason,
    };
    let mut x = [k.theta2[first], k.omega2[first]];
    let mut mode = KneeMode::Free;
    let mut trajectory = vec![(0.0, k.theta1[first] - x[0])];
    let mut extended_at = None;
    for i in first..record.heel_strike {
        let h = k.time[i + 1] - k.time[i];
        let (start, end) = (
            record.inputs(i, torque_at(i)),
            record.inputs(i + 1, torque_at(i + 1)),
        );
        let mut derivatives = [0.0; input::COUNT];
        for c in [
            input::ALPHA1,
            input::HIP_AX,
            input::HIP_AY,
            input::KNEE_TORQUE,
        ] {
            derivatives[c] = (end[c] - start[c]) / h;
        }
        let path = InputPath { start, derivatives };
        for j in 0..OUTPUTS_PER_SAMPLE {
            let (a, b) = (
                h * j as f64 / OUTPUTS_PER_SAMPLE as f64,
                h * (j + 1) as f64 / OUTPUTS_PER_SAMPLE as f64,
            );
            let part = InputPath {
                start: path.at(a),
                derivatives,
            };
            let since_toe_off = k.time[i] - t0 + a;
            // An event that leaves the knee on its extension stop: an
            // impact there (locked or not) or a lock (the handler puts the
            // shank on the stop exactly, φ = 0).
            let mut note_extension = |tau: f64, flexion: f64, _: KneeMode| {
                if flexion.abs() <= 1e-12 && extended_at.is_none() {
                    extended_at = Some(since_toe_off + tau);
                }
            };
            (x, mode, _) = plant::step(&plant, &part, x, mode, (b - a, SUBSTEP, t0), &mut note_extension)
                .map_err(|f| match f {
                    StepFailure::NotFinite { time } => {
                        fail(format!("the shank's state is not finite {time} s after toe-off"))
                    }
                    StepFailure::TooLong { substeps } => {
                        fail(format!("a record interval needs {substeps:e} substeps"))
                    }
                    StepFailure::Chatter { time } => fail(format!(
                        "the knee chatters on its stop {time} s after toe-off (set the restitution to 0)"
                    )),
                })?;
            let theta1 = part.at(b - a)[input::THETA1];
            trajectory.push((since_toe_off + (b - a), theta1 - x[0]));
        }
    }
    let recorded = record.recorded_flexion();
    // The record's samples are every OUTPUTS_PER_SAMPLE-th point of the grid.
    let at_samples: Vec<f64> = trajectory
        .iter()
        .step_by(OUTPUTS_PER_SAMPLE)
        .map(|&(_, phi)| phi)
        .collect();
    let errors: Vec<f64> = at_samples
        .iter()
        .zip(&recorded)
        .map(|(a, b)| a - b)
        .collect();
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let max_error = errors.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
    let (peak_time, peak_flexion) = peak(&trajectory);
    Ok(Swing {
        knee,
        figures: SwingFigures {
            peak_flexion,
            peak_time,
            flexion_at_heel_strike: at_samples[at_samples.len() - 1],
            full_extension_time: extended_at.filter(|&t| t >= peak_time),
        },
        trajectory,
        rmse,
        max_error,
    })
}

/// The round trip: the knee torque the inverse model computes from the
/// record (damper `beta2`, no force in swing) drives the plant with the
/// same damper. Run without the extension stop: a marker-based knee angle
/// may pass full extension by a degree (Winter's reaches −0.96° just
/// before heel strike), which the inverse torque reproduces and a stop
/// would not let through.
pub fn round_trip(params: &Params, record: &SwingRecord, beta2: f64) -> Result<Swing, SwingError> {
    let inputs = record.kinematics.inputs(beta2, 0.0, 0.0, None);
    let torque = record
        .samples()
        .map(|i| Ok(params.evaluate(&inputs[i])?.tau2))
        .collect::<Result<Vec<f64>, ModelError>>()?;
    let knee = KneeJoint {
        beta2,
        extension_stop: None,
        ..KneeJoint::default()
    };
    simulate(params, record, knee, Some(&torque))
}

/// The study: the record's figures, one swing per knee, the round trip.
#[derive(Debug, Clone)]
pub struct SwingStudy {
    pub recorded: SwingFigures,
    pub swings: Vec<Swing>,
    pub round_trip: Swing,
}

impl SwingStudy {
    /// Every knee of `knees` on the record's swing; the round trip with
    /// `round_trip_beta2`.
    pub fn run(
        params: &Params,
        record: &SwingRecord,
        knees: &[KneeJoint],
        round_trip_beta2: f64,
    ) -> Result<Self, SwingError> {
        Ok(SwingStudy {
            recorded: SwingFigures::of_record(record),
            swings: knees
                .iter()
                .map(|&knee| simulate(params, record, knee, None))
                .collect::<Result<_, _>>()?,
            round_trip: round_trip(params, record, round_trip_beta2)?,
        })
    }

    /// The swing closest to the record (least RMSE).
    pub fn best(&self) -> Option<&Swing> {
        self.swings.iter().min_by(|a, b| a.rmse.total_cmp(&b.rmse))
    }
}
