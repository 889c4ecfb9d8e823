//! A knee controller that follows the gait by its phase, measured from the
//! thigh: what an IMU on the socket sees (the thigh's angle θ1 and angular
//! velocity ω1). No FMI: KneeController's phase-based mode is a thin model
//! over this.
//!
//! The thigh's phase portrait, (θ1, ω1) normalised to a circle, turns once
//! per stride whatever the cadence or the subject (Villarreal, Quintero and
//! Gregg's phase variable): its angle
//!
//! ```text
//! p = atan2(−(ω1 − ω̄) / A_ω, (θ1 − θ̄) / A_θ)
//! ```
//!
//! read through Winter's stride gives the fraction s of the stride since
//! heel strike (0 to 1). Around heel strike the thigh is near its peak
//! flexion and barely moves, so its portrait says little there: the
//! estimate runs on at the stride frequency f and is pulled towards the
//! portrait's reading only as far as the portrait is informative at that
//! point of Winter's stride (a phase-locked loop whose lasting lead or lag
//! corrects f). The portrait keeps Winter's scales: a faster or slower
//! walk stretches it along ω1, which moves its angle but not the order of
//! the stride's points, and the loop's frequency absorbs the rest (a scale
//! that followed f fed the estimate back into its own reading, and walked
//! worse).
//!
//! The normal knee angle over the stride is Winter's (the reference
//! curve), tracked by an impedance with a velocity feed-forward:
//!
//! ```text
//! knee_torque = k (knee_angle − θ_ref(s)) + b (knee_velocity − θ_ref'(s) f),  limited to ±limit,
//! ```
//!
//! positive in extension; the reference may be fitted to a patient, scaled
//! and shifted along the stride ([`PhaseGains::reference_scale`],
//! [`PhaseGains::reference_shift`]). A thigh that moves too little for a stride (the
//! portrait's radius below [`PhaseGains::standing_radius`]) is standing:
//! the knee is held at [`PhaseGains::standing_flexion`] and the estimate
//! waits, to lock on again where walking resumes.

pub use crate::winter_stride::{
    STRIDE_INTERVAL, STRIDE_SAMPLES, WINTER_KNEE, WINTER_THIGH, WINTER_THIGH_VELOCITY,
};

const TAU: f64 = std::f64::consts::TAU;

/// The fraction in [0, 1).
fn wrapped(s: f64) -> f64 {
    let a = s.rem_euclid(1.0);
    if a >= 1.0 { 0.0 } else { a }
}

/// The difference a − b of fractions taken the short way round, in
/// (−½, ½].
fn turned(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    if d > 0.5 { d - 1.0 } else { d }
}

/// Normal gait as the controller knows it, from one stride: the thigh's
/// portrait (its centre and half-ranges), the stride fraction at each
/// portrait angle and how informative the portrait is there, the knee over
/// the stride and the stride's events.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalGait {
    pub thigh_centre: f64,
    pub thigh_amplitude: f64,
    pub velocity_centre: f64,
    pub velocity_amplitude: f64,
    /// The stride frequency, 1 / the period (strides per second).
    pub frequency: f64,
    /// The portrait angles of the stride's samples, increasing, and the
    /// stride fraction at each (unwrapped: increasing too).
    angle: [f64; STRIDE_SAMPLES],
    fraction: [f64; STRIDE_SAMPLES],
    /// Per sample, how far the portrait moves there against its mean
    /// (0: it stalls, the reading is not used; 1: fully used).
    weight: [f64; STRIDE_SAMPLES],
    knee: [f64; STRIDE_SAMPLES],
    /// The stride fractions where the four phases of the gait begin: heel
    /// strike, the stance flexion's peak, toe-off, the swing flexion's peak.
    pub events: [f64; 4],
}

/// The knee angle the normal stride crosses, flexing, at toe-off (Winter's
/// stride: 0.88 s, 62 % of the stride).
const TOE_OFF_FLEXION: f64 = 0.3;

