//! The C3D side of the reading layer: joint centres by name, the leg's
//! events from the EVENT group, and the force plates that carry the leg's
//! foot combined into one force record.

use super::{Event, ForceRecord, Hint, JointCentres, Leg, TrialError, data_error, hinted};
use crate::c3d::C3dFile;
use crate::forceplate::{self, PlateOptions, PlateRecord};
use crate::gait::EventKind;
use crate::vec3::{cross, dot, sub};

/// Joint-centre names tried in order when none are given: Plug-in
/// Gait's (or any model's) joint centres, Plug-in Gait's segment points
/// (femur proximal = hip centre, femur origin = knee centre, tibia
/// origin = ankle centre), Winter's names.
pub(crate) fn default_names(c3d: &C3dFile, leg: Leg) -> Option<[String; 3]> {
    let s = match leg {
        Leg::Right => "R",
        Leg::Left => "L",
    };
    let candidates = [
        [format!("{s}HJC"), format!("{s}KJC"), format!("{s}AJC")],
        [format!("{s}FEP"), format!("{s}FEO"), format!("{s}TIO")],
        ["HIP", "KNEE", "ANKLE"].map(|j| format!("{} {j}", leg.word())),
    ];
    candidates
        .into_iter()
        .find(|names| names.iter().all(|n| c3d.point_index(n).is_some()))
}

/// The other leg's name for a joint-centre name (R… ↔ L…, RIGHT ↔ LEFT).
pub(crate) fn other_side(name: &str) -> Option<String> {
    let (prefix, rest) = match name.rsplit_once(':') {
        Some((p, r)) => (format!("{p}:"), r),
        None => (String::new(), name),
    };
    let swapped = if let Some(r) = rest.strip_prefix("RIGHT") {
        format!("LEFT{r}")
    } else if let Some(r) = rest.strip_prefix("LEFT") {
        format!("RIGHT{r}")
    } else if let Some(r) = rest.strip_prefix('R') {
        format!("L{r}")
    } else if let Some(r) = rest.strip_prefix('L') {
        format!("R{r}")
    } else {
        return None;
    };
    Some(format!("{prefix}{swapped}"))
}

impl JointCentres {
    /// The joint centres `names` (hip, knee, ankle) of a C3D file, m.
    pub(crate) fn from_c3d(c3d: &C3dFile, names: [&str; 3]) -> Result<Self, TrialError> {
        let metres = c3d
            .point_metres()
            .map_err(|e| data_error(&c3d.file, "POINT:UNITS", e.to_string()))?;
        let mut series = Vec::new();
        for name in names {
            let p = c3d.point(name).ok_or_else(|| {
                hinted(
                    &c3d.file,
                    name,
                    format!(
                        "no such point; the file has {}",
                        c3d.point_labels.join(", ")
                    ),
                    Hint::NameJointCentres { from_pose: false },
                )
            })?;
            series.push(
                p.into_iter()
                    .map(|v| v.map(|x| x * metres))
                    .collect::<Vec<_>>(),
            );
        }
        if c3d.points.len() < 4 {
            return Err(data_error(
                &c3d.file,
                "POINT",
                format!("{} frames: need at least 4", c3d.points.len()),
            ));
        }
        let mut it = series.into_iter();
        let mut next = || it.next().expect("three points");
        Ok(JointCentres {
            file: c3d.file.clone(),
            names: names.map(str::to_owned),
            t0: c3d.frame_time(0),
            dt: 1.0 / c3d.point_rate,
            hip: next(),
            knee: next(),
            ankle: next(),
            unit: c3d.point_unit.clone(),
            unit_metres: metres,
            axes: None,
        })
    }
}

