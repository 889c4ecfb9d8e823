//! Joint centres of a marker set that places none: the Helen Hayes (Davis)
//! and Plug-in Gait markers before a model has run. The hip centre comes
//! from the pelvis's markers by the regression of Harrington et al. (2007,
//! J Biomech 40:595–602: its single-variable equations, from the pelvis's
//! width and depth); the knee and ankle are the lateral epicondyle and
//! malleolus markers. In the sagittal plane the lateral markers stand for
//! the joint centres within their offset along the joint axes (half a
//! knee's or an ankle's width, about 5 cm), of which the plane sees only
//! what the axis turns out of it; the trial's notes say so.

use super::{JointCentres, Leg, TrialError, data_error};
use crate::c3d::C3dFile;
use crate::vec3::{cross, dot, sub, unit};

/// The markers the hip centre and the leg's points come from, by name.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PelvisMarkers {
    /// Right and left anterior superior iliac spines.
    pub asis: [String; 2],
    /// The sacrum: one marker (VSAC, SACR) or the two posterior superior
    /// iliac spines, whose midpoint stands for it.
    pub sacrum: Vec<String>,
    /// The leg's lateral knee and ankle markers.
    pub knee: String,
    pub ankle: String,
}

impl PelvisMarkers {
    /// The usual names (Plug-in Gait's, Helen Hayes'), where the file has
    /// them all for `leg`.
    pub(crate) fn find(c3d: &C3dFile, leg: Leg) -> Option<Self> {
        let has = |name: &str| c3d.point_index(name).is_some();
        let s = match leg {
            Leg::Right => "R",
            Leg::Left => "L",
        };
        let sacrum = [vec!["SACR"], vec!["VSAC"], vec!["RPSI", "LPSI"]]
            .into_iter()
            .find(|names| names.iter().all(|n| has(n)))?;
        let found = PelvisMarkers {
            asis: ["RASI".into(), "LASI".into()],
            sacrum: sacrum.into_iter().map(str::to_owned).collect(),
            knee: format!("{s}KNE"),
            ankle: format!("{s}ANK"),
        };
        let all = [&found.asis[0], &found.asis[1], &found.knee, &found.ankle]
            .into_iter()
            .all(|n| has(n));
        all.then_some(found)
    }

    /// The pelvis markers the hip centre comes from, as the notes list them.
    pub(crate) fn sources(&self) -> String {
        format!(
            "{}, {} and {}",
            self.asis[0],
            self.asis[1],
            self.sacrum.join("/")
        )
    }

    /// How the trial's notes name the hip centre.
    pub(crate) fn hip_name(&self) -> String {
        format!(
            "hip centre from {} (Harrington et al. 2007)",
            self.sources()
        )
    }
}

/// The pelvis's width (between the ASIS) and depth (from their midpoint to
/// the sacrum), m: the medians over the frames that have all three, as the
/// regression takes one pelvis, not a frame's noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PelvisSize {
    pub width: f64,
    pub depth: f64,
}

/// The hip centre of `leg` per frame (NaN where a pelvis marker is), in the
/// markers' unit, whose size in metres is `unit_metres`, and the pelvis's
/// size it used. The pelvis's frame: origin at the ASIS midpoint, z to
/// the right ASIS, x forward (the midpoint seen from the sacrum, square to
/// z), y up (z × x). Harrington's equations in mm: x = −0.24 PD − 9.9,
/// y = −0.30 PW − 10.9, z = ±(0.33 PW + 7.3), + for the right hip.
pub(crate) fn harrington_hip(
    asis: [&[[f64; 3]]; 2],
    sacrum: &[[f64; 3]],
    leg: Leg,
    unit_metres: f64,
) -> Option<(Vec<[f64; 3]>, PelvisSize)> {
    let [right, left] = asis;
    let norm = |a: [f64; 3]| dot(a, a).sqrt();
    let finite = |p: [f64; 3]| p.iter().all(|v| v.is_finite());
    let frames = right.len().min(left.len()).min(sacrum.len());
    let (mut widths, mut depths) = (Vec::new(), Vec::new());
    for i in 0..frames {
        if finite(right[i]) && finite(left[i]) && finite(sacrum[i]) {
            widths.push(norm(sub(right[i], left[i])) * unit_metres);
            depths.push(norm(sub(midpoint(right[i], left[i]), sacrum[i])) * unit_metres);
        }
    }
    let size = PelvisSize {
        width: median(&mut widths)?,
        depth: median(&mut depths)?,
    };
    let mm = 1e-3;
    let forward = (-0.24 * size.depth - 9.9 * mm) / unit_metres;
    let up = (-0.30 * size.width - 10.9 * mm) / unit_metres;
    let lateral = match leg {
        Leg::Right => 1.0,
        Leg::Left => -1.0,
    } * (0.33 * size.width + 7.3 * mm)
        / unit_metres;
    let hip = (0..frames)
        .map(|i| {
            let origin = midpoint(right[i], left[i]);
            let frame = unit(sub(right[i], left[i])).and_then(|z| {
                let back = sub(origin, sacrum[i]);
                let x = unit(sub(back, z.map(|c| c * dot(back, z))))?;
                Some((x, cross(z, x), z))
            });
            match frame {
                Some((x, y, z)) if finite(origin) => {
                    [0, 1, 2].map(|k| origin[k] + forward * x[k] + up * y[k] + lateral * z[k])
                }
                _ => [f64::NAN; 3],
            }
        })
        .collect();
    Some((hip, size))
}

