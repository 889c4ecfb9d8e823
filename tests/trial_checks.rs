//! A gait lab's trial into the model (src/trial.rs), on subject01's joint
//! centres (OpenSim IK, data/opensim-subject01/derived/) and its measured
//! force: the same trial recorded in another lab frame gives the same
//! torques, and each kind of bad file gets an error naming the file, the
//! column and what to pass.

use std::path::{Path, PathBuf};
use transfemoral_knee::Params;
use transfemoral_knee::model::GrfPoint;
use transfemoral_knee::opensim::{Storage, TrcFile};
use transfemoral_knee::trial::{
    self, ForceRecord, JointCentres, LibraryWords, Trial, TrialOptions,
};

const DIR: &str = "data/opensim-subject01";
const NAMES: [&str; 3] = ["RIGHT HIP", "RIGHT KNEE", "RIGHT ANKLE"];

fn centres() -> JointCentres {
    let path = PathBuf::from(DIR).join("derived/joint_centres.trc");
    let trc = TrcFile::read(&path).unwrap();
    JointCentres::from_trc(&path, &trc, NAMES).unwrap()
}

fn force() -> ForceRecord {
    let path = PathBuf::from(DIR).join("subject01_walk1_grf.mot");
    let storage = Storage::read(&path).unwrap();
    ForceRecord::from_storage(
        &path,
        &storage,
        "ground_force_v",
        "ground_force_p",
        "ground_torque_",
    )
    .unwrap()
}

/// Every lab vector (markers, force, point, torque) turned by `f`.
fn relabel(c: &mut JointCentres, r: &mut ForceRecord, f: impl Fn([f64; 3]) -> [f64; 3]) {
    for s in [
        &mut c.hip,
        &mut c.knee,
        &mut c.ankle,
        &mut r.force,
        &mut r.point,
        &mut r.torque,
    ] {
        for v in s.iter_mut() {
            *v = f(*v);
        }
    }
}

fn knee_torques(t: &Trial) -> Vec<f64> {
    let p = Params {
        grf_point: GrfPoint::Given,
        l1: t.thigh_length,
        l2: t.shank_length,
        ..Params::default()
    };
    t.inputs(0.0)
        .iter()
        .map(|x| p.evaluate(x).unwrap().tau2)
        .collect()
}

fn assert_same(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-9 * scale, "{what}[{i}]: {x} != {y}");
    }
}

#[test]
fn a_walk_toward_minus_x_is_mirrored_and_said() {
    let reference = trial::build(centres(), Some(force()), &TrialOptions::default()).unwrap();
    assert_eq!(reference.forward.to_string(), "+x");
    assert_eq!(reference.up.to_string(), "+y");
    // The same walk recorded in a lab turned by 180° about the vertical.
    let (mut c, mut r) = (centres(), force());
    relabel(&mut c, &mut r, |[x, y, z]| [-x, y, -z]);
    let turned = trial::build(c, Some(r), &TrialOptions::default()).unwrap();
    assert_eq!(turned.forward.to_string(), "-x");
    assert!(
        turned
            .notes
            .iter()
            .any(|n| n.contains("walking direction: -x") && n.contains("mirrored")),
        "{:?}",
        turned.notes
    );
    assert_same(&knee_torques(&turned), &knee_torques(&reference), "tau2");
    assert_same(
        &turned.kinematics.theta2,
        &reference.kinematics.theta2,
        "theta2",
    );
    assert_eq!(turned.strides, reference.strides);
}

#[test]
fn a_z_up_lab_is_detected() {
    let reference = trial::build(centres(), Some(force()), &TrialOptions::default()).unwrap();
    // x forward, z up, y to the left (a proper rotation about x).
    let (mut c, mut r) = (centres(), force());
    relabel(&mut c, &mut r, |[x, y, z]| [x, -z, y]);
    let turned = trial::build(c, Some(r), &TrialOptions::default()).unwrap();
    assert_eq!(turned.up.to_string(), "+z");
    assert_eq!(turned.forward.to_string(), "+x");
    assert!(
        turned.notes.iter().any(|n| n.contains("vertical axis: +z")),
        "{:?}",
        turned.notes
    );
    assert_same(&knee_torques(&turned), &knee_torques(&reference), "tau2");
}

