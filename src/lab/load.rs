//! The trial from the files a request names (an OpenSim .trc with a .mot
//! and ExternalLoads, a C3D with its plates and events, or Winter's/CSV
//! sagittal markers), the one place that knows that a C3D's plates are
//! filtered when they are read, not again in the trial.

use super::request::{AxesChoice, LabError, Request, extension};
use crate::c3d::C3dFile;
use crate::forceplate::PlateOptions;
use crate::gait::{Markers, Trajectory};
use crate::opensim::{ExternalLoads, ForceColumns, Storage, TrcFile};
use crate::trial::c3d::LegForce;
use crate::trial::{
    self, ForceRecord, Hint, JointCentres, Leg, Note, PelvisMarkers, Trial, TrialOptions,
};
use std::path::Path;

/// A trial read from the files, with what reading it said and what the
/// body mass may be taken from.
pub(super) struct Loaded {
    pub(super) trial: Trial,
    pub(super) notes: Vec<Note>,
    /// The leg's force plates of a C3D, for the body-mass estimate.
    c3d_force: Option<LegForce>,
    /// The C3D's own body mass (its SUBJECTS or PROCESSING group).
    file_mass: Option<f64>,
}

/// A C3D's joint centres, the leg's force record, its plates and the
/// file's body mass.
struct C3dTrial {
    centres: JointCentres,
    force: Option<ForceRecord>,
    plates: Option<LegForce>,
    file_mass: Option<f64>,
}

impl Loaded {
    /// A C3D file's body mass: its own, else from its force plates
    /// (estimated, and said, only where the body mass is used).
    pub(super) fn c3d_mass(&self, notes: &mut Vec<Note>) -> Option<f64> {
        self.file_mass.or_else(|| {
            let stride = self.trial.strides.first()?;
            let m = self
                .c3d_force
                .as_ref()?
                .body_mass(stride.next_heel_strike - stride.heel_strike)?;
            notes.push(Note::hinted(
                format!(
                    "body mass {m:.1} kg, estimated from the force plates (one complete stance of each foot: their vertical impulse / (g × stride time))"
                ),
                Hint::BodyMass,
            ));
            Some(m)
        })
    }
}

