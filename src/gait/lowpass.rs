//! The 6 Hz zero-lag low-pass and what a trial smooths with it: the joint
//! centres (Winter's way), or the segment angles and the hip's position
//! (OpenSim's inverse dynamics' way: it filters the model's coordinates).

use super::{CUTOFF_HZ, GaitError, Markers, PAD_LEN, Trajectory, segment_angles};

impl Markers {
    /// The trial's filter at its sampling rate, once it has samples enough.
    fn lowpass(&self) -> Result<ZeroLagLowpass, GaitError> {
        self.long_enough()?;
        ZeroLagLowpass::butterworth(CUTOFF_HZ, 1.0 / self.dt)
    }

    /// Hip, knee and ankle low-passed as the kinematics are (6 Hz zero-lag
    /// Butterworth); heel and toe are kept raw (the events use them so).
    pub(crate) fn lowpassed(&self) -> Result<Markers, GaitError> {
        let filter = self.lowpass()?;
        Ok(Markers {
            hip: filter.trajectory(&self.hip)?,
            knee: filter.trajectory(&self.knee)?,
            ankle: filter.trajectory(&self.ankle)?,
            ..self.clone()
        })
    }

    /// The leg as OpenSim's inverse dynamics sees it after its filter: the
    /// segment angles θ1, θ2 and the hip's position low-passed (6 Hz
    /// zero-lag Butterworth), the knee and ankle put back along the
    /// filtered angles at the segments' lengths in this plane, low-passed
    /// alike. A rigid planar segment keeps its length; a segment seen in
    /// projection, whose length in the plane moves with its rotation out of
    /// it, keeps that motion smoothed rather than its mean (closer to
    /// OpenSim's ID in stance, where the force's arm about the knee
    /// depends on it). Heel and toe are kept raw.
    /// On a fast motion the joint centres' filter lets the segments stretch
    /// and the angles' high frequencies through the lengths' noise; the
    /// coordinates' filter does not (issue #35, docs/real-data.md).
    pub(crate) fn lowpassed_segments(&self) -> Result<Markers, GaitError> {
        let filter = self.lowpass()?;
        let theta1 = filter.filtfilt(&segment_angles(&self.hip, &self.knee))?;
        let theta2 = filter.filtfilt(&segment_angles(&self.knee, &self.ankle))?;
        let hip = filter.trajectory(&self.hip)?;
        let lengths = |a: &Trajectory, b: &Trajectory| -> Vec<f64> {
            (0..self.len())
                .map(|i| (b.x[i] - a.x[i]).hypot(b.y[i] - a.y[i]))
                .collect()
        };
        let thigh = filter.filtfilt(&lengths(&self.hip, &self.knee))?;
        let shank = filter.filtfilt(&lengths(&self.knee, &self.ankle))?;
        let distal = |from: &Trajectory, theta: &[f64], length: &[f64]| Trajectory {
            x: (0..theta.len())
                .map(|i| from.x[i] + length[i] * theta[i].sin())
                .collect(),
            y: (0..theta.len())
                .map(|i| from.y[i] - length[i] * theta[i].cos())
                .collect(),
        };
        let knee = distal(&hip, &theta1, &thigh);
        let ankle = distal(&knee, &theta2, &shank);
        Ok(Markers {
            hip,
            knee,
            ankle,
            ..self.clone()
        })
    }
}

/// A low-pass Butterworth filter run forward and backward (zero lag).
///
/// Designed and applied with sci-rs (`butter` as second-order sections,
/// `sosfiltfilt`): for one section its odd padding of 3·3 = 9 samples and
/// steady-state initial conditions are those of `scipy.signal.filtfilt` with
/// `butter(2, …)` in b/a form; tests/python/test_gait_scipy.py checks the
/// result against scipy to 1e-9.
#[derive(Debug, Clone)]
pub struct ZeroLagLowpass {
    sections: Vec<sci_rs::signal::filter::design::Sos<f64>>,
}