#[test]
fn markers_in_the_wrong_unit_are_refused_with_the_unit_to_pass() {
    let mut c = centres();
    for s in [&mut c.hip, &mut c.knee, &mut c.ankle] {
        for v in s.iter_mut() {
            *v = v.map(|a| a * 1000.0);
        }
    }
    let err = trial::build(c, None, &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("joint_centres.trc")
            && err.contains("RIGHT HIP → RIGHT KNEE")
            && err.contains("far from 0.2–0.7 m")
            && err.contains("0.2")
            && err.contains("if the numbers were in mm: read the marker file in mm"),
        "{err}"
    );
}

#[test]
fn gaps_are_an_error_with_their_time_range_or_filled_on_request() {
    let mut c = centres();
    for v in &mut c.knee[50..55] {
        v[0] = f64::NAN;
    }
    let err = trial::build(c.clone(), None, &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("joint_centres.trc: RIGHT KNEE:")
            && err.contains("0.8333 to 0.9000 s (5 frames)")
            && err.contains("TrialOptions::fill_gaps to 5"),
        "{err}"
    );
    let options = TrialOptions {
        fill_gaps: 5,
        ..TrialOptions::default()
    };
    let filled = trial::build(c.clone(), None, &options).unwrap();
    assert!(
        filled.notes.iter().any(|n| n.contains("filled 5 missing")),
        "{:?}",
        filled.notes
    );
    // A gap at the end cannot be interpolated: the message says to cut it.
    let n = c.ankle.len();
    c.ankle[n - 1][1] = f64::NAN;
    let err = trial::build(c, None, &options).unwrap_err().to_string();
    assert!(
        err.contains("RIGHT ANKLE") && err.contains("TrialOptions::start/end"),
        "{err}"
    );
}

#[test]
fn a_force_record_beside_the_trial_is_refused_with_both_ranges() {
    let mut r = force();
    for t in &mut r.time {
        *t += 10.0;
    }
    let err = trial::build(centres(), Some(r), &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("subject01_walk1_grf.mot: time:")
            && err.contains("covers 10 to 12.5 s")
            && err.contains("joint_centres.trc cover 0 to 2.5 s")
            && err.contains("do not overlap"),
        "{err}"
    );
    // Half the record: the frames outside it are left out, and said so.
    let mut r = force();
    let keep = r.time.iter().position(|&t| t > 1.0).unwrap();
    for s in [&mut r.force, &mut r.point, &mut r.torque] {
        s.truncate(keep);
    }
    r.time.truncate(keep);
    let t = trial::build(centres(), Some(r), &TrialOptions::default()).unwrap();
    assert!(t.kinematics.time.last().unwrap() <= &1.0);
    assert!(
        t.notes
            .iter()
            .any(|n| n.contains("analysing the frames from 0 to")),
        "{:?}",
        t.notes
    );
}

#[test]
fn missing_columns_and_markers_name_what_the_file_has() {
    let path = Path::new(DIR).join("subject01_walk1_grf.mot");
    let storage = Storage::read(&path).unwrap();
    let err =
        ForceRecord::from_storage(&path, &storage, "2_ground_force_v", "2_ground_force_p", "")
            .unwrap_err()
            .to_string();
    assert!(
        err.contains("2_ground_force_vx") && err.contains("ground_force_v, 1_ground_force_v"),
        "{err}"
    );
    let path = Path::new(DIR).join("subject01_walk1.trc");
    let trc = TrcFile::read(&path).unwrap();
    let err = JointCentres::from_trc(&path, &trc, NAMES)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("subject01_walk1.trc: RIGHT HIP: no such marker")
            && err.contains("R.Thigh.Upper")
            && err.contains("opensim_joint_centres.py"),
        "{err}"
    );
    // The vertical axis named wrong: the leg does not stand on it.
    let options = TrialOptions {
        up: Some("x".parse().unwrap()),
        ..TrialOptions::default()
    };
    let err = trial::build(centres(), None, &options)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("with +x as the vertical axis") && err.contains("TrialOptions::up"),
        "{err}"
    );
}