impl NormalGait {
    /// Winter's stride (his Table A1, frames 25 to 93), made once: every
    /// controller shares it.
    pub fn winter() -> &'static Self {
        static WINTER: std::sync::OnceLock<NormalGait> = std::sync::OnceLock::new();
        WINTER.get_or_init(|| {
            Self::of_stride(
                &WINTER_THIGH,
                &WINTER_THIGH_VELOCITY,
                &WINTER_KNEE,
                STRIDE_INTERVAL,
            )
        })
    }

    /// Normal gait from one stride sampled every `dt` from heel strike.
    pub fn of_stride(
        thigh: &[f64; STRIDE_SAMPLES],
        velocity: &[f64; STRIDE_SAMPLES],
        knee: &[f64; STRIDE_SAMPLES],
        dt: f64,
    ) -> Self {
        let n = STRIDE_SAMPLES;
        let range = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            ((hi + lo) / 2.0, (hi - lo) / 2.0)
        };
        let (thigh_centre, thigh_amplitude) = range(thigh);
        let (velocity_centre, velocity_amplitude) = range(velocity);
        let mut gait = NormalGait {
            thigh_centre,
            thigh_amplitude,
            velocity_centre,
            velocity_amplitude,
            frequency: 1.0 / (n as f64 * dt),
            angle: [0.0; STRIDE_SAMPLES],
            fraction: [0.0; STRIDE_SAMPLES],
            weight: [0.0; STRIDE_SAMPLES],
            knee: *knee,
            events: [0.0; 4],
        };
        let angles: [f64; STRIDE_SAMPLES] =
            std::array::from_fn(|i| gait.angle_of(thigh[i], velocity[i]));
        // How far the portrait turns at each sample (half the turns to its
        // neighbours) against the mean 2π/n: below 0.1 of it the reading
        // is left out, above 0.4 fully used.
        let advance = |i: usize| {
            let a = (angles[(i + 1) % n] - angles[i]).rem_euclid(TAU);
            if a > std::f64::consts::PI { a - TAU } else { a }
        };
        for i in 0..n {
            let local = 0.5 * (advance(i) + advance((i + n - 1) % n)) / (TAU / n as f64);
            gait.weight[i] = ((local - 0.1) / 0.3).clamp(0.0, 1.0);
        }
        // The map from the portrait's angle to the stride's fraction,
        // through the samples sorted by angle; fractions unwrapped so that
        // the map increases across the stride's end.
        let mut order: [usize; STRIDE_SAMPLES] = std::array::from_fn(|i| i);
        order.sort_by(|&a, &b| angles[a].total_cmp(&angles[b]));
        let mut previous = None;
        for (k, &i) in order.iter().enumerate() {
            let mut f = i as f64 / n as f64;
            if let Some(p) = previous {
                f = p + turned(f, p);
            }
            gait.angle[k] = angles[i];
            gait.fraction[k] = f;
            previous = Some(f);
        }
        // The stride's events, by sample: heel strike is the first; toe-off
        // where the knee flexes through TOE_OFF_FLEXION; the stance
        // flexion's peak the largest knee angle before it, in the stride's
        // first half; the swing flexion's peak the largest knee angle.
        let toe_off = (1..n)
            .find(|&i| knee[i - 1] < TOE_OFF_FLEXION && knee[i] >= TOE_OFF_FLEXION)
            .unwrap_or(n / 2);
        let peak = |from: usize, to: usize| {
            (from..to.max(from + 1))
                .max_by(|&a, &b| knee[a].total_cmp(&knee[b]))
                .unwrap_or(from)
        };
        let stance_peak = peak(1, toe_off.min(n / 2));
        let swing_peak = peak(toe_off, n);
        gait.events = [0, stance_peak, toe_off, swing_peak].map(|i| i as f64 / n as f64);
        gait
    }

    /// The portrait's point of (θ1, ω1), normalised by the stride's
    /// centres and half-ranges.
    fn portrait(&self, thigh: f64, velocity: f64) -> (f64, f64) {
        (
            (thigh - self.thigh_centre) / self.thigh_amplitude,
            -(velocity - self.velocity_centre) / self.velocity_amplitude,
        )
    }

    fn angle_of(&self, thigh: f64, velocity: f64) -> f64 {
        let (x, y) = self.portrait(thigh, velocity);
        y.atan2(x).rem_euclid(TAU)
    }

    /// The stride fraction at the portrait angle `angle` and the weight of
    /// that reading: linear between the samples, across 2π too.
    fn reading(&self, angle: f64) -> (f64, f64) {
        let n = STRIDE_SAMPLES;
        let next = self.angle.partition_point(|&a| a <= angle);
        let (i, j) = ((next + n - 1) % n, next % n);
        let span = (self.angle[j] - self.angle[i]).rem_euclid(TAU).max(1e-12);
        let from = (angle - self.angle[i]).rem_euclid(TAU);
        let u = (from / span).clamp(0.0, 1.0);
        let (fi, fj) = (
            self.fraction[i],
            self.fraction[i] + turned(self.fraction[j], self.fraction[i]),
        );
        let fraction = wrapped(fi + u * (fj - fi));
        (fraction, self.weight_at(fraction))
    }

    /// The weight of the portrait at stride fraction `s`.
    fn weight_at(&self, s: f64) -> f64 {
        self.sampled(&self.weight, s).0
    }

    /// A per-sample curve at stride fraction `s`, linear between samples
    /// and periodic, and its slope per stride.
    fn sampled(&self, curve: &[f64; STRIDE_SAMPLES], s: f64) -> (f64, f64) {
        let n = STRIDE_SAMPLES;
        let x = wrapped(s) * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let u = x - i as f64;
        let (a, b) = (curve[i], curve[(i + 1) % n]);
        (a + u * (b - a), (b - a) * n as f64)
    }

    /// The reference knee angle at stride fraction `s` and its slope
    /// dθ/ds (rad per stride).
    pub fn knee_at(&self, s: f64) -> (f64, f64) {
        self.sampled(&self.knee, s)
    }

    /// Which of the four phases (0 to 3) the stride fraction `s` is in.
    pub fn gait_phase_at(&self, s: f64) -> usize {
        let s = wrapped(s);
        (1..4).rev().find(|&k| s >= self.events[k]).unwrap_or(0)
    }
}

