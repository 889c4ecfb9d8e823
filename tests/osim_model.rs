//! The scaled OpenSim model of subject01 as segment values, against the
//! numbers of its file added up by hand: the bodies' masses, centres of mass
//! and inertias, and the joint offsets of the default pose, as they stand in
//! data/opensim-subject01/subject01_simbody.osim.

// The numbers are copied as the .osim writes them.
#![allow(clippy::excessive_precision)]

use std::path::Path;
use transfemoral_knee::osim::OsimModel;

const MODEL: &str = "data/opensim-subject01/subject01_simbody.osim";

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: {a} != {b}"
    );
}

#[test]
fn subject01_right_leg_from_the_file_by_hand() {
    let leg = OsimModel::read(Path::new(MODEL)).unwrap().leg("r").unwrap();
    // Knee: knee_r's translation splines at knee angle 0, between the knots
    // around 0, times the scale factor 1.14724.
    let kx: f64 = 1.14724 * (-0.0031 + (-0.005227 + 0.0031) * 0.174533 / (0.197344 + 0.174533));
    let ky: f64 = 1.14724 * (-0.3966 + (-0.395264 + 0.3966) * 0.174533 / (0.159149 + 0.174533));
    let l1 = (kx * kx + ky * ky).sqrt();
    close(leg.l1, l1, "L1");
    close(leg.m1, 8.9840382307628808, "m1");
    close(
        leg.r1,
        -0.195031 * ky / l1,
        "r1 (the COM projected on hip → knee)",
    );
    close(leg.i1, 0.136382, "I1 (Izz of femur_r)");
    // Below the knee, in tibia_r's frame: talus at the ankle offset, calcn at
    // the subtalar offset from it, toes at the mtp offset from calcn.
    let talus = [0.0, -0.425065];
    let calcn = [talus[0] - 0.0543287, talus[1] - 0.0467314];
    let toes = [calcn[0] + 0.183643, calcn[1] - 0.00205417];
    let bodies = [
        (3.5810008966987099, [0.0, -0.184557], 0.0493565),
        (0.096588021488839201, talus, 0.00096588),
        (
            1.20735026861049,
            [calcn[0] + 0.102708, calcn[1] + 0.0308125],
            0.00396011,
        ),
        (
            0.20920965454482601,
            [toes[0] + 0.0355371, toes[1] + 0.00616251],
            9.6588e-05,
        ),
    ];
    let m2: f64 = bodies.iter().map(|b| b.0).sum();
    let cx = bodies.iter().map(|b| b.0 * b.1[0]).sum::<f64>() / m2;
    let cy = bodies.iter().map(|b| b.0 * b.1[1]).sum::<f64>() / m2;
    let i2: f64 = bodies
        .iter()
        .map(|(m, c, izz)| izz + m * ((c[0] - cx).powi(2) + (c[1] - cy).powi(2)))
        .sum();
    close(leg.m2, m2, "m2");
    close(leg.l2, 0.425065, "L2");
    close(
        leg.r2,
        -cy,
        "r2 (the COM projected on knee → ankle, straight down)",
    );
    close(leg.i2, i2, "I2");
    close(leg.body_mass, 72.6, "body mass");
}

#[test]
fn the_left_leg_mirrors_the_right() {
    let model = OsimModel::read(Path::new(MODEL)).unwrap();
    let (r, l) = (model.leg("r").unwrap(), model.leg("l").unwrap());
    for (a, b, what) in [
        (r.m2, l.m2, "m2"),
        (r.r2, l.r2, "r2"),
        (r.i2, l.i2, "i2"),
        (r.l1, l.l1, "l1"),
    ] {
        close(a, b, what);
    }
}

#[test]
fn a_model_without_the_leg_names_its_joints() {
    let model = OsimModel::read(Path::new(MODEL)).unwrap();
    let err = model.leg("x").unwrap_err().to_string();
    assert!(
        err.contains("subject01_simbody.osim")
            && err.contains("no joint hip_x")
            && err.contains("knee_r"),
        "{err}"
    );
    let err = OsimModel::parse(Path::new("m.osim"), "<OpenSimDocument><Model name=\"m\"><BodySet><objects><Body name=\"b\"><mass>one</mass></Body></objects></BodySet></Model></OpenSimDocument>")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("m.osim:") && err.contains("\"one\"") && err.contains("body b"),
        "{err}"
    );
}

const RAJAGOPAL: &str = "data/opensim-rajagopal2016-walk/reference/subject_scaled_walk.osim";

/// Rajagopal2016, scaled: its femur carries two joints, the walker knee
/// (to the tibia, then the ankle) and the patellofemoral joint (to the
/// patella, rotated 0.0011 rad in the default pose, with nothing below it).
/// The knee is the joint that goes on to the ankle; the patella is no
/// segment of the planar leg and its rotation does not refuse the model.
#[test]
fn rajagopal2016_right_leg_without_the_patella() {
    let model = OsimModel::read(Path::new(RAJAGOPAL)).unwrap();
    let leg = model.leg("r").unwrap();
    // The bodies' masses as the file writes them.
    close(leg.m1, 10.502679075620215, "m1 (femur_r only)");
    let below_knee =
        4.1863249266628628 + 0.11291503510891066 + 1.4114379388613831 + 0.24457396604590045;
    close(
        leg.m2,
        below_knee,
        "m2 (tibia, talus, calcn, toes; no patella)",
    );
    assert!((0.35..0.5).contains(&leg.l1), "L1 = {}", leg.l1);
    assert!((0.35..0.5).contains(&leg.l2), "L2 = {}", leg.l2);
}

/// Which way each model's knee and hip coordinates grow in flexion, read
/// from their ranges: gait2354's knee_angle_r is negative in flexion,
/// Rajagopal2016's walker knee positive, its hips positive; gait2354's hip
/// range is symmetric (±120°) and says nothing.
#[test]
fn the_flexion_sign_of_each_coordinate_comes_from_its_range() {
    use transfemoral_knee::osim::Flexion;
    let gait2354 = OsimModel::read(Path::new(MODEL)).unwrap();
    let rajagopal = OsimModel::read(Path::new(RAJAGOPAL)).unwrap();
    assert_eq!(gait2354.flexion("knee_angle_r"), Some(Flexion::Negative));
    assert_eq!(rajagopal.flexion("knee_angle_r"), Some(Flexion::Positive));
    assert_eq!(rajagopal.flexion("hip_flexion_r"), Some(Flexion::Positive));
    assert_eq!(rajagopal.flexion("hip_flexion_l"), Some(Flexion::Positive));
    assert_eq!(gait2354.flexion("hip_flexion_r"), None);
    assert_eq!(gait2354.flexion("no_such_coordinate"), None);
}
