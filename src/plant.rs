//! The leg as a plant, integrated: the shank's state equations under a
//! prescribed thigh in each knee mode, the event indicators, what happens
//! at an event, and the fixed-step integrator with its event location.
//! `TransfemoralLeg.fmu` (`leg_fmu`) steps with it in Co-Simulation and
//! the swing study (`swing`) runs it along a record. Pure: the equations
//! are the model's (`model::forward`).

use crate::model::{Drive, KneeJoint, KneeMode, LegState, Params, ShankPartials};

/// The plant's inputs, in this order (TransfemoralLeg's input value
/// references follow it).
pub mod input {
    pub const THETA1: usize = 0;
    pub const OMEGA1: usize = 1;
    pub const ALPHA1: usize = 2;
    pub const HIP_AX: usize = 3;
    pub const HIP_AY: usize = 4;
    pub const F1: usize = 5;
    pub const F2: usize = 6;
    pub const COP_DX: usize = 7;
    pub const COP_DY: usize = 8;
    pub const KNEE_TORQUE: usize = 9;
    pub const COUNT: usize = 10;
}

/// A knee that rebounds from a stop slower than this locks (rad/s): with a
/// restitution above 0, the rebounds shrink geometrically and would
/// otherwise take events without end (a Zeno run).
pub const LOCK_RATE: f64 = 1e-3;

/// Events are located to this width in time (s).
pub const EVENT_TIME_TOLERANCE: f64 = 1e-12;

/// More events than this inside one communication step are refused (the
/// knee chatters on a stop): the step is discarded.
pub const MAX_EVENTS_PER_STEP: usize = 1000;

/// More substeps than this in one communication step are refused: a step
/// of 10⁸ s at 0.5 ms would otherwise run for years (a master may pass any
/// finite step size). 10⁷ substeps take a few seconds.
pub const MAX_SUBSTEPS_PER_STEP: f64 = 1e7;

/// The inputs in [`input`] order.
pub type InputValues = [f64; input::COUNT];

/// The shank's states θ2, ω2.
pub type States = [f64; 2];

/// The segment parameters and the knee joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    pub params: Params,
    pub knee: KneeJoint,
}

fn drive(u: &InputValues) -> Drive {
    Drive {
        knee_torque: u[input::KNEE_TORQUE],
        hip_torque: 0.0,
        hip_ax: u[input::HIP_AX],
        hip_ay: u[input::HIP_AY],
        f1: u[input::F1],
        f2: u[input::F2],
        cop_dx: u[input::COP_DX],
        cop_dy: u[input::COP_DY],
    }
}

fn leg(u: &InputValues, x: &States) -> LegState {
    LegState {
        theta1: u[input::THETA1],
        theta2: x[0],
        omega1: u[input::OMEGA1],
        omega2: x[1],
    }
}

impl Plant {
    /// The shank's acceleration α2 and, on a stop, the stop's reaction λ
    /// (extension positive; 0 when free).
    pub fn acceleration(&self, u: &InputValues, x: &States, mode: KneeMode) -> (f64, f64) {
        let s = leg(u, x);
        let alpha1 = u[input::ALPHA1];
        match mode {
            KneeMode::Free => (
                self.params
                    .shank_acceleration(&self.knee, &s, alpha1, &drive(u)),
                0.0,
            ),
            _ => {
                let (alpha, reaction) =
                    self.params
                        .locked_leg(&self.knee, &s, Some(alpha1), &drive(u));
                (alpha[1], reaction)
            }
        }
    }

    /// ∂α2/∂(the shank's state, the inputs) in `mode`: free, the shank's
    /// row of eq. 17 differentiated; locked, α2 = α1.
    pub fn acceleration_partials(
        &self,
        u: &InputValues,
        x: &States,
        mode: KneeMode,
    ) -> ShankPartials {
        match mode {
            KneeMode::Free => self.params.shank_acceleration_partials(
                &self.knee,
                &leg(u, x),
                u[input::ALPHA1],
                &drive(u),
            ),
            _ => ShankPartials {
                alpha1: 1.0,
                ..ShankPartials::default()
            },
        }
    }

    /// The state derivatives [ω2, α2].
    pub fn derivatives(&self, u: &InputValues, x: &States, mode: KneeMode) -> States {
        [x[1], self.acceleration(u, x, mode).0]
    }

    /// The event indicators: free, the knee's distance to each stop (φ − φmin
    /// and φmax − φ); locked, the stop's reaction with the sign that holds it
    /// (−λ at the extension stop, λ at the flexion stop). An event where
    /// one goes from positive to zero or below.
    pub fn indicators(&self, u: &InputValues, x: &States, mode: KneeMode) -> [f64; 2] {
        let (phi, _) = leg(u, x).flexion();
        let to_flexion_stop = self.flexion_stop() - phi;
        // Without an extension stop its indicator never crosses.
        let to_extension_stop = self.knee.extension_stop.map_or(1.0, |stop| phi - stop);
        match mode {
            KneeMode::Free => [to_extension_stop, to_flexion_stop],
            KneeMode::AtExtensionStop => [-self.acceleration(u, x, mode).1, to_flexion_stop],
            KneeMode::AtFlexionStop => [to_extension_stop, self.acceleration(u, x, mode).1],
        }
    }

