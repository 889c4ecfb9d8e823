//! The library's `lab::analyze`, as a program other than the CLI calls it:
//! a Request of the trial's files, an Analysis of plain values, and errors
//! and notes in the library's own words (its fields, never a flag).

use std::path::{Path, PathBuf};
use transfemoral_knee::lab::{self, LabError, Request, Segments};
use transfemoral_knee::trial::{LibraryWords, Note};

fn data(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(path)
}

fn subject01() -> Request {
    let mut r = Request::new(data("opensim-subject01/derived/joint_centres.trc"));
    r.grf = Some(data("opensim-subject01/subject01_walk1_grf.mot"));
    r.external_loads = Some(data("opensim-subject01/subject01_walk1_grf.xml"));
    r
}

fn refusal(request: &Request) -> String {
    match lab::analyze(request) {
        Ok(_) => panic!("{} was analysed", request.markers.display()),
        Err(e) => {
            let worded = e.worded(&LibraryWords);
            assert_eq!(worded, e.to_string(), "Display is the library's words");
            assert!(!worded.contains("--"), "{worded}");
            worded
        }
    }
}

#[test]
fn a_trial_is_analysed_into_frames_a_stride_and_a_comparison() {
    let mut r = subject01();
    r.segments = Segments::Osim(data("opensim-subject01/subject01_simbody.osim"));
    r.compare = Some(data("opensim-subject01/derived/inverse_dynamics.sto"));
    let a = lab::analyze(&r).expect("subject01 analyses");
    let frames = a.trial.kinematics.time.len();
    assert_eq!(a.inputs.len(), frames);
    assert_eq!(a.outputs.len(), frames);
    let reference = a.reference.as_ref().expect("a reference");
    assert_eq!(reference.knee.len(), frames);
    let (number, stride) = a.stride.expect("a stride");
    assert_eq!(number, 1);
    let table = a.stride_table.as_ref().expect("a stride table");
    assert_eq!(table.knee_torque.len(), 101);
    assert!(table.reference.is_some());
    assert!((table.toe_off_percent - 100.0 * stride.stance_fraction()).abs() < 1e-12);
    // The stride's RMSE lies between its phases' (a mean of squares).
    let knee = a.knee_rmse.expect("a knee RMSE");
    let (stance, swing) = (knee.stance.unwrap(), knee.swing.unwrap());
    assert!(stance.min(swing) <= knee.stride.unwrap() && knee.stride.unwrap() <= stance.max(swing));
    let summary = a.summary(&LibraryWords);
    assert_eq!(summary.frames, frames);
    assert_eq!(summary.body_mass, Some(72.6));
    assert_eq!(summary.parameters.L1, a.trial.thigh_length);
}

#[test]
fn refusals_name_the_files_and_the_request_fields() {
    let mut no_force = subject01();
    no_force.grf = None;
    no_force.external_loads = None;
    let m = refusal(&no_force);
    assert!(
        m.contains("joint_centres.trc: no ground reaction force for the right foot"),
        "{m}"
    );
    assert!(m.contains("Request::require_force"), "{m}");

    let mut stride = subject01();
    stride.stride = 2;
    let m = refusal(&stride);
    assert!(
        m.contains("stride 2: the trial has 1 complete stride"),
        "{m}"
    );
    assert!(m.contains("Request::stride between 1 and 1"), "{m}");

    let mut per_kg = subject01();
    per_kg.per_kg = true;
    assert!(refusal(&per_kg).contains("Segments::BodyMass"));

    let mut which = subject01();
    which.external_loads = None;
    let m = refusal(&which);
    assert!(m.contains("subject01_walk1_grf.mot: which force set is the right foot's (the file has ground_force_v, 1_ground_force_v)?"), "{m}");

    let mut model = subject01();
    model.segments = Segments::Osim(data("opensim-subject01/subject01_walk1_grf.xml"));
    let m = refusal(&model);
    assert!(
        m.contains("subject01_walk1_grf.xml") && m.contains("ParamOverrides"),
        "{m}"
    );
    match lab::analyze(&model) {
        Err(LabError::Segments { file, .. }) => assert!(file.ends_with("subject01_walk1_grf.xml")),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn a_note_says_what_to_change_in_the_library_words() {
    let a = lab::analyze(&subject01()).expect("subject01 analyses");
    let paper: &Note = a
        .notes
        .iter()
        .find(|n| {
            n.text
                .starts_with("segment masses and inertias: the paper's")
        })
        .expect("the paper's segments are noted");
    assert!(paper.to_string().contains("Segments::Osim"), "{paper}");
    assert!(
        a.notes_worded(&LibraryWords)
            .iter()
            .all(|n| !n.contains("--"))
    );
}

/// The heel strikes the motion gives (the ankle farthest ahead of the hip),
/// against the force plates' (subject01, Rajagopal2016) and the file's
/// events (C3D sample 03, Plug-in Gait's and its raw markers'): every heel
/// strike of the reference inside the frames has one of the motion 5 to 40
/// ms before it, and none other within 0.3 s. This bounds the stride a
/// trial closes by the motion where the foot misses the plates.
#[test]
fn the_motions_heel_strikes_come_just_before_the_plates_and_the_files() {
    use transfemoral_knee::gait::EventKind;
    use transfemoral_knee::trial::heel_strikes_from_motion;
    let mut rajagopal = Request::new(data("opensim-rajagopal2016-walk/derived/joint_centres.trc"));
    rajagopal.grf = Some(data("opensim-rajagopal2016-walk/ExpData/grf_walk.mot"));
    rajagopal.external_loads = Some(data("opensim-rajagopal2016-walk/ID/grf_walk.xml"));
    let pig = Request::new(data("c3d-samples/sample_03_gait-pig.c3d"));
    let mut checked = 0;
    for request in [subject01(), rajagopal, pig] {
        let a = lab::analyze(&request).expect("analyses");
        let time = &a.trial.kinematics.time;
        let motion = heel_strikes_from_motion(&a.trial.markers);
        for e in a
            .trial
            .events
            .iter()
            .filter(|e| e.kind == EventKind::HeelStrike)
        {
            if e.time < time[0] + 0.1 || e.time > time[time.len() - 1] - 0.1 {
                continue;
            }
            let near: Vec<f64> = motion
                .iter()
                .map(|m| m - e.time)
                .filter(|d| d.abs() < 0.3)
                .collect();
            assert!(
                near.len() == 1 && (-0.040..=-0.005).contains(&near[0]),
                "{}: heel strike {:.4} s, the motion's {near:?}",
                request.markers.display(),
                e.time
            );
            eprintln!("{}: {:.1} ms", request.markers.display(), near[0] * 1e3);
            checked += 1;
        }
    }
    assert!(checked >= 5, "{checked}");
}