/// The phase-based law's gains and settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseGains {
    /// k: N·m/rad.
    pub stiffness: f64,
    /// b: N·m·s/rad.
    pub damping: f64,
    /// ±limit on the torque (N·m).
    pub torque_limit: f64,
    /// How fast the estimate follows the portrait where it is informative
    /// (s), and how fast a lasting lead or lag moves the stride frequency.
    pub phase_time_constant: f64,
    pub frequency_time_constant: f64,
    /// Below this radius of the normalised portrait the thigh is standing
    /// (the stride's portrait has radius about 1).
    pub standing_radius: f64,
    /// The knee angle held while standing (rad).
    pub standing_flexion: f64,
    /// The patient's knee against the normal one: the reference is the
    /// normal knee times `reference_scale`, read `reference_shift` of a
    /// stride later (1 and 0: Winter's as it is; what tuning fits).
    pub reference_scale: f64,
    pub reference_shift: f64,
}

impl PhaseGains {
    /// The defaults, which KneeController's parameters start at.
    pub const DEFAULT: PhaseGains = PhaseGains {
        stiffness: 500.0,
        damping: 8.0,
        torque_limit: 150.0,
        phase_time_constant: 0.1,
        frequency_time_constant: 1.0,
        standing_radius: 0.4,
        standing_flexion: 0.05,
        reference_scale: 1.0,
        reference_shift: 0.0,
    };
}