fn midpoint(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| (a[k] + b[k]) / 2.0)
}

fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    })
}

impl JointCentres {
    /// The leg's joint centres from the pelvis markers and the lateral knee
    /// and ankle markers (see the module), and the pelvis's size.
    pub(crate) fn from_pelvis_markers(
        c3d: &C3dFile,
        markers: &PelvisMarkers,
        leg: Leg,
    ) -> Result<(Self, PelvisSize), TrialError> {
        let metres = c3d
            .point_metres()
            .map_err(|e| data_error(&c3d.file, "POINT:UNITS", e.to_string()))?;
        // In metres, as every JointCentres holds them.
        let point = |name: &str| {
            c3d.point(name)
                .map(|p| {
                    p.into_iter()
                        .map(|v| v.map(|x| x * metres))
                        .collect::<Vec<_>>()
                })
                .ok_or_else(|| data_error(&c3d.file, name, "no such point"))
        };
        let (right, left) = (point(&markers.asis[0])?, point(&markers.asis[1])?);
        let sacrum = match markers.sacrum.as_slice() {
            [one] => point(one)?,
            [a, b] => {
                let (a, b) = (point(a)?, point(b)?);
                a.iter().zip(&b).map(|(p, q)| midpoint(*p, *q)).collect()
            }
            _ => return Err(data_error(&c3d.file, "sacrum", "one or two markers")),
        };
        let (hip, size) = harrington_hip([&right, &left], &sacrum, leg, 1.0).ok_or_else(|| {
            data_error(
                &c3d.file,
                markers.hip_name(),
                "no frame has both ASIS and the sacrum: the pelvis's size is unknown",
            )
        })?;
        let names = [
            markers.hip_name(),
            markers.knee.clone(),
            markers.ankle.clone(),
        ];
        let centres = JointCentres {
            file: c3d.file.clone(),
            names,
            t0: c3d.frame_time(0),
            dt: 1.0 / c3d.point_rate,
            hip,
            knee: point(&markers.knee)?,
            ankle: point(&markers.ankle)?,
            unit: c3d.point_unit.clone(),
            unit_metres: metres,
            axes: None,
        };
        Ok((centres, size))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pelvis of width 0.25 m and depth 0.16 m, turned 90° about the
    /// vertical (it faces the lab's +y), in mm: the hip centres by hand.
    #[test]
    fn the_hip_centres_are_harringtons_in_the_pelvis_frame() {
        // Facing +y with z up, the subject's right is +x (y × z).
        let (o, w, d) = ([100.0, 200.0, 900.0], 250.0, 160.0);
        let rasi = [o[0] + w / 2.0, o[1], o[2]];
        let lasi = [o[0] - w / 2.0, o[1], o[2]];
        // Forward is the midpoint seen from the sacrum: the sacrum behind.
        let sacrum = [o[0], o[1] - d, o[2] + 30.0];
        let (right, _) = harrington_hip([&[rasi], &[lasi]], &[sacrum], Leg::Right, 1e-3).unwrap();
        let (left, size) = harrington_hip([&[rasi], &[lasi]], &[sacrum], Leg::Left, 1e-3).unwrap();
        let depth = (d * d + 30.0f64 * 30.0).sqrt();
        assert!((size.width - 0.25).abs() < 1e-12 && (size.depth - depth * 1e-3).abs() < 1e-12);
        // The frame: z = +x (to the right ASIS); x square to z towards the
        // midpoint from the sacrum: (0, d, −30)/|…|; y = z × x.
        let fx = [0.0, d / depth, -30.0 / depth];
        let fy = cross([1.0, 0.0, 0.0], fx);
        let (a, b, c) = (-0.24 * depth - 9.9, -0.30 * w - 10.9, 0.33 * w + 7.3);
        for k in 0..3 {
            let z = [1.0, 0.0, 0.0][k];
            let want_right = o[k] + a * fx[k] + b * fy[k] + c * z;
            let want_left = o[k] + a * fx[k] + b * fy[k] - c * z;
            assert!((right[0][k] - want_right).abs() < 1e-9, "{k}");
            assert!((left[0][k] - want_left).abs() < 1e-9, "{k}");
        }
        // Below and behind the ASIS, about 9 cm to the side: a hip.
        assert!(right[0][2] < o[2] - 70.0 && right[0][1] < o[1] - 40.0);
        assert!((right[0][0] - o[0] - 89.8).abs() < 1e-9);
    }

    #[test]
    fn a_frame_without_a_pelvis_marker_has_no_hip_centre() {
        let nan = [f64::NAN; 3];
        let (rasi, lasi, sacrum) = (
            [125.0, 0.0, 900.0],
            [-125.0, 0.0, 900.0],
            [0.0, -160.0, 900.0],
        );
        let (hip, _) = harrington_hip(
            [&[rasi, nan], &[lasi, lasi]],
            &[sacrum, sacrum],
            Leg::Right,
            1e-3,
        )
        .unwrap();
        assert!(hip[0].iter().all(|v| v.is_finite()));
        assert!(hip[1].iter().all(|v| v.is_nan()));
        assert!(harrington_hip([&[nan], &[lasi]], &[sacrum], Leg::Right, 1e-3).is_none());
    }
}

#[cfg(test)]
mod against_plug_in_gait {
    use super::*;

