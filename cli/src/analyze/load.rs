//! `knee analyze`'s reading: the trial from the files its flags name (an
//! OpenSim .trc with a .mot and ExternalLoads, a C3D with its plates and
//! events, or Winter's/CSV sagittal markers), the one place that knows that a
//! C3D's plates are filtered when they are read, not again in the trial.

use super::*;
use transfemoral_knee::trial::c3d::LegForce;

/// A C3D's joint centres, the leg's force record, its plates and the
/// file's body mass.
type C3dTrial = (
    JointCentres,
    Option<ForceRecord>,
    Option<LegForce>,
    Option<f64>,
);

/// A trial read from the files, with what reading it said and what the
/// body mass may be taken from.
pub(super) struct Loaded {
    pub(super) trial: Trial,
    pub(super) notes: Vec<String>,
    /// The leg's force plates of a C3D, for the body-mass estimate.
    c3d_force: Option<LegForce>,
    /// The C3D's own body mass (its SUBJECTS or PROCESSING group).
    file_mass: Option<f64>,
}

impl Loaded {
    /// A C3D file's body mass: its own, else from its force plates
    /// (estimated, and said, only where the body mass is used).
    pub(super) fn c3d_mass(&self, notes: &mut Vec<String>) -> Option<f64> {
        self.file_mass.or_else(|| {
            let stride = self.trial.strides.first()?;
            let m = self
                .c3d_force
                .as_ref()?
                .body_mass(stride.next_heel_strike - stride.heel_strike)?;
            notes.push(format!(
                "body mass {m:.1} kg, estimated from the force plates (one complete stance of each foot: their vertical impulse / (g × stride time)); pass --mass to set it"
            ));
            Some(m)
        })
    }
}

impl AnalyzeArgs {
    /// The trial of the files, in the frame the flags choose.
    pub(super) fn load(&self, leg: Leg) -> Result<Loaded> {
        let default_name = |joint: &str| format!("{} {joint}", leg.word());
        let names = [
            self.hip.clone().unwrap_or_else(|| default_name("HIP")),
            self.knee.clone().unwrap_or_else(|| default_name("KNEE")),
            self.ankle.clone().unwrap_or_else(|| default_name("ANKLE")),
        ];
        let extension = crate::extension(&self.markers);
        let mut options = TrialOptions {
            up: self.vertical,
            forward: self.forward,
            fill_gaps: self.fill_gaps,
            filter: !self.no_filter,
            grf_lowpass: self.grf_lowpass,
            force_threshold: self.force_threshold,
            start: self.start,
            end: self.end,
            longest_window: false,
            events: None,
        };
        let mut reading_notes = Vec::new();
        let mut c3d_force = None;
        let mut file_mass = None;
        let (centres, force) = match extension.as_str() {
            "trc" => (self.trc_centres(&names)?, self.force_record(leg)?),
            "c3d" => {
                let read = self.c3d_trial(leg, &names, &mut options, &mut reading_notes)?;
                c3d_force = read.2;
                file_mass = read.3;
                (read.0, read.1)
            }
            _ => {
                // Winter's Table A.1 or a CSV of sagittal markers (x forward, y up).
                let m = Markers::read(&self.markers)?;
                let lab = |t: &transfemoral_knee::gait::Trajectory| -> Vec<[f64; 3]> {
                    t.x.iter().zip(&t.y).map(|(x, y)| [*x, *y, 0.0]).collect()
                };
                let centres = JointCentres {
                    file: self.markers.clone(),
                    names: ["hip", "knee", "ankle"].map(str::to_owned),
                    t0: m.t0,
                    dt: m.dt,
                    hip: lab(&m.hip),
                    knee: lab(&m.knee),
                    ankle: lab(&m.ankle),
                    unit: "m".into(),
                    unit_metres: 1.0,
                    axes: None,
                };
                (centres, self.force_record(leg)?)
            }
        };
        let trial = trial::build(centres, force, &options).map_err(crate::wording::flags)?;
        if trial.force.is_none() && !self.no_force {
            let why = if extension == "c3d" && self.grf.is_none() {
                "none of the file's force plates gives one (or it has none: FORCE_PLATFORM:USED = 0)"
            } else {
                "no force record was given"
            };
            bail!(
                "{}: no ground reaction force for the {leg} foot: {why}; a stance's knee and hip torques need it: pass --grf FILE (an OpenSim .mot, with --external-loads), or --no-force to analyse without force (the torques are then right in swing only)",
                self.markers.display()
            );
        }
        let mut notes = reading_notes;
        notes.extend(trial.notes.iter().map(crate::wording::note));
        Ok(Loaded {
            trial,
            notes,
            c3d_force,
            file_mass,
        })
    }