impl Default for PhaseGains {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What the estimator knows after a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseEstimate {
    /// The fraction of the stride since heel strike, in [0, 1).
    pub fraction: f64,
    /// The stride frequency (strides per second).
    pub frequency: f64,
    /// Whether the foot bore weight at the last sample (None: no load).
    pub loaded: Option<bool>,
    /// The time since the last heel strike the load showed, if any.
    pub since_heel_strike: Option<f64>,
    /// Whether the thigh walks (its portrait wide enough).
    pub walking: bool,
    /// The gait phase (0: early stance, 1: late stance, 2: early swing,
    /// 3: late swing), only ever advancing in gait order.
    pub gait_phase: usize,
}

/// The phase-based controller: the estimate it carries from sample to
/// sample.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseController {
    pub gait: &'static NormalGait,
    pub gains: PhaseGains,
    pub estimate: PhaseEstimate,
    /// Whether a sample has been taken.
    sampled: bool,
}

impl PhaseController {
    /// A controller at Winter's normal gait, before its first sample.
    pub fn new(gains: PhaseGains) -> Self {
        let gait = NormalGait::winter();
        let estimate = PhaseEstimate {
            fraction: 0.0,
            frequency: gait.frequency,
            loaded: None,
            since_heel_strike: None,
            walking: false,
            gait_phase: 0,
        };
        PhaseController {
            gait,
            gains,
            estimate,
            sampled: false,
        }
    }

    /// A controller that starts in gait phase `gait_phase` (0 to 3) where
    /// its first sample cannot tell (the thigh stalls around heel strike).
    pub fn starting_in(gains: PhaseGains, gait_phase: usize) -> Self {
        let mut c = Self::new(gains);
        c.estimate.gait_phase = gait_phase.min(3);
        c.estimate.fraction = c.gait.events[c.estimate.gait_phase];
        c
    }

    /// A controller resumed at an estimate (a saved state read back): the
    /// one its last sample left, None before any sample; or why no run
    /// could have left that estimate.
    pub fn resumed(gains: PhaseGains, estimate: Option<PhaseEstimate>) -> Result<Self, String> {
        let mut c = Self::new(gains);
        if let Some(e) = estimate {
            if let Some(why) = c.refusal(&e) {
                return Err(why);
            }
            c.estimate = e;
            c.sampled = true;
        }
        Ok(c)
    }

    /// The stride frequencies the estimate keeps to: half and twice the
    /// normal stride's.
    fn frequency_range(&self) -> (f64, f64) {
        (0.5 * self.gait.frequency, 2.0 * self.gait.frequency)
    }

    /// Why `e` is not an estimate a run could leave, if it is not: a
    /// fraction in [0, 1), a frequency in the range the estimate keeps to,
    /// a gait phase 0 to 3.
    fn refusal(&self, e: &PhaseEstimate) -> Option<String> {
        if !(0.0..1.0).contains(&e.fraction) {
            return Some(format!("stride fraction {:?}: in [0, 1)", e.fraction));
        }
        let (lo, hi) = self.frequency_range();
        if !(lo..=hi).contains(&e.frequency) {
            return Some(format!(
                "stride frequency {:?} /s: the estimate keeps it within [{lo:?}, {hi:?}]",
                e.frequency
            ));
        }
        if e.gait_phase > 3 {
            return Some(format!("gait phase index {}: 0 to 3", e.gait_phase));
        }
        if let Some(since) = e
            .since_heel_strike
            .filter(|t| !(t.is_finite() && *t >= 0.0))
        {
            return Some(format!(
                "time since heel strike {since:?} s: a run counts it from 0"
            ));
        }
        None
    }