#[test]
fn events_from_the_force_bracket_a_stride_of_the_right_foot() {
    let t = trial::build(centres(), Some(force()), &TrialOptions::default()).unwrap();
    // The .mot's ground_force_vy crosses 20 N between the rows at 0.6167
    // and 0.6183 s (up), 1.4083 and 1.41 s (down), 1.8517 and 1.8533 s (up)
    // (found with awk over the file).
    let s = t.strides.first().expect("one complete stride");
    assert!((0.6167..=0.6183).contains(&s.heel_strike), "{s:?}");
    assert!((1.4083..=1.41).contains(&s.toe_off), "{s:?}");
    assert!((1.8517..=1.8533).contains(&s.next_heel_strike), "{s:?}");
    assert_eq!(
        t.strides.len(),
        1,
        "the second right stride ends after 2.5 s"
    );
    let stride = trial::normalise(s, &t.kinematics.time, &t.kinematics.time);
    assert_eq!(stride.len(), 101);
    assert!(
        (stride[0] - s.heel_strike).abs() < 1e-12
            && (stride[100] - s.next_heel_strike).abs() < 1e-12
    );
}

#[test]
fn the_force_can_be_low_passed_before_resampling() {
    let raw = trial::build(centres(), Some(force()), &TrialOptions::default()).unwrap();
    let options = TrialOptions {
        grf_lowpass: Some(15.0),
        ..TrialOptions::default()
    };
    let filtered = trial::build(centres(), Some(force()), &options).unwrap();
    let peak = |t: &Trial| {
        t.force
            .as_ref()
            .unwrap()
            .f2
            .iter()
            .cloned()
            .fold(0.0, f64::max)
    };
    // A 15 Hz low-pass keeps a walking force's peak within a few per cent.
    assert!(
        (peak(&filtered) / peak(&raw) - 1.0).abs() < 0.03,
        "{} {}",
        peak(&filtered),
        peak(&raw)
    );
    assert_ne!(filtered.force, raw.force);
    // A record with a sample missing cannot be filtered as uniform.
    let mut r = force();
    for s in [&mut r.force, &mut r.point, &mut r.torque] {
        s.remove(100);
    }
    r.time.remove(100);
    let err = trial::build(centres(), Some(r), &options)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("off the uniform grid") && err.contains("TrialOptions::grf_lowpass"),
        "{err}"
    );
}

/// Events given by a file (as a C3D's EVENT group is) can bracket a stride
/// whose stance lies on no force plate: such a stride is left out with a
/// note, not normalised with no force in stance.
#[test]
fn a_stride_whose_stance_is_on_no_force_plate_is_left_out_and_said() {
    use transfemoral_knee::gait::EventKind::{HeelStrike, ToeOff};
    use transfemoral_knee::trial::Event;
    let event = |kind, time| Event { kind, time };
    let options = TrialOptions {
        // Before 0.617 s the right foot is off the plate: a stance there is
        // not on the force record.
        events: Some(vec![
            event(HeelStrike, 0.1),
            event(ToeOff, 0.45),
            event(HeelStrike, 0.6175),
            event(ToeOff, 1.409),
            event(HeelStrike, 1.8525),
        ]),
        ..TrialOptions::default()
    };
    let t = trial::build(centres(), Some(force()), &options).unwrap();
    assert_eq!(t.strides.len(), 1, "{:?}", t.strides);
    assert_eq!(t.strides[0].heel_strike, 0.6175);
    let note = t
        .notes
        .iter()
        .find(|n| n.contains("left out"))
        .expect("a note on the stride left out");
    assert!(
        note.contains("from 0.100 to 0.618 s") && note.contains("not on the force record"),
        "{note}"
    );
}

