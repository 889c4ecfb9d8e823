//! Gait data: reading, events on Winter's record, errors that point at the
//! offending place. (The filter and derivatives are checked against scipy in
//! tests/python/test_gait_scipy.py.)

use std::path::{Path, PathBuf};
use transfemoral_knee::gait::{
    self, EventKind, GaitError, GaitEvents, Kinematics, Markers, ZeroLagLowpass,
};
use transfemoral_knee::table::KinematicsTable;

fn winter_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/WinterTableA1.txt")
}

fn write_temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("knee-gait-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn winter_record_events() {
    let m = Markers::read(&winter_path()).unwrap();
    assert_eq!(m.len(), 106);
    // first row: hip (44.94, 78.58) cm
    assert_eq!(m.hip.x[0], 44.94 / 100.0);
    let e = GaitEvents::detect(&m).unwrap();
    let frames: Vec<(EventKind, usize)> = e.events.iter().map(|e| (e.kind, e.index + 1)).collect();
    assert_eq!(
        frames,
        [
            (EventKind::HeelStrike, 28),
            (EventKind::ToeOff, 70),
            (EventKind::HeelStrike, 97)
        ]
    );
    assert_eq!(e.first_stride(), Some(27..=96));
    let stance = e.stance_mask(106);
    assert_eq!(stance[26], 0.0);
    assert_eq!(stance[27], 1.0);
    assert_eq!(stance[68], 1.0);
    assert_eq!(stance[69], 0.0);
    assert_eq!(stance[96], 1.0);
}

#[test]
fn butterworth_coefficients_by_hand() {
    // fc/fs = 1/4: K = tan(π/4) = 1, norm = 2 + √2: b0 = 1/(2+√2), a1 = 0,
    // a2 = (2 − √2)/(2 + √2)
    let (b, a) = ZeroLagLowpass::butterworth(25.0, 100.0)
        .unwrap()
        .coefficients();
    let n = 2.0 + std::f64::consts::SQRT_2;
    // one section: the gain may sit anywhere in b, the polynomial is fixed
    let gain = b[0] * n;
    assert!((b[1] / b[0] - 2.0).abs() < 1e-12 && (b[2] / b[0] - 1.0).abs() < 1e-12);
    assert!((gain - 1.0).abs() < 1e-12, "{b:?}");
    assert!(a[0].abs() < 1e-12);
    assert!((a[1] - (2.0 - std::f64::consts::SQRT_2) / n).abs() < 1e-12);
    assert!(matches!(
        ZeroLagLowpass::butterworth(60.0, 100.0),
        Err(GaitError::Filter { .. })
    ));
}

#[test]
fn filtfilt_keeps_constants() {
    // unit DC gain and a steady-state start: a constant passes unchanged
    let f = ZeroLagLowpass::butterworth(6.0, 1.0 / gait::WINTER_DT).unwrap();
    for v in f.filtfilt(&[2.5; 40]).unwrap() {
        assert!((v - 2.5).abs() < 1e-12, "{v}");
    }
    assert!(matches!(
        f.filtfilt(&[1.0; 9]),
        Err(GaitError::TooShort { .. })
    ));
}

#[test]
fn derivatives_are_exact_on_quadratics() {
    let dt = 0.01;
    let x: Vec<f64> = (0..20)
        .map(|i| {
            let t = i as f64 * dt;
            3.0 * t * t - t + 2.0
        })
        .collect();
    for (i, v) in gait::first_derivative(&x, dt).iter().enumerate() {
        assert!((v - (6.0 * i as f64 * dt - 1.0)).abs() < 1e-9, "{i}: {v}");
    }
    for v in gait::second_derivative(&x, dt) {
        assert!((v - 6.0).abs() < 1e-7, "{v}");
    }
}