    /// One sample `dt` after the last: the thigh's angle and velocity
    /// update the estimate; `loaded` says whether the foot bears weight
    /// where a load is measured (None: no load signal). The foot loading
    /// is heel strike: the estimate starts the stride there, and the time
    /// from the last heel strike is the stride's period.
    pub fn sample(
        &mut self,
        thigh: f64,
        thigh_velocity: f64,
        loaded: Option<bool>,
        dt: f64,
    ) -> PhaseEstimate {
        let g = &self.gait;
        let (lo, hi) = self.frequency_range();
        let e = &mut self.estimate;
        if let Some(since) = &mut e.since_heel_strike {
            *since += dt;
        }
        let heel_strike = loaded == Some(true) && e.loaded == Some(false);
        e.loaded = loaded;
        let (x, y) = g.portrait(thigh, thigh_velocity);
        let walking = x.hypot(y) > self.gains.standing_radius;
        if !walking {
            e.walking = false;
            e.since_heel_strike = None;
            self.sampled = true;
            return *e;
        }
        let (reading, weight) = g.reading(y.atan2(x).rem_euclid(TAU));
        if heel_strike {
            // A stride's period measured from one heel strike to the next
            // corrects the frequency by half its difference (one stride
            // of an irregular gait should not set it alone).
            if let Some(period) = e.since_heel_strike.filter(|&p| p > 0.0) {
                e.frequency = (0.5 * (e.frequency + 1.0 / period)).clamp(lo, hi);
            }
            e.fraction = 0.0;
            e.gait_phase = 0;
            e.since_heel_strike = Some(0.0);
        } else if !(self.sampled && e.walking) {
            // The first sample of a walk: the portrait's reading, but for
            // one in the phase just before the one the estimate is in
            // (where it starts, or stood): the thigh moves little across
            // a phase's start (around heel strike above all), so that
            // reading is the start of the estimate's own phase. A loaded
            // foot is in stance: at heel strike if the estimate said swing.
            let current = if loaded == Some(true) && e.gait_phase >= 2 {
                0
            } else {
                e.gait_phase
            };
            let at = g.gait_phase_at(reading);
            if at == (current + 3) % 4 {
                e.fraction = g.events[current];
                e.gait_phase = current;
            } else {
                e.fraction = reading;
                e.gait_phase = at;
            }
        } else {
            let predicted = wrapped(e.fraction + e.frequency * dt);
            let lag = turned(reading, predicted);
            // Where the thigh stalls its portrait is ambiguous: a reading
            // counts only as far as both it and the estimate are where the
            // portrait moves.
            let weight = weight.min(g.weight_at(predicted));
            let pull = weight * (dt / self.gains.phase_time_constant).min(1.0);
            e.fraction = wrapped(predicted + pull * lag);
            let retune = weight * (dt / self.gains.frequency_time_constant).min(1.0);
            e.frequency =
                (e.frequency + retune * lag / self.gains.phase_time_constant).clamp(lo, hi);
            // The gait phase advances to the next one only (one at a time,
            // in gait order), where the estimate has entered it.
            let at = g.gait_phase_at(e.fraction);
            if at == (e.gait_phase + 1) % 4 {
                e.gait_phase = at;
            }
        }
        e.walking = true;
        self.sampled = true;
        *e
    }

