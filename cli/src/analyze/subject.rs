//! `knee analyze`'s subject: the segment parameters from a scaled OpenSim
//! model, from the body mass (given, the C3D's, or estimated from its
//! plates), or the paper's, always with the measured segment lengths.

use super::load::Loaded;
use super::*;

/// The scaled model given with --osim, read once: its path, the model (the
/// coordinates' senses for the comparison) and the leg's segments.
pub(super) type Osim<'a> = Option<(&'a PathBuf, OsimModel, transfemoral_knee::osim::LegSegments)>;

impl AnalyzeArgs {
    /// The scaled model, read once: the segments, and the senses of the
    /// coordinates the comparison reads.
    pub(super) fn osim(&self, leg: Leg) -> Result<Osim<'_>> {
        Ok(match &self.osim {
            Some(path) => {
                let instead = || {
                    format!(
                        "--osim {}: cannot take the {leg} leg's segments from the model; pass --mass KG (Winter's fractions of the body mass) or the segment values (--m1, --r1, --I1, --m2, --r2, --I2) instead",
                        path.display()
                    )
                };
                let model = OsimModel::read(path).with_context(instead)?;
                let segments = model.leg(leg.suffix()).with_context(instead)?;
                Some((path, model, segments))
            }
            None => None,
        })
    }

    /// The model parameters and the body mass they imply, if known.
    pub(super) fn subject(
        &self,
        loaded: &Loaded,
        osim: &Osim,
        notes: &mut Vec<String>,
    ) -> Result<(Params, Option<f64>)> {
        let trial = &loaded.trial;
        let (base, body_mass) = if let Some((osim, _, s)) = &osim {
            for (name, model_value, measured) in [
                ("thigh", s.l1, trial.thigh_length),
                ("shank", s.l2, trial.shank_length),
            ] {
                if (model_value - measured).abs() > 0.01 {
                    notes.push(format!(
                        "the {name} is {measured:.4} m long in the markers and {model_value:.4} m in {}: the markers' length is used",
                        osim.display()
                    ));
                }
            }
            let p = Params {
                m1: s.m1,
                r1: s.r1,
                i1: s.i1,
                l1: trial.thigh_length,
                m2: s.m2,
                r2: s.r2,
                i2: s.i2,
                l2: trial.shank_length,
                ..Params::default()
            };
            (p, Some(s.body_mass))
        } else if let Some(mass) = self.mass.or_else(|| loaded.c3d_mass(notes)) {
            if !(mass.is_finite() && (10.0..=300.0).contains(&mass)) {
                bail!("--mass {mass}: a body mass in kg between 10 and 300 is expected");
            }
            (
                Params::from_body_mass(mass, trial.thigh_length, trial.shank_length),
                Some(mass),
            )
        } else {
            if !self.params.all_segments_given() {
                notes.push(
                    "segment masses and inertias: the paper's (Table 1, a prosthesis) where no flag gives them; pass --osim or --mass for the subject's".into(),
                );
            }
            (
                Params {
                    l1: trial.thigh_length,
                    l2: trial.shank_length,
                    ..Params::default()
                },
                None,
            )
        };
        let grf_default = if trial.force.is_some() {
            GrfPoint::Given
        } else {
            GrfPoint::FootPoint
        };
        Ok((self.params.params_over(base, grf_default)?, body_mass))
    }
}