impl ZeroLagLowpass {
    /// A 2nd-order Butterworth design (4th order after the two passes),
    /// bilinear transform with pre-warping.
    pub fn butterworth(cutoff_hz: f64, sample_hz: f64) -> Result<Self, GaitError> {
        use sci_rs::signal::filter::design::{
            DigitalFilter, FilterBandType, FilterOutputType, butter_dyn,
        };
        if !(cutoff_hz > 0.0 && cutoff_hz < sample_hz / 2.0 && sample_hz.is_finite()) {
            return Err(GaitError::Filter {
                reason: format!(
                    "cut-off {cutoff_hz} Hz must lie between 0 and the Nyquist frequency {} Hz",
                    sample_hz / 2.0
                ),
            });
        }
        let design = butter_dyn(
            2,
            vec![cutoff_hz],
            Some(FilterBandType::Lowpass),
            Some(false),
            Some(FilterOutputType::Sos),
            Some(sample_hz),
        );
        let DigitalFilter::Sos(sos) = design else {
            return Err(GaitError::Filter {
                reason: "the filter design did not return second-order sections".into(),
            });
        };
        Ok(ZeroLagLowpass { sections: sos.sos })
    }

    /// The numerator and denominator of the single section (b0, b1, b2; a1, a2).
    pub fn coefficients(&self) -> ([f64; 3], [f64; 2]) {
        let s = &self.sections[0];
        (s.b, [s.a[1], s.a[2]])
    }

    /// Both coordinates of a trajectory filtered.
    fn trajectory(&self, t: &Trajectory) -> Result<Trajectory, GaitError> {
        Ok(Trajectory {
            x: self.filtfilt(&t.x)?,
            y: self.filtfilt(&t.y)?,
        })
    }

    /// Filters `x`, which needs more than [`PAD_LEN`] samples.
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, GaitError> {
        if x.len() <= PAD_LEN {
            return Err(GaitError::TooShort {
                what: "signal to filter",
                samples: x.len(),
                needed: PAD_LEN + 1,
            });
        }
        Ok(sci_rs::signal::filter::sosfiltfilt_dyn(
            x.iter(),
            &self.sections,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::segment_angle;

    fn leg(n: usize, dt: f64) -> Markers {
        let (l1, l2) = (0.4, 0.38);
        let mut m = Markers {
            dt,
            t0: 0.0,
            hip: Trajectory {
                x: vec![],
                y: vec![],
            },
            knee: Trajectory {
                x: vec![],
                y: vec![],
            },
            ankle: Trajectory {
                x: vec![],
                y: vec![],
            },
            heel: None,
            toe: None,
        };
        for i in 0..n {
            let t = i as f64 * dt;
            let w = 2.0 * std::f64::consts::PI * 1.8 * t;
            let (theta1, theta2) = (0.4 * w.sin(), 0.4 * w.sin() - 0.6 * (1.0 - w.cos()));
            let (hx, hy) = (1.3 * t, 0.9 + 0.03 * (2.0 * w).sin());
            let (kx, ky) = (hx + l1 * theta1.sin(), hy - l1 * theta1.cos());
            m.hip.x.push(hx);
            m.hip.y.push(hy);
            m.knee.x.push(kx);
            m.knee.y.push(ky);
            m.ankle.x.push(kx + l2 * theta2.sin());
            m.ankle.y.push(ky - l2 * theta2.cos());
        }
        m
    }

    #[test]
    fn the_segment_filter_smooths_the_angles_and_keeps_the_lengths() {
        let m = leg(300, 0.005);
        let s = m.lowpassed_segments().unwrap();
        let filter = ZeroLagLowpass::butterworth(CUTOFF_HZ, 1.0 / m.dt).unwrap();
        let raw: Vec<f64> = (0..m.len())
            .map(|i| segment_angle(m.hip.x[i], m.hip.y[i], m.knee.x[i], m.knee.y[i]))
            .collect();
        let smoothed = filter.filtfilt(&raw).unwrap();
        for (i, filtered) in smoothed.iter().enumerate() {
            let thigh = (s.knee.x[i] - s.hip.x[i]).hypot(s.knee.y[i] - s.hip.y[i]);
            let shank = (s.ankle.x[i] - s.knee.x[i]).hypot(s.ankle.y[i] - s.knee.y[i]);
            assert!(
                (thigh - 0.4).abs() < 1e-12 && (shank - 0.38).abs() < 1e-12,
                "{i}"
            );
            let theta1 = segment_angle(s.hip.x[i], s.hip.y[i], s.knee.x[i], s.knee.y[i]);
            assert!((theta1 - filtered).abs() < 1e-12, "{i}");
        }
        // The joint centres' filter lets the thigh stretch on the same
        // motion: its lengths are not the rigid segment's.
        let c = m.lowpassed().unwrap();
        let stretch = (0..m.len())
            .map(|i| ((c.knee.x[i] - c.hip.x[i]).hypot(c.knee.y[i] - c.hip.y[i]) - 0.4).abs())
            .fold(0.0, f64::max);
        assert!(stretch > 1e-4, "{stretch}");
    }
}