    fn flexion_stop(&self) -> f64 {
        self.knee.flexion_stop.unwrap_or(f64::INFINITY)
    }

    /// Handles an event at the inputs `u`: a knee reaching a stop moving
    /// into it takes the impact (and locks when the rebound is slower than
    /// [`LOCK_RATE`] and the stop's reaction holds it); a locked knee whose
    /// stop would have to pull is freed. Returns whether the states jumped.
    pub fn handle_event(&self, u: &InputValues, x: &mut States, mode: &mut KneeMode) -> bool {
        let before = *x;
        let omega1 = u[input::OMEGA1];
        // A few rounds at most: a lock that no longer holds frees the knee,
        // which may then be at its other stop's condition.
        for _ in 0..3 {
            match *mode {
                KneeMode::Free => {
                    let (phi, _) = leg(u, x).flexion();
                    let stop = if self.knee.extension_stop.is_some_and(|stop| phi <= stop) {
                        KneeMode::AtExtensionStop
                    } else if phi >= self.flexion_stop() {
                        KneeMode::AtFlexionStop
                    } else {
                        break;
                    };
                    // On the stop exactly (the integrator stopped within
                    // the event tolerance of it).
                    x[0] = u[input::THETA1] - self.knee.stop_flexion(stop).unwrap_or(0.0);
                    let rate = omega1 - x[1];
                    let into = match stop {
                        KneeMode::AtExtensionStop => rate < 0.0,
                        _ => rate > 0.0,
                    };
                    if into {
                        x[1] = self.params.knee_impact(&self.knee, &leg(u, x), true).omega2;
                    }
                    if (omega1 - x[1]).abs() > LOCK_RATE {
                        break; // it rebounds or moves away: free
                    }
                    let locked = [x[0], omega1];
                    let (_, reaction) = self.acceleration(u, &locked, stop);
                    if Params::stays_locked(stop, reaction) {
                        *x = locked;
                        *mode = stop;
                    }
                    break;
                }
                locked_mode => {
                    // A locked shank moves with the thigh: where the
                    // thigh's inputs jumped (a master's first step, a
                    // record set anew) it is put back on the stop first.
                    let stop = self.knee.stop_flexion(locked_mode).unwrap_or(0.0);
                    let on_stop = [u[input::THETA1] - stop, omega1];
                    let (_, reaction) = self.acceleration(u, &on_stop, locked_mode);
                    if Params::stays_locked(locked_mode, reaction) {
                        *x = on_stop;
                        break;
                    }
                    *mode = KneeMode::Free;
                }
            }
        }
        *x != before
    }
}

/// The inputs over a Co-Simulation step: held from its start with their
/// first derivatives where the master gave them (linear), and the thigh's
/// angle and velocity moving with its acceleration (so θ1, ω1, α1 stay one
/// motion: θ1's and ω1's own derivatives are ω1 and α1).
#[derive(Debug, Clone, Copy)]
pub struct InputPath {
    pub start: InputValues,
    pub derivatives: InputValues,
}

impl InputPath {
    /// The inputs at `tau` after the step's start.
    pub fn at(&self, tau: f64) -> InputValues {
        let (u, du) = (&self.start, &self.derivatives);
        let mut now = *u;
        for ((v, &d), &s) in now.iter_mut().zip(du).zip(u) {
            *v = s + d * tau;
        }
        let (theta, omega, alpha, jerk) = (
            u[input::THETA1],
            u[input::OMEGA1],
            u[input::ALPHA1],
            du[input::ALPHA1],
        );
        now[input::THETA1] = theta + tau * (omega + tau * (alpha / 2.0 + tau * jerk / 6.0));
        now[input::OMEGA1] = omega + tau * (alpha + tau * jerk / 2.0);
        now
    }
}

/// Why a Co-Simulation step could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    NotFinite {
        time: f64,
    },
    Chatter {
        time: f64,
    },
    /// The step needs more than [`MAX_SUBSTEPS_PER_STEP`] substeps.
    TooLong {
        substeps: f64,
    },
}