    /// A C3D file's joint centres, events, subject values and, unless
    /// --grf gives another, the force of the leg's plates (filtered here,
    /// not again in the trial).
    fn c3d_trial(
        &self,
        leg: Leg,
        names: &[String; 3],
        options: &mut TrialOptions,
        notes: &mut Vec<String>,
    ) -> Result<C3dTrial> {
        let c3d = C3dFile::read(&self.markers)?;
        let names = match (&self.hip, &self.knee, &self.ankle) {
            (None, None, None) => trial::c3d::default_names(&c3d, leg).with_context(|| {
                format!(
                    "{}: no joint centres of the {leg} leg by the usual names ({s}HJC/{s}KJC/{s}AJC, Plug-in Gait's {s}FEP/{s}FEO/{s}TIO): pass --hip, --knee and --ankle; the points are {}",
                    self.markers.display(),
                    c3d.point_labels.join(", "),
                    s = if leg == Leg::Right { "R" } else { "L" },
                )
            })?,
            _ => names.clone(),
        };
        notes.push(format!("joint centres: {}", names.join(", ")));
        let centres = JointCentres::from_c3d(
            &c3d,
            [names[0].as_str(), names[1].as_str(), names[2].as_str()],
        )
        .map_err(crate::wording::flags)?;
        options.longest_window = true;
        let events = trial::c3d::events(&c3d, leg);
        if !events.is_empty() && !self.events_from_force {
            notes.push(format!(
                "gait events: the file's EVENT group ({} of the {leg} foot; --events-from-force finds them in the force)",
                events.len()
            ));
            options.events = Some(events);
        }
        let file_mass = c3d.body_mass();
        for (name, value) in c3d.subject_values() {
            notes.push(format!("subject: {name} = {value}"));
        }
        let mut c3d_force = None;
        let force = if self.grf.is_some() {
            self.force_record(leg)?
        } else {
            let other = trial::c3d::other_side(&names[2])
                .and_then(|n| c3d.point(&n))
                .map(|p| {
                    p.into_iter()
                        .map(|v| v.map(|x| x * centres.unit_metres))
                        .collect::<Vec<_>>()
                });
            let plate_options = PlateOptions {
                threshold: self.force_threshold,
                lowpass: self.grf_lowpass,
            };
            // The plates are filtered here, not again in the trial.
            options.grf_lowpass = None;
            let leg_force =
                trial::c3d::leg_force(&c3d, &centres.ankle, other.as_deref(), &plate_options)
                    .map_err(crate::wording::flags)?;
            if let Some(f) = &leg_force {
                notes.extend(f.notes.iter().cloned());
            }
            c3d_force = leg_force;
            c3d_force.as_ref().map(|f| f.record.clone())
        };
        Ok((centres, force, c3d_force, file_mass))
    }