/// On a short window (0.6 to 1.0 s of subject01) the ankle's swing points
/// backwards; the force's braking and propulsion in each stance decide,
/// and follow the lab when it is turned by 180°.
#[test]
fn the_walking_direction_comes_from_the_force_where_there_is_one() {
    let window = TrialOptions {
        start: Some(0.6),
        end: Some(1.0),
        ..TrialOptions::default()
    };
    let t = trial::build(centres(), Some(force()), &window).unwrap();
    assert_eq!(t.forward.to_string(), "+x", "{:?}", t.notes);
    assert!(
        t.notes
            .iter()
            .any(|n| n.contains("braking and propulsion") && n.contains("pointed the other way")),
        "{:?}",
        t.notes
    );
    let (mut c, mut r) = (centres(), force());
    relabel(&mut c, &mut r, |[x, y, z]| [-x, y, -z]);
    let turned = trial::build(c, Some(r), &window).unwrap();
    assert_eq!(turned.forward.to_string(), "-x", "{:?}", turned.notes);
    // Without a force nothing tells on this window: subject01 walks on a
    // treadmill (the hip stays within 5 cm), and the right ankle is in
    // stance throughout, whose sweep back the swing cue took for a swing
    // (it said -x and mirrored the trial). Refused, with the hint.
    let Err(refused) = trial::build(centres(), None, &window) else {
        panic!("not refused")
    };
    let words = refused.worded(&LibraryWords);
    assert!(
        words.contains("cannot be told") && words.contains("TrialOptions::forward"),
        "{words}"
    );
    // The whole trial holds swings: the swing decides, +x.
    let whole = trial::build(centres(), None, &TrialOptions::default()).unwrap();
    assert_eq!(whole.forward.to_string(), "+x", "{:?}", whole.notes);
}

/// On a treadmill the hip stays; running, the ankle's motion relative to
/// the hip is nearly as fast forward as back; without a force nothing
/// tells the direction, and the trial is refused with the hint to give it
/// (a mirrored trial gives torques of the wrong sign). Synthetic: a hip
/// held at the lab's origin, the ankle swinging on a circle of 0.9 m about
/// it, forward in 45 % of the cycle and back in 55 % (running's short
/// stance on a belt at speed: the two speeds 1.2 times apart); with the
/// hip progressing at 3 m/s the same motion is a run overground and reads
/// as +x.
#[test]
fn a_treadmill_run_without_force_is_refused_with_the_hint_to_give_the_direction() {
    use std::f64::consts::PI;
    let dt = 0.005;
    let trial_of = |speed: f64| {
        let mut c = centres();
        let n = 400;
        (c.dt, c.t0) = (dt, 0.0);
        let (mut hip, mut knee, mut ankle) = (vec![], vec![], vec![]);
        for t in (0..n).map(|i| i as f64 * dt) {
            // The swing angle: forward over 0.45 of a 0.7 s cycle, back over 0.55.
            let p = (t / 0.7).fract();
            let a: f64 = if p < 0.45 {
                -0.5 + p / 0.45
            } else {
                0.5 - (p - 0.45) / 0.55
            } * 0.9;
            let h = [speed * t, 0.95, 0.1];
            hip.push(h);
            knee.push([h[0] + 0.45 * a.sin(), h[1] - 0.45 * a.cos(), 0.1]);
            ankle.push([
                h[0] + 0.9 * a.sin(),
                h[1] - 0.9 * a.cos() + 0.05 * (PI * p).sin(),
                0.1,
            ]);
        }
        (c.hip, c.knee, c.ankle) = (hip, knee, ankle);
        c
    };
    let Err(refused) = trial::build(trial_of(0.0), None, &TrialOptions::default()) else {
        panic!("not refused")
    };
    let words = refused.worded(&LibraryWords);
    assert!(
        words.contains("cannot be told") && words.contains("TrialOptions::forward"),
        "{words}"
    );
    let overground = trial::build(trial_of(3.0), None, &TrialOptions::default()).unwrap();
    assert_eq!(
        overground.forward.to_string(),
        "+x",
        "{:?}",
        overground.notes
    );
}

