//! The paper's study on a gait record: windows (stride or whole record), the
//! ground reaction force applied throughout (the paper) or in stance only,
//! and the tracking problem against the desired trajectory (the same model
//! with β2 = F1 = F2 = 0).

use crate::analysis::{AffineTau2, AnalysisError, Tracking};
use crate::gait::{GaitError, GaitEvents, Kinematics, Markers};
use crate::model::Params;
use serde::Serialize;
use std::ops::RangeInclusive;
use std::path::Path;
use thiserror::Error;

/// Errors of a study.
#[derive(Debug, Error)]
pub enum StudyError {
    #[error(transparent)]
    Gait(#[from] GaitError),
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error("{0}")]
    Window(String),
    /// A stride window on a record without two heel strikes.
    #[error(
        "the record has no full stride (two heel strikes): take the whole record as the window (Window::Record)"
    )]
    NoStride,
}

/// The samples a tracking error is taken over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    /// From a heel strike to the next, both included (the default).
    Stride,
    /// Every sample of the record.
    Record,
}

/// How the ground reaction force is applied over time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GrfMode {
    /// Constant over the whole window, as the paper assumes.
    Constant,
    /// Only in stance (heel strike to toe-off), zero in swing.
    Stance,
}

/// The paper's Table 2: (F1 N, F2 N, β2, NRMSE % reported by the paper).
pub const TABLE2: [(f64, f64, f64, f64); 6] = [
    (200.0, 400.0, 0.3, 1.00966),
    (200.0, 400.0, 0.5, 1.48975),
    (200.0, 400.0, 0.9, 2.77402),
    (320.0, 400.0, 0.3, 5.63867),
    (320.0, 560.0, 0.3, 3.83856),
    (320.0, 800.0, 0.3, 0.342868),
];

/// A gait record prepared for the analysis.
#[derive(Debug, Clone)]
pub struct Study {
    pub markers: Markers,
    pub kinematics: Kinematics,
    pub events: GaitEvents,
    pub params: Params,
}

impl Study {
    /// Reads a marker file (Winter's format or CSV) and derives the filtered
    /// kinematics and the gait events.
    pub fn load(path: &Path, params: Params) -> Result<Self, StudyError> {
        Self::from_markers(Markers::read(path)?, params)
    }

    /// Winter's bundled Table A.1.
    pub fn winter(params: Params) -> Result<Self, StudyError> {
        let markers = Markers::parse(Path::new("WinterTableA1.txt"), crate::gait::WINTER_TABLE_A1)?;
        Self::from_markers(markers, params)
    }

    /// A marker file when one is given, Winter's bundled table otherwise.
    pub fn load_or_winter(path: Option<&Path>, params: Params) -> Result<Self, StudyError> {
        match path {
            Some(path) => Self::load(path, params),
            None => Self::winter(params),
        }
    }

    fn from_markers(markers: Markers, params: Params) -> Result<Self, StudyError> {
        let kinematics = Kinematics::from_markers(&markers, true)?;
        // Without heel and toe markers there are no events (and no stride).
        let events = if markers.heel.is_some() && markers.toe.is_some() {
            GaitEvents::detect(&markers)?
        } else {
            GaitEvents::default()
        };
        Ok(Study {
            markers,
            kinematics,
            events,
            params,
        })
    }

    /// The sample range of a window.
    pub fn range(&self, window: Window) -> Result<RangeInclusive<usize>, StudyError> {
        match window {
            Window::Record => Ok(0..=self.kinematics.len() - 1),
            Window::Stride => self.events.first_stride().ok_or(StudyError::NoStride),
        }
    }

    /// Per-sample factor of the forces in the window.
    pub(crate) fn grf_scale(&self, window: Window, grf: GrfMode) -> Result<Vec<f64>, StudyError> {
        let range = self.range(window)?;
        Ok(match grf {
            GrfMode::Constant => vec![1.0; range.clone().count()],
            GrfMode::Stance => self.events.stance_mask(self.kinematics.len())[range].to_vec(),
        })
    }

    /// The tracking problem of the window: τ2 against β2 = F1 = F2 = 0.
    pub fn tracking(&self, window: Window, grf: GrfMode) -> Result<Tracking, StudyError> {
        let range = self.range(window)?;
        let scale = self.grf_scale(window, grf)?;
        let samples = self.kinematics.window(range).inputs(0.0, 0.0, 0.0, None);
        let affine = AffineTau2::new(&self.params, &samples, Some(&scale))?;
        Ok(Tracking::against_zero_friction_and_force(affine)?)
    }

    /// Times of the samples of a window.
    pub fn time(&self, window: Window) -> Result<Vec<f64>, StudyError> {
        Ok(self.kinematics.time[self.range(window)?].to_vec())
    }

    /// The steady-state knee torque (paper eq. 18) at `points` ≥ 2 shank
    /// angles spanning the window's θ2 range: (θ2 in rad, τ2,ss in N·m).
    pub fn steady_state_curve(
        &self,
        window: Window,
        f1: f64,
        f2: f64,
        points: usize,
    ) -> Result<Vec<(f64, f64)>, StudyError> {
        if points < 2 {
            return Err(StudyError::Window(format!(
                "the steady-state curve needs at least 2 points, got {points}"
            )));
        }
        let theta2 = &self.kinematics.theta2[self.range(window)?];
        let (lo, hi) = theta2
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        Ok((0..points)
            .map(|i| {
                let t = lo + (hi - lo) * i as f64 / (points - 1) as f64;
                (t, self.params.steady_state_tau2(t, f1, f2))
            })
            .collect())
    }
}