    /// The joint centres `names` of an OpenSim marker file, in metres.
    fn trc_centres(&self, names: &[String; 3]) -> Result<JointCentres> {
        let mut trc = TrcFile::read(&self.markers)?;
        if let Some(unit) = self.marker_unit {
            let unit = match unit {
                UnitArg::Mm => LengthUnit::Millimetre,
                UnitArg::Cm => LengthUnit::Centimetre,
                UnitArg::M => LengthUnit::Metre,
            };
            let scale = unit.metres() / trc.unit.metres();
            for row in &mut trc.coordinates {
                for p in row.iter_mut() {
                    *p = p.map(|v| v * scale);
                }
            }
            trc.unit = unit;
        }
        let centres = JointCentres::from_trc(
            &self.markers,
            &trc,
            [names[0].as_str(), names[1].as_str(), names[2].as_str()],
        )
        .map_err(crate::wording::flags)?;
        // The flexion axes: named by flags, or by the example's convention
        // (the centre's name and " AXIS") where the file has both.
        let by_convention = [format!("{} AXIS", names[0]), format!("{} AXIS", names[1])];
        let axes = match (&self.hip_axis, &self.knee_axis) {
            _ if self.no_axes => None,
            (Some(h), Some(k)) => Some([h.clone(), k.clone()]),
            (None, None) => by_convention
                .iter()
                .all(|n| trc.markers.contains(n))
                .then_some(by_convention),
            _ => bail!("pass both --hip-axis and --knee-axis (or neither)"),
        };
        let Some([h, k]) = axes else {
            return Ok(centres);
        };
        let centres = centres
            .with_axes(&trc, [h.as_str(), k.as_str()])
            .map_err(crate::wording::flags)?;
        // The knee centre's slide with flexion, by the same convention.
        let slide = format!("{} SLIDE", names[1]);
        if trc.markers.contains(&slide) {
            return centres
                .with_knee_slide(&trc, &slide)
                .map_err(crate::wording::flags);
        }
        Ok(centres)
    }

    /// The leg's force set from the GRF file, chosen by the ExternalLoads
    /// file or by column prefix.
    fn force_record(&self, leg: Leg) -> Result<Option<ForceRecord>> {
        let loads = self
            .external_loads
            .as_ref()
            .map(|p| ExternalLoads::read(p).map(|l| (p, l)))
            .transpose()?;
        let grf = match (&self.grf, &loads) {
            (Some(g), _) => g.clone(),
            (None, Some((path, l))) if l.datafile.is_some() => path
                .parent()
                .unwrap_or(Path::new("."))
                .join(l.datafile.as_ref().expect("checked")),
            (None, _) if self.grf_force.is_some() => {
                bail!("--grf-force needs --grf FILE.mot, the file the columns are in")
            }
            (None, _) => return Ok(None),
        };
        let storage = Storage::read(&grf)?;
        let (force, point, torque) = if let Some(prefix) = &self.grf_force {
            let set = ForceColumns::from_force_prefix(prefix).with_context(|| {
                format!("--grf-force {prefix}: OpenSim's force prefixes end in v (ground_force_v)")
            })?;
            let has_torque = storage
                .labels
                .iter()
                .any(|l| *l == format!("{}x", set.torque));
            (
                set.force,
                set.point,
                if has_torque {
                    set.torque
                } else {
                    String::new()
                },
            )
        } else if let Some((path, loads)) = &loads {
            let suffix = format!("_{}", leg.suffix());
            let on_leg: Vec<_> = loads
                .forces
                .iter()
                .filter(|f| f.applied_to_body.ends_with(&suffix))
                .collect();
            match on_leg.as_slice() {
                [f] => (
                    f.force_identifier.clone(),
                    f.point_identifier.clone(),
                    f.torque_identifier.clone(),
                ),
                _ => bail!(
                    "{}: {} force sets act on a body of the {leg} leg (ending in {suffix}); the forces act on {}: pass --grf-force PREFIX",
                    path.display(),
                    on_leg.len(),
                    loads
                        .forces
                        .iter()
                        .map(|f| format!("{} ({})", f.applied_to_body, f.force_identifier))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }
        } else {
            let sets: Vec<String> = storage.force_sets().into_iter().map(|s| s.force).collect();
            bail!(
                "{}: which force set is the {leg} foot's? Pass --external-loads FILE.xml or --grf-force PREFIX (the file has {})",
                grf.display(),
                sets.join(", ")
            );
        };
        ForceRecord::from_storage(&grf, &storage, &force, &point, &torque)
            .map(Some)
            .map_err(crate::wording::flags)
    }
}