#[test]
fn angles_follow_the_sign_convention() {
    // distal end ahead (+x) and below: positive
    assert!((gait::segment_angle(0.0, 1.0, 1.0, 0.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    assert!(gait::segment_angle(0.0, 1.0, -0.1, 0.0) < 0.0);
    let mut a = vec![3.0, -3.1, 3.0];
    gait::unwrap(&mut a);
    assert!((a[1] - (-3.1 + 2.0 * std::f64::consts::PI)).abs() < 1e-15);
    assert_eq!(a[2], 3.0);
}

#[test]
fn marker_csv_round_trips_through_kinematics_csv() {
    let m = Markers::read(&winter_path()).unwrap();
    let mut csv = String::from("time,hip_x,hip_y,knee_x,knee_y,ankle_x,ankle_y\n");
    for i in 0..m.len() {
        csv += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            i as f64 * m.dt,
            m.hip.x[i],
            m.hip.y[i],
            m.knee.x[i],
            m.knee.y[i],
            m.ankle.x[i],
            m.ankle.y[i]
        );
    }
    let from_csv = Markers::read(&write_temp("markers.csv", &csv)).unwrap();
    let a = Kinematics::from_markers(&m, true).unwrap();
    let b = Kinematics::from_markers(&from_csv, true).unwrap();
    for i in 0..a.len() {
        assert!((a.alpha2[i] - b.alpha2[i]).abs() < 1e-6 * (1.0 + a.alpha2[i].abs()));
    }
    let mut out = Vec::new();
    a.write_csv(&mut out).unwrap();
    let back = KinematicsTable::read(&write_temp("kin.csv", std::str::from_utf8(&out).unwrap()))
        .unwrap()
        .kinematics;
    assert_eq!(back, a);
}

#[test]
fn bad_files_name_file_line_and_column() {
    let p = write_temp(
        "bad.csv",
        "time,hip_x,hip_y,knee_x,knee_y,ankle_x,ankle_y\n0,1,2,3,4,5,6\n0.01,1,2,x3,4,5,6\n",
    );
    match Markers::read(&p) {
        Err(GaitError::Parse {
            file,
            line,
            column,
            message,
        }) => {
            assert_eq!(file, p);
            assert_eq!((line, column), (3, 4));
            assert!(
                message.contains("knee_x") && message.contains("x3"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    let p = write_temp("missing.csv", "time,hip_x,hip_y\n0,1,2\n0.01,1,2\n");
    assert!(
        matches!(Markers::read(&p), Err(GaitError::MissingMarker { marker, .. }) if marker == "knee_x")
    );
    let p = write_temp(
        "gap.csv",
        "time,hip_x,hip_y,knee_x,knee_y,ankle_x,ankle_y\n0,1,2,3,4,5,6\n0.01,1,2,3,4,5,6\n0.05,1,2,3,4,5,6\n0.06,1,2,3,4,5,6\n",
    );
    assert!(matches!(
        Markers::read(&p),
        Err(GaitError::NonUniformSampling { line: 3, .. })
    ));
    let winter = std::fs::read_to_string(winter_path()).unwrap();
    let broken = winter.replacen("46.98", "46,98", 1);
    match Markers::read(&write_temp("winter.txt", &broken)) {
        Err(GaitError::Parse { line, column, .. }) => assert_eq!((line, column), (3, 3)),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Markers::read(Path::new("/nonexistent/file")),
        Err(GaitError::Io { .. })
    ));
}

/// The phase-based controller's normal stride is this project's own
/// processing of Winter's table (frames 25 to 93, as `knee inputs` writes
/// them), to the last bit: the constants cannot drift from the data.
#[test]
fn the_controllers_normal_stride_is_winters_processed_table() {
    use transfemoral_knee::model::gait_phase::{
        STRIDE_INTERVAL, STRIDE_SAMPLES, WINTER_KNEE, WINTER_THIGH, WINTER_THIGH_VELOCITY,
    };
    let study =
        transfemoral_knee::study::Study::winter(transfemoral_knee::Params::default()).unwrap();
    let k = &study.kinematics;
    let rows = 24..24 + STRIDE_SAMPLES;
    assert_eq!(&k.theta1[rows.clone()], &WINTER_THIGH[..]);
    assert_eq!(&k.omega1[rows.clone()], &WINTER_THIGH_VELOCITY[..]);
    let knee: Vec<f64> = rows.clone().map(|i| k.theta1[i] - k.theta2[i]).collect();
    assert_eq!(knee, WINTER_KNEE);
    assert!((k.time[1] - k.time[0] - STRIDE_INTERVAL).abs() < 1e-12);
}