/// The trial of the request's files, in the frame it chooses.
pub(super) fn load(request: &Request) -> Result<Loaded, LabError> {
    let leg = request.leg;
    let default_name = |joint: &str| format!("{} {joint}", leg.word());
    let names = [
        request.hip.clone().unwrap_or_else(|| default_name("HIP")),
        request.knee.clone().unwrap_or_else(|| default_name("KNEE")),
        request
            .ankle
            .clone()
            .unwrap_or_else(|| default_name("ANKLE")),
    ];
    let markers = &request.markers;
    let format = extension(markers);
    let mut options = request.trial.clone();
    let mut notes = Vec::new();
    let mut c3d_force = None;
    let mut file_mass = None;
    let (centres, force) = match format.as_str() {
        "trc" => (trc_centres(request, &names)?, force_record(request)?),
        "c3d" => {
            let read = c3d_trial(request, &names, &mut options, &mut notes)?;
            c3d_force = read.plates;
            file_mass = read.file_mass;
            (read.centres, read.force)
        }
        _ => {
            // Winter's Table A.1 or a CSV of sagittal markers (x forward, y up).
            let m = Markers::read(markers)?;
            let lab = |t: &Trajectory| -> Vec<[f64; 3]> {
                t.x.iter().zip(&t.y).map(|(x, y)| [*x, *y, 0.0]).collect()
            };
            let centres = JointCentres {
                file: markers.clone(),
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
            (centres, force_record(request)?)
        }
    };
    let trial = trial::build(centres, force, &options)?;
    if trial.force.is_none() && request.require_force {
        let why = if format == "c3d" && request.grf.is_none() {
            "none of the file's force plates gives one (or it has none: FORCE_PLATFORM:USED = 0)"
        } else {
            "no force record was given"
        };
        return Err(LabError::hinted(
            format!(
                "{}: no ground reaction force for the {leg} foot: {why}; a stance's knee and hip torques need it",
                markers.display()
            ),
            Hint::GiveForce,
        ));
    }
    notes.extend(trial.notes.iter().cloned());
    Ok(Loaded {
        trial,
        notes,
        c3d_force,
        file_mass,
    })
}

/// A C3D file's joint centres, events, subject values and, unless the
/// request gives a force file, the force of the leg's plates (filtered
/// here, not again in the trial).
/// How many samples of each joint centre the file leaves as gaps, and
/// why, when any does.
fn gaps_note(c3d: &C3dFile, names: &[String]) -> Option<String> {
    let frames = c3d.points.len();
    let each: Vec<String> = names
        .iter()
        .filter_map(|name| {
            let gaps = c3d.gaps[c3d.point_index(name)?];
            (gaps.total() > 0).then(|| {
                let mut why = Vec::new();
                if gaps.invalid > 0 {
                    why.push(format!(
                        "{} marked invalid by a negative residual word",
                        gaps.invalid
                    ));
                }
                if gaps.origin > 0 {
                    why.push(format!(
                        "{} at exactly (0, 0, 0) with a residual of 0, read as gaps (older writers mark gaps so)",
                        gaps.origin
                    ));
                }
                format!("{name} {} of {frames} ({})", gaps.total(), why.join(", "))
            })
        })
        .collect();
    (!each.is_empty()).then(|| {
        format!(
            "joint-centre samples the file leaves as gaps: {}; a residual of 0 is a valid point",
            each.join("; ")
        )
    })
}

fn c3d_trial(
    request: &Request,
    names: &[String; 3],
    options: &mut TrialOptions,
    notes: &mut Vec<Note>,
) -> Result<C3dTrial, LabError> {
    let (leg, markers) = (request.leg, &request.markers);
    let c3d = C3dFile::read(markers)?;
    // Named centres, else the usual names, else the pelvis and lateral
    // markers they can come from.
    let given = match (&request.hip, &request.knee, &request.ankle) {
        (None, None, None) => trial::c3d::default_names(&c3d, leg),
        _ => Some(names.clone()),
    };
    let pelvis = given
        .is_none()
        .then(|| PelvisMarkers::find(&c3d, leg))
        .flatten();
    let (centres, names) = if let Some(pelvis) = pelvis {
        let (centres, size) = JointCentres::from_pelvis_markers(&c3d, &pelvis, leg)?;
        notes.push(format!(
            "joint centres: the hip from {} by Harrington et al. (2007) (pelvis width {:.3} m, depth {:.3} m, medians over the frames), the knee and ankle at the lateral markers {} and {} (in the sagittal plane within their offset along the joint axes); name the centres with --hip, --knee, --ankle to choose others",
            pelvis.sources(),
            size.width,
            size.depth,
            pelvis.knee,
            pelvis.ankle,
        ).into());
        // Every marker the centres come from, for the gaps' note.
        let names: Vec<String> = pelvis
            .asis
            .iter()
            .chain(&pelvis.sacrum)
            .chain([&pelvis.knee, &pelvis.ankle])
            .cloned()
            .collect();
        (centres, names)
    } else {
        let names = given.ok_or_else(|| {
                LabError::hinted(
                    format!(
                        "{}: no joint centres of the {leg} leg by the usual names ({s}HJC/{s}KJC/{s}AJC, Plug-in Gait's {s}FEP/{s}FEO/{s}TIO), nor the pelvis and lateral markers they can come from (RASI, LASI, SACR/VSAC/RPSI+LPSI, {s}KNE, {s}ANK); the points are {}",
                        markers.display(),
                        c3d.point_labels.join(", "),
                        s = if leg == Leg::Right { "R" } else { "L" },
                    ),
                    Hint::NameJointCentres { from_pose: false },
                )
            })?;
        notes.push(format!("joint centres: {}", names.join(", ")).into());
        let centres = JointCentres::from_c3d(
            &c3d,
            [names[0].as_str(), names[1].as_str(), names[2].as_str()],
        )?;
        (centres, names.to_vec())
    };
    if let Some(note) = gaps_note(&c3d, &names) {
        notes.push(note.into());
    }
    options.longest_window = true;
    let events = trial::c3d::events(&c3d, leg);
    if !events.is_empty() && !request.events_from_force {
        notes.push(Note::hinted(
            format!(
                "gait events: the file's EVENT group ({} of the {leg} foot)",
                events.len()
            ),
            Hint::EventsFromForce,
        ));
        options.events = Some(events);
    }
    let file_mass = c3d.body_mass();
    for (name, value) in c3d.subject_values() {
        notes.push(format!("subject: {name} = {value}").into());
    }
    let mut plates = None;
    let force = if request.grf.is_some() {
        force_record(request)?
    } else {
        let other = trial::c3d::other_side(&centres.names[2])
            .and_then(|n| c3d.point(&n))
            .map(|p| {
                p.into_iter()
                    .map(|v| v.map(|x| x * centres.unit_metres))
                    .collect::<Vec<_>>()
            });
        let plate_options = PlateOptions {
            threshold: options.force_threshold,
            lowpass: options.grf_lowpass,
        };
        // The plates are filtered here, not again in the trial.
        options.grf_lowpass = None;
        let leg_force =
            trial::c3d::leg_force(&c3d, &centres.ankle, other.as_deref(), &plate_options)?;
        if let Some(f) = &leg_force {
            notes.extend(f.notes.iter().cloned().map(Note::from));
        }
        plates = leg_force;
        plates.as_ref().map(|f| f.record.clone())
    };
    Ok(C3dTrial {
        centres,
        force,
        plates,
        file_mass,
    })
}

/// The joint centres `names` of an OpenSim marker file, in metres, with the
/// flexion axes and the knee's slide the request and the file give.
fn trc_centres(request: &Request, names: &[String; 3]) -> Result<JointCentres, LabError> {
    let markers = &request.markers;
    let mut trc = TrcFile::read(markers)?;
    if let Some(unit) = request.marker_unit {
        let scale = unit.metres() / trc.unit.metres();
        for row in &mut trc.coordinates {
            for p in row.iter_mut() {
                *p = p.map(|v| v * scale);
            }
        }
        trc.unit = unit;
    }
    let centres = JointCentres::from_trc(
        markers,
        &trc,
        [names[0].as_str(), names[1].as_str(), names[2].as_str()],
    )?;
    // The flexion axes: named, or by the example's convention (the
    // centre's name and " AXIS") where the file has both.
    let by_convention = [format!("{} AXIS", names[0]), format!("{} AXIS", names[1])];
    let axes = match &request.axes {
        AxesChoice::Lab => None,
        AxesChoice::Named { hip, knee } => Some([hip.clone(), knee.clone()]),
        AxesChoice::ByConvention => by_convention
            .iter()
            .all(|n| trc.markers.contains(n))
            .then_some(by_convention),
    };
    let Some([h, k]) = axes else {
        return Ok(centres);
    };
    let centres = centres.with_axes(&trc, [h.as_str(), k.as_str()])?;
    // The knee centre's slide with flexion, by the same convention.
    let slide = format!("{} SLIDE", names[1]);
    if trc.markers.contains(&slide) {
        return Ok(centres.with_knee_slide(&trc, &slide)?);
    }
    Ok(centres)
}

/// The leg's force set from the GRF file, chosen by the ExternalLoads
/// file or by column prefix.
fn force_record(request: &Request) -> Result<Option<ForceRecord>, LabError> {
    let leg = request.leg;
    let loads = request
        .external_loads
        .as_ref()
        .map(|p| ExternalLoads::read(p).map(|l| (p, l)))
        .transpose()?;
    let grf = match (&request.grf, &loads) {
        (Some(g), _) => g.clone(),
        (None, Some((path, l))) if l.datafile.is_some() => path
            .parent()
            .unwrap_or(Path::new("."))
            .join(l.datafile.as_ref().expect("checked")),
        (None, _) if request.grf_force.is_some() => {
            return Err(LabError::hinted(
                format!(
                    "the force columns {} are named without the file they are in",
                    request.grf_force.as_deref().unwrap_or_default()
                ),
                Hint::ForceFile,
            ));
        }
        (None, _) => return Ok(None),
    };
    let storage = Storage::read(&grf)?;
    let (force, point, torque) = if let Some(prefix) = &request.grf_force {
        let set = ForceColumns::from_force_prefix(prefix).ok_or_else(|| LabError::Request {
            message: format!(
                "{}: force columns {prefix}: OpenSim's force prefixes end in v (ground_force_v)",
                grf.display()
            ),
            hint: None,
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
            _ => {
                return Err(LabError::hinted(
                    format!(
                        "{}: {} force sets act on a body of the {leg} leg (ending in {suffix}); the forces act on {}",
                        path.display(),
                        on_leg.len(),
                        loads
                            .forces
                            .iter()
                            .map(|f| format!("{} ({})", f.applied_to_body, f.force_identifier))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    Hint::ForcePrefix,
                ));
            }
        }
    } else {
        let sets: Vec<String> = storage.force_sets().into_iter().map(|s| s.force).collect();
        return Err(LabError::hinted(
            format!(
                "{}: which force set is the {leg} foot's (the file has {})?",
                grf.display(),
                sets.join(", ")
            ),
            Hint::ChooseForceSet,
        ));
    };
    Ok(Some(ForceRecord::from_storage(
        &grf, &storage, &force, &point, &torque,
    )?))
}