    /// C3D sample 03 has Plug-in Gait's joint centres (its hip from the
    /// Davis regression, its knee and ankle moved medially by the knee's
    /// and ankle's widths) and the markers they came from. The hip here is
    /// within 15 mm of Plug-in Gait's at every frame (the two regressions
    /// differ by about that); the lateral markers are 40–60 mm from its
    /// knee and ankle centres, along the joint axes, and within 20 mm (the
    /// knee) and 30 mm (the ankle, whose axis turns out with the foot) in
    /// the plane square to the pelvis's lateral axis.
    #[test]
    fn the_centres_from_the_markers_are_near_plug_in_gaits() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/data/c3d-samples/sample_03_gait-pig.c3d"
        );
        let c3d = C3dFile::read(std::path::Path::new(path)).unwrap();
        let markers = PelvisMarkers::find(&c3d, Leg::Right).unwrap();
        let (ours, _) = JointCentres::from_pelvis_markers(&c3d, &markers, Leg::Right).unwrap();
        let pig = JointCentres::from_c3d(&c3d, ["RFEP", "RFEO", "RTIO"]).unwrap();
        let (rasi, lasi) = (c3d.point("RASI").unwrap(), c3d.point("LASI").unwrap());
        let across: Vec<[f64; 3]> = rasi
            .iter()
            .zip(&lasi)
            .map(|(r, l)| sub(*r, *l))
            .filter(|v| v[0].is_finite())
            .collect();
        let lateral = unit([0, 1, 2].map(|k| across.iter().map(|v| v[k]).sum::<f64>())).unwrap();
        let norm = |v: [f64; 3]| dot(v, v).sqrt();
        let largest = |a: &[[f64; 3]], b: &[[f64; 3]], sagittal: bool| {
            let distances: Vec<f64> = a
                .iter()
                .zip(b)
                .map(|(p, q)| sub(*p, *q))
                .filter(|d| d.iter().all(|x| x.is_finite()))
                .map(|d| {
                    if sagittal {
                        norm(sub(d, lateral.map(|l| l * dot(d, lateral))))
                    } else {
                        norm(d)
                    }
                })
                .collect();
            assert!(distances.len() > 100);
            distances.into_iter().fold(0.0, f64::max)
        };
        let hip = largest(&ours.hip, &pig.hip, false);
        let (knee, ankle) = (
            largest(&ours.knee, &pig.knee, true),
            largest(&ours.ankle, &pig.ankle, true),
        );
        let (knee_3d, ankle_3d) = (
            largest(&ours.knee, &pig.knee, false),
            largest(&ours.ankle, &pig.ankle, false),
        );
        eprintln!(
            "hip {hip:.4} m; knee {knee:.4} ({knee_3d:.4} in 3D); ankle {ankle:.4} ({ankle_3d:.4})"
        );
        assert!(hip <= 0.015, "{hip}");
        assert!(knee <= 0.02 && ankle <= 0.03, "{knee} {ankle}");
        assert!(
            (0.03..=0.07).contains(&knee_3d) && (0.03..=0.07).contains(&ankle_3d),
            "{knee_3d} {ankle_3d}"
        );
    }
}