/// The flexion axes: axis points along the lab's medio-lateral axis add
/// nothing (the planar model's own axis); the model's axes of the example
/// (subject01's derived file) add the force's moment out of the plane in
/// stance and nothing where there is no force, and survive a crop.
#[test]
fn flexion_axes_along_the_lab_axis_add_nothing_and_the_models_add_in_stance() {
    let path = PathBuf::from(DIR).join("derived/joint_centres.trc");
    let trc = TrcFile::read(&path).unwrap();
    let axes = ["RIGHT HIP AXIS", "RIGHT KNEE AXIS"];
    let window = TrialOptions {
        start: Some(0.5),
        end: Some(2.0),
        ..TrialOptions::default()
    };
    let with_axes = centres().with_axes(&trc, axes).unwrap();
    let mut along_lab = with_axes.clone();
    let lab = along_lab.axes.as_mut().unwrap();
    for (points, centre) in [
        (&mut lab.hip, &along_lab.hip),
        (&mut lab.knee, &along_lab.knee),
    ] {
        for (p, c) in points.iter_mut().zip(centre) {
            *p = [c[0], c[1], c[2] + 0.1];
        }
    }
    let terms = |c: JointCentres| {
        let t = trial::build(c, Some(force()), &window).unwrap();
        t.force.unwrap().about_axes.unwrap()
    };
    let zero = terms(along_lab);
    assert!(zero.knee.iter().chain(&zero.hip).all(|v| v.abs() < 1e-9));
    let model = terms(with_axes);
    let largest = model.knee.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(largest > 1.0, "{largest}");
    let t = trial::build(centres(), Some(force()), &window).unwrap();
    let f = t.force.unwrap();
    for (i, term) in model.knee.iter().enumerate() {
        if f.f2[i].abs() < 1e-9 && f.f1[i].abs() < 1e-9 {
            assert!(
                term.abs() < 1e-9,
                "a term without force at frame {i}: {term}"
            );
        }
    }
    assert_eq!(model.knee.len(), t.kinematics.len());
}

/// A flexion-axis marker that gives no axis is refused, not turned into
/// NaN torques or a wrong sign: one on the joint centre (no direction),
/// one 60° off the lab's medio-lateral axis (a wrong marker); the message
/// names the marker, the time and what to do.
#[test]
fn a_flexion_axis_marker_that_gives_no_axis_is_refused() {
    let path = PathBuf::from(DIR).join("derived/joint_centres.trc");
    let trc = TrcFile::read(&path).unwrap();
    let with_axes = centres()
        .with_axes(&trc, ["RIGHT HIP AXIS", "RIGHT KNEE AXIS"])
        .unwrap();
    // Where the axis marker goes, from the knee centre.
    type Place = fn([f64; 3]) -> [f64; 3];
    let cases: [(Place, &str); 2] = [
        (|c| c, "within 1 mm of RIGHT KNEE"),
        (
            |c| {
                let r = 0.1;
                let tilt = 60f64.to_radians();
                [c[0] + r * tilt.sin(), c[1], c[2] + r * tilt.cos()]
            },
            "60.0° off the lab's medio-lateral axis",
        ),
    ];
    for (place, words) in cases {
        let mut c = with_axes.clone();
        let centres_knee = c.knee.clone();
        let axes = c.axes.as_mut().unwrap();
        for (p, k) in axes.knee.iter_mut().zip(&centres_knee) {
            *p = place(*k);
        }
        let Err(refused) = trial::build(c, Some(force()), &TrialOptions::default()) else {
            panic!("not refused: {words}")
        };
        let text = refused.worded(&LibraryWords);
        assert!(
            text.contains(words) && text.contains("RIGHT KNEE AXIS") && text.contains("with_axes"),
            "{text}"
        );
    }
}