/// One classical Runge–Kutta step of length `dt` from `tau` in `mode`.
fn rk4(plant: &Plant, path: &InputPath, x: &States, mode: KneeMode, tau: f64, dt: f64) -> States {
    let f = |t: f64, x: &States| plant.derivatives(&path.at(t), x, mode);
    let add = |x: &States, k: &States, c: f64| [x[0] + c * k[0], x[1] + c * k[1]];
    let k1 = f(tau, x);
    let k2 = f(tau + dt / 2.0, &add(x, &k1, dt / 2.0));
    let k3 = f(tau + dt / 2.0, &add(x, &k2, dt / 2.0));
    let k4 = f(tau + dt, &add(x, &k3, dt));
    [
        x[0] + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// Whether an indicator crossed from `a` to `b` (from positive to zero or
/// below, or from negative to zero or above).
fn crossed(a: f64, b: f64) -> bool {
    (a > 0.0 && b <= 0.0) || (a < 0.0 && b >= 0.0)
}

/// The end of a located event: the smallest `s` in (0, dt] at which an
/// indicator that crossed over the substep has crossed, to
/// [`EVENT_TIME_TOLERANCE`] (the Illinois variant of regula falsi on the
/// integrator's own solution, the RK4 step of length s).
fn locate(
    plant: &Plant,
    path: &InputPath,
    x: &States,
    mode: KneeMode,
    tau: f64,
    dt: f64,
    [z0, z1]: [[f64; 2]; 2],
) -> f64 {
    let z_at = |s: f64, i: usize| {
        let xs = rk4(plant, path, x, mode, tau, s);
        plant.indicators(&path.at(tau + s), &xs, mode)[i]
    };
    let mut earliest = dt;
    for i in 0..2 {
        if !crossed(z0[i], z1[i]) {
            continue;
        }
        let (mut a, mut fa, mut b, mut fb) = (0.0, z0[i], earliest, z_at(earliest, i));
        if !crossed(fa, fb) {
            continue; // crosses only after an earlier indicator's event
        }
        let mut side = 0;
        for _ in 0..200 {
            if b - a <= EVENT_TIME_TOLERANCE {
                break;
            }
            let mut s = (a * fb - b * fa) / (fb - fa);
            if !(s > a && s < b) {
                s = 0.5 * (a + b);
            }
            let fs = z_at(s, i);
            if crossed(fa, fs) {
                (b, fb) = (s, fs);
                if side == -1 {
                    fa /= 2.0;
                }
                side = -1;
            } else {
                (a, fa) = (s, fs);
                if side == 1 {
                    fb /= 2.0;
                }
                side = 1;
            }
        }
        earliest = b;
    }
    earliest
}

/// A communication step of length `h`: the inputs may have jumped at its
/// start (a torque that frees a locked knee, a record's next sample), so
/// the knee settles at them first, then [`integrate`]. The events counted
/// include the settling when it changed the states or the mode (seen by
/// `on_event` at time 0).
pub fn step(
    plant: &Plant,
    path: &InputPath,
    mut x: States,
    mut mode: KneeMode,
    (h, max_substep, t0): (f64, f64, f64),
    on_event: &mut impl FnMut(f64, f64, KneeMode),
) -> Result<(States, KneeMode, usize), StepFailure> {
    let before = mode;
    let settled = plant.handle_event(&path.start, &mut x, &mut mode) || mode != before;
    if settled {
        on_event(0.0, path.start[input::THETA1] - x[0], mode);
    }
    let (x, mode, events) = integrate(plant, path, x, mode, (h, max_substep, t0), on_event)?;
    Ok((x, mode, events + usize::from(settled)))
}

/// Integrates a Co-Simulation step of length `h` from states `x` in `mode`
/// with substeps of at most `max_substep`, locating and handling every
/// event inside it. Returns the states, the mode and the number of events
/// at the step's end; `t0` only names times in a failure. `on_event` sees
/// each event: its time after the step's start, the knee's flexion and
/// mode after it.
pub fn integrate(
    plant: &Plant,
    path: &InputPath,
    mut x: States,
    mut mode: KneeMode,
    (h, max_substep, t0): (f64, f64, f64),
    on_event: &mut impl FnMut(f64, f64, KneeMode),
) -> Result<(States, KneeMode, usize), StepFailure> {
    let substeps = (h / max_substep).ceil().max(1.0);
    if substeps.is_nan() || substeps > MAX_SUBSTEPS_PER_STEP {
        return Err(StepFailure::TooLong { substeps });
    }
    let n = substeps as u64;
    let mut tau = 0.0;
    let mut events = 0;
    let mut k = 1;
    // The indicators at the substep's start: the last substep's end, or
    // computed anew after an event.
    let mut z0 = plant.indicators(&path.at(tau), &x, mode);
    while k <= n {
        // The substeps' ends on one grid from the step's start (no sum of
        // rounded lengths), the last exactly at h.
        let next = if k == n { h } else { h * k as f64 / n as f64 };
        let dt = next - tau;
        let xn = rk4(plant, path, &x, mode, tau, dt);
        if !(xn[0].is_finite() && xn[1].is_finite()) {
            return Err(StepFailure::NotFinite { time: t0 + tau });
        }
        let z1 = plant.indicators(&path.at(next), &xn, mode);
        if (0..2).any(|i| crossed(z0[i], z1[i])) {
            let s = locate(plant, path, &x, mode, tau, dt, [z0, z1]);
            x = rk4(plant, path, &x, mode, tau, s);
            tau = if s == dt { next } else { tau + s };
            let u = path.at(tau);
            plant.handle_event(&u, &mut x, &mut mode);
            on_event(tau, u[input::THETA1] - x[0], mode);
            events += 1;
            if events > MAX_EVENTS_PER_STEP {
                return Err(StepFailure::Chatter { time: t0 + tau });
            }
            if tau == next {
                k += 1;
            }
            z0 = plant.indicators(&path.at(tau), &x, mode);
            continue;
        }
        x = xn;
        tau = next;
        z0 = z1;
        k += 1;
    }
    Ok((x, mode, events))
}