    /// The torque at the knee's angle and velocity for the current
    /// estimate.
    pub fn torque(&self, knee_angle: f64, knee_velocity: f64) -> f64 {
        let g = &self.gains;
        let e = &self.estimate;
        let law = if e.walking {
            let (normal, normal_slope) = self.gait.knee_at(e.fraction + g.reference_shift);
            let (reference, slope) = (g.reference_scale * normal, g.reference_scale * normal_slope);
            g.stiffness * (knee_angle - reference)
                + g.damping * (knee_velocity - slope * e.frequency)
        } else {
            g.stiffness * (knee_angle - g.standing_flexion) + g.damping * knee_velocity
        };
        law.clamp(-g.torque_limit, g.torque_limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Winter's thigh at a cadence `c` (time over c, velocities times c),
    /// sampled every `dt` through `strides` strides from heel strike,
    /// linear between the table's samples, with the stride fraction.
    fn thigh_at_cadence(c: f64, dt: f64, strides: usize) -> Vec<(f64, f64, f64)> {
        let period = STRIDE_SAMPLES as f64 * STRIDE_INTERVAL / c;
        let n = (strides as f64 * period / dt) as usize;
        (0..n)
            .map(|k| {
                let s = (k as f64 * dt / period).fract();
                let x = s * STRIDE_SAMPLES as f64;
                let (i, f) = (x.floor() as usize, x.fract());
                let j = (i + 1) % STRIDE_SAMPLES;
                let lerp = |a: &[f64]| a[i] + f * (a[j] - a[i]);
                (lerp(&WINTER_THIGH), c * lerp(&WINTER_THIGH_VELOCITY), s)
            })
            .collect()
    }

    /// At 0.8, 1 and 1.2 times Winter's cadence the estimate goes through
    /// the four gait phases once per stride in order, within 5 % of the
    /// stride of the true fraction after the first stride, and its
    /// frequency settles on the cadence's.
    #[test]
    fn the_estimate_follows_any_cadence() {
        for c in [0.8, 1.0, 1.2] {
            let mut ctl = PhaseController::new(PhaseGains::default());
            let dt = 1e-3;
            let mut changes = Vec::new();
            let samples = thigh_at_cadence(c, dt, 4);
            let stride = samples.len() / 4;
            let mut worst: f64 = 0.0;
            for (k, &(thigh, velocity, s)) in samples.iter().enumerate() {
                let before = ctl.estimate.gait_phase;
                let e = ctl.sample(thigh, velocity, None, dt);
                assert!(e.walking);
                if k > 0 && e.gait_phase != before {
                    changes.push(e.gait_phase);
                }
                if k > stride {
                    worst = worst.max(turned(e.fraction, s).abs());
                }
            }
            // Gait order, once per stride (the first reading, at heel
            // strike, may fall a little before it, in late swing).
            let in_order = changes
                .iter()
                .enumerate()
                .all(|(k, &p)| p == (changes[0] + k) % 4);
            assert!(
                in_order && (15..=17).contains(&changes.len()),
                "c = {c}: {changes:?}"
            );
            assert!(worst < 0.05, "c = {c}: {worst} of a stride off");
            let f = ctl.gait.frequency * c;
            assert!(
                (ctl.estimate.frequency / f - 1.0).abs() < 0.05,
                "c = {c}: {} against {f}",
                ctl.estimate.frequency
            );
        }
    }

    /// A still thigh is standing: the estimate waits and the knee is held
    /// at the standing flexion.
    #[test]
    fn a_standing_thigh_holds_the_knee() {
        let mut ctl = PhaseController::new(PhaseGains::default());
        for _ in 0..100 {
            let e = ctl.sample(0.02, 0.0, None, 1e-3);
            assert!(!e.walking, "{e:?}");
        }
        let g = PhaseGains::default();
        assert_eq!(ctl.torque(g.standing_flexion, 0.0), 0.0);
        assert!(
            ctl.torque(0.5, 0.0) > 0.0,
            "a flexed knee is pushed back to extension"
        );
    }

    /// The portrait read through the map gives each of Winter's samples
    /// its own stride fraction, and the reference there is his knee.
    #[test]
    fn the_map_and_the_reference_are_winters_stride() {
        let g = NormalGait::winter();
        for i in 0..STRIDE_SAMPLES {
            let angle = g.angle_of(WINTER_THIGH[i], WINTER_THIGH_VELOCITY[i]);
            let (s, _) = g.reading(angle);
            let expected = i as f64 / STRIDE_SAMPLES as f64;
            assert!(
                turned(s, expected).abs() < 1e-12,
                "sample {i}: {s} for {expected}"
            );
            assert!(
                (g.knee_at(expected).0 - WINTER_KNEE[i]).abs() < 1e-12,
                "sample {i}"
            );
        }
        // Heel strike's neighbourhood, where the thigh stalls, is left to
        // the estimate's own run; mid-stance and mid-swing are read.
        assert_eq!(g.weight_at(0.0), 0.0);
        assert_eq!(g.weight_at(0.3), 1.0);
        assert_eq!(
            g.events.map(|e| (e * 100.0).round()),
            [0.0, 19.0, 57.0, 75.0]
        );
    }
}