/// The leg's foot strikes and foot offs of the EVENT group, in time order.
pub fn events(c3d: &C3dFile, leg: Leg) -> Vec<Event> {
    let side = leg.to_string();
    let mut out: Vec<Event> = c3d
        .events
        .iter()
        .filter(|e| e.context.eq_ignore_ascii_case(&side))
        .filter_map(|e| {
            let kind = match e.label.to_ascii_lowercase().as_str() {
                "foot strike" | "heel strike" => EventKind::HeelStrike,
                "foot off" | "toe off" => EventKind::ToeOff,
                _ => return None,
            };
            Some(Event { kind, time: e.time })
        })
        .collect();
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    out
}

/// The force plates under the leg's foot, combined.
#[derive(Debug, Clone)]
pub struct LegForce {
    pub record: ForceRecord,
    /// The plates (1-based) assigned to the leg, and to the other foot.
    pub plates: Vec<usize>,
    pub other_plates: Vec<usize>,
    /// Body mass from the plates (kg), when one complete stance of each
    /// foot is on them: their vertical impulse / (g × stride time).
    pub impulses: Vec<(usize, f64)>,
    pub notes: Vec<String>,
}

fn horizontal_distance(a: [f64; 3], b: [f64; 3], up: [f64; 3]) -> f64 {
    let d = sub(a, b);
    let h = sub(d, up.map(|u| u * dot(d, up)));
    dot(h, h).sqrt()
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Each plate is the leg's when, while it is loaded, its centre of
/// pressure is within 0.3 m (horizontally, median) of the leg's ankle
/// and nearer to it than to the other ankle.
pub(crate) fn leg_force(
    c3d: &C3dFile,
    ankle: &[[f64; 3]],
    other_ankle: Option<&[[f64; 3]]>,
    options: &PlateOptions,
) -> Result<Option<LegForce>, TrialError> {
    let plates = forceplate::plates(c3d)
        .map_err(|e| data_error(&c3d.file, "FORCE_PLATFORM", e.to_string()))?;
    if plates.is_empty() {
        return Ok(None);
    }
    let mut records: Vec<PlateRecord> = Vec::new();
    for p in &plates {
        records.push(forceplate::record(c3d, p, options).map_err(|e| {
            // The file is named once, here: a format error of this
            // file gives only its message.
            let why = match e {
                crate::c3d::C3dError::Format { file, message } if file == c3d.file => message,
                other => other.to_string(),
            };
            data_error(&c3d.file, format!("force plate {}", p.number), why)
        })?);
    }
    let (mine, other, mut notes) = assign_plates(c3d, &records, ankle, other_ankle);
    let record = combine(c3d, &records, &mine);
    let impulses = single_contact_impulses(c3d, &records);
    if mine.is_empty() {
        notes.push("no force plate carries this foot: the force is zero".into());
    }
    notes.push(format!(
        "forces of plates carrying less than {} N are left out (their centre of pressure is undefined)",
        options.threshold
    ));
    Ok(Some(LegForce {
        record,
        plates: mine,
        other_plates: other,
        impulses,
        notes,
    }))
}

/// The plates (their numbers) under this foot and under the other, and a
/// note per plate saying why.
fn assign_plates(
    c3d: &C3dFile,
    records: &[PlateRecord],
    ankle: &[[f64; 3]],
    other_ankle: Option<&[[f64; 3]]>,
) -> (Vec<usize>, Vec<usize>, Vec<String>) {
    let frame_of = |t: f64| -> usize {
        (((t - c3d.frame_time(0)) * c3d.point_rate).round().max(0.0) as usize).min(ankle.len() - 1)
    };
    let mut mine = Vec::new();
    let mut other = Vec::new();
    let mut notes = Vec::new();
    for r in records {
        let distances = |a: &[[f64; 3]]| -> Vec<f64> {
            r.time
                .iter()
                .zip(&r.cop)
                .filter(|(_, c)| c[0].is_finite())
                .map(|(t, c)| (*c, a[frame_of(*t)]))
                .filter(|(_, a)| a.iter().all(|v| v.is_finite()))
                .map(|(c, a)| horizontal_distance(c, a, r.normal))
                .collect()
        };
        let Some(d) = median(distances(ankle)) else {
            continue;
        };
        let d_other = other_ankle.and_then(|a| median(distances(a)));
        if d < 0.3 && d_other.is_none_or(|o| d < o) {
            mine.push(r.number);
        } else {
            other.push(r.number);
        }
        notes.push(format!(
            "force plate {}: centre of pressure {:.3} m from this ankle{} (median while loaded): {}",
            r.number,
            d,
            d_other.map_or(String::new(), |o| format!(", {o:.3} m from the other")),
            if mine.last() == Some(&r.number) { "under this foot" } else { "not this foot's" }
        ));
    }
    (mine, other, notes)
}

/// Where the leg's plates are loaded: the sum of their forces, at the most
/// loaded one's centre of pressure, with the others' moments about it and
/// every free moment as the torque.
fn combine(c3d: &C3dFile, records: &[PlateRecord], mine: &[usize]) -> ForceRecord {
    let n = records[0].time.len();
    let mut record = ForceRecord {
        file: c3d.file.clone(),
        columns: [
            "the plates' forces".into(),
            "the plates' centres of pressure".into(),
            "the plates' free moments".into(),
        ],
        time: records[0].time.clone(),
        force: vec![[0.0; 3]; n],
        point: vec![[0.0; 3]; n],
        torque: vec![[0.0; 3]; n],
    };
    for i in 0..n {
        let loaded: Vec<&PlateRecord> = records
            .iter()
            .filter(|r| mine.contains(&r.number) && r.cop[i][0].is_finite())
            .collect();
        let Some(main) = loaded.iter().max_by(|a, b| {
            let up = |r: &PlateRecord| {
                r.force[i]
                    .iter()
                    .zip(r.normal)
                    .map(|(f, n)| f * n)
                    .sum::<f64>()
            };
            up(a).total_cmp(&up(b))
        }) else {
            continue;
        };
        let p = main.cop[i];
        let mut f = [0.0; 3];
        let mut t = [0.0; 3];
        for r in &loaded {
            let (c, fr) = (r.cop[i], r.force[i]);
            let m = cross(sub(c, p), fr);
            for a in 0..3 {
                f[a] += fr[a];
                t[a] += m[a] + r.free_moment[i] * r.normal[a];
            }
        }
        record.force[i] = f;
        record.point[i] = p;
        record.torque[i] = t;
    }
    record
}

/// One complete contact per plate (unloaded at both ends of the record):
/// its vertical impulse, for the body mass.
fn single_contact_impulses(c3d: &C3dFile, records: &[PlateRecord]) -> Vec<(usize, f64)> {
    let n = records[0].time.len();
    let dt = 1.0 / c3d.analog_rate;
    let mut impulses = Vec::new();
    for r in records {
        let loaded: Vec<bool> = r.cop.iter().map(|c| c[0].is_finite()).collect();
        let starts = loaded.windows(2).filter(|w| !w[0] && w[1]).count();
        if starts == 1 && !loaded[0] && !loaded[n - 1] {
            let impulse: f64 = r
                .force
                .iter()
                .zip(&loaded)
                .filter(|(_, l)| **l)
                .map(|(f, _)| f.iter().zip(r.normal).map(|(a, b)| a * b).sum::<f64>() * dt)
                .sum();
            impulses.push((r.number, impulse));
        }
    }
    impulses
}

impl LegForce {
    /// Body mass from one complete stance of each foot on the plates
    /// and the leg's stride time: over a stride each foot has one
    /// stance, and the vertical impulse of the two equals m g T.
    pub fn body_mass(&self, stride_time: f64) -> Option<f64> {
        let of = |plates: &[usize]| -> Option<f64> {
            let found: Vec<f64> = self
                .impulses
                .iter()
                .filter(|(p, _)| plates.contains(p))
                .map(|(_, i)| *i)
                .collect();
            (found.len() == 1).then(|| found[0])
        };
        let total = of(&self.plates)? + of(&self.other_plates)?;
        (stride_time > 0.0).then(|| total / (9.81 * stride_time))
    }
}
