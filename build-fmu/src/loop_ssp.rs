//! The SSP 1.0 system model `TransfemoralLegLoop.ssp`: a recorded trial
//! (GaitPlayback) moves the thigh of the leg as a plant (TransfemoralLeg);
//! the knee controller (KneeController) reads the plant's knee angle and
//! velocity and the load, and its torque command drives the plant's knee.
//! The ground's force and its point drive the plant (grf_point = 2; Winter's
//! record has none, a trial's record has it). Parameter sets: the plant's
//! initial shank state from the record's first row, the controller's
//! initial phase (Winter's record starts in swing); a variant with the
//! passive knee (the swing study's damper, no torque). The same writer
//! packages a user's trial (`knee analyze --loop-package`, [`crate::trial_loop`]).

use crate::model_description::{W, close, empty, fmt_real, open, s};
use crate::ssp::{
    OMS, Value, component, finish, oms_fixed_step_master, open_system, parameter_set, write_units,
};
use quick_xml::Writer;

/// The communication step of the loop, s: a controller's rate (the
/// playback interpolates the record between its samples).
pub const LOOP_STEP: f64 = 1e-3;
/// The record's length, s (Winter's 106 frames at 0.0143 s).
pub const LOOP_STOP: f64 = 1.5;

/// The playback's outputs that move the plant: the thigh, the ground's
/// force and its point.
const THIGH: [(&str, &str); 9] = [
    ("theta1", "rad"),
    ("omega1", "rad/s"),
    ("alpha1", "rad/s2"),
    ("hip_ax", "m/s2"),
    ("hip_ay", "m/s2"),
    ("F1", "N"),
    ("F2", "N"),
    ("cop_dx", "m"),
    ("cop_dy", "m"),
];

/// A connector of the system: (component, connector).
type End = (&'static str, &'static str);

/// The loop's connections, start → end: the thigh's angle and velocity
/// (an IMU on the socket) and the load to the controller, the plant's knee
/// to the controller, its torque to the plant.
const LOOP: [(End, End); 6] = [
    (("playback", "theta1"), ("controller", "thigh_angle")),
    (("playback", "omega1"), ("controller", "thigh_velocity")),
    (("playback", "F2"), ("controller", "load")),
    (("leg", "knee_angle"), ("controller", "knee_angle")),
    (("leg", "knee_velocity"), ("controller", "knee_velocity")),
    (("controller", "knee_torque"), ("leg", "knee_torque")),
];

/// A parameter set of one component: (name, value, unit; None: Integer).
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentSet {
    pub file: &'static str,
    pub description: String,
    pub values: Vec<(&'static str, f64, Option<&'static str>)>,
}

/// The loop's two systems in one package: the controlled knee
/// (SystemStructure.ssd, the default) and the passive knee, a variant SSD
/// beside it (SSP 1.0 §3: further .ssd files in the archive's root are
/// variants of the system).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Controlled,
    Passive,
}

impl Variant {
    pub const ALL: [Variant; 2] = [Variant::Controlled, Variant::Passive];

    /// The SSD's file name in the archive's root.
    pub fn ssd_file(self) -> &'static str {
        match self {
            Variant::Controlled => "SystemStructure.ssd",
            Variant::Passive => "PassiveKnee.ssd",
        }
    }

    /// The plant's and the controller's parameter set files.
    pub fn set_files(self) -> [&'static str; 2] {
        match self {
            Variant::Controlled => ["leg.ssv", "controller.ssv"],
            Variant::Passive => ["leg-passive.ssv", "controller-passive.ssv"],
        }
    }
}

/// The passive knee's damper: the swing study's (`knee swing` on Winter's
/// record, its default dampers, the knee damper β2 (ω2 − ω1)) closest to
/// the recorded swing.
pub fn passive_beta2() -> anyhow::Result<f64> {
    use transfemoral_knee::model::{FrictionModel, KneeJoint, Params};
    use transfemoral_knee::swing::{STUDY_BETA2, SwingRecord, SwingStudy};
    let params = Params {
        friction_model: FrictionModel::RelativeKnee,
        ..Params::default()
    };
    let study = transfemoral_knee::study::Study::winter(params)?;
    let record = SwingRecord::from_events(study.kinematics, &study.events, "Winter's Table A.1")?;
    let knees: Vec<KneeJoint> = STUDY_BETA2
        .iter()
        .map(|&beta2| KneeJoint {
            beta2,
            ..KneeJoint::default()
        })
        .collect();
    let swings = SwingStudy::run(&params, &record, &knees, 0.0)?;
    Ok(swings.best().map_or(0.0, |s| s.knee.beta2))
}

/// The parameter sets bound to the plant and the controller, from the
/// record's first row (θ2, ω2 at t = 0); the passive knee's damper
/// `passive_beta2`.
pub fn parameter_sets(
    variant: Variant,
    theta2: f64,
    omega2: f64,
    passive_beta2: f64,
) -> [ComponentSet; 2] {
    let [leg, controller] = variant.set_files();
    let start = [
        ("theta2_start", theta2, Some("rad")),
        ("omega2_start", omega2, Some("rad/s")),
    ];
    let relative = transfemoral_knee::knee_fmu::variables::friction_model_item(
        transfemoral_knee::model::FrictionModel::RelativeKnee,
    );
    match variant {
        Variant::Controlled => [
            ComponentSet {
                file: leg,
                description: "The plant: the shank's angle and velocity at the record's first row, no damper (the controller is the knee)".into(),
                values: [&start[..], &[("beta2", 0.0, Some("N.m.s/rad")), GRF_AT_COP]].concat(),
            },
            ComponentSet {
                file: controller,
                description: "The controller: Winter's record starts in early swing".into(),
                values: vec![("initial_phase", 3.0, None)],
            },
        ],
        Variant::Passive => [
            ComponentSet {
                file: leg,
                description: format!(
                    "The passive knee: the shank's angle and velocity at the record's first row, the knee damper beta2 (omega2 - omega1) = {passive_beta2} N.m.s/rad that `knee swing` finds closest to Winter's swing"
                ),
                values: [
                    &start[..],
                    &[
                        ("beta2", passive_beta2, Some("N.m.s/rad")),
                        ("friction_model", f64::from(relative), None),
                        GRF_AT_COP,
                    ],
                ]
                .concat(),
            },
            ComponentSet {
                file: controller,
                description: "No actuator: the controller's torque limited to 0".into(),
                values: vec![("initial_phase", 3.0, None), ("torque_limit", 0.0, Some("N.m"))],
            },
        ],
    }
}

/// The plant's binding that applies the ground's force at its centre of
/// pressure (the playback's cop_dx, cop_dy): the code of `grf_point`.
pub const GRF_AT_COP: (&str, f64, Option<&str>) = ("grf_point", 2.0, None);

/// One component's .ssv file (the writer of both system models).
pub fn ssv(set: &ComponentSet) -> String {
    let values: Vec<(&str, Value, Option<&str>)> = set
        .values
        .iter()
        .map(|&(name, value, unit)| match unit {
            Some(_) => (name, Value::Real(value), unit),
            None => (name, Value::Integer(value as i32), None),
        })
        .collect();
    parameter_set(set.file.trim_end_matches(".ssv"), &set.description, &values)
}

/// The loop's SSD of a variant, as shipped: Winter's record, its length.
pub fn ssd(variant: Variant) -> String {
    system(variant, LOOP_STOP, None)
}

/// The loop's SSD of a variant over [0, `stop`] s, with a parameter set
/// bound to the playback where `playback_set` names one.
pub fn system(variant: Variant, stop: f64, playback_set: Option<&str>) -> String {
    let [leg_set, controller_set] = variant.set_files();
    let mut w: W = Writer::new_with_indent(Vec::new(), b' ', 2);
    open_system(
        &mut w,
        match variant {
            Variant::Controlled => "TransfemoralLegLoop",
            Variant::Passive => "TransfemoralLegLoop (passive knee)",
        },
        &[("xmlns:oms", OMS)],
        "Loop",
        match variant {
            Variant::Controlled => {
                "A recorded trial moves the thigh of the leg as a plant; the knee controller closes its loop around the plant's knee"
            }
            Variant::Passive => {
                "A recorded trial moves the thigh of the leg as a plant; its knee is passive (the swing study's damper, no actuator torque)"
            }
        },
    );
    open(&mut w, "ssd:Elements", &[]);
    let mut playback: Vec<(&str, &str, &str)> =
        THIGH.iter().map(|(n, u)| (*n, "output", *u)).collect();
    playback.dedup();
    component(
        &mut w,
        "playback",
        "GaitPlayback.fmu",
        &playback,
        playback_set,
    );
    let mut leg: Vec<(&str, &str, &str)> = THIGH.iter().map(|(n, u)| (*n, "input", *u)).collect();
    leg.extend([
        ("knee_torque", "input", "N.m"),
        ("theta2", "output", "rad"),
        ("omega2", "output", "rad/s"),
        ("knee_angle", "output", "rad"),
        ("knee_velocity", "output", "rad/s"),
        ("knee_power", "output", "W"),
    ]);
    component(&mut w, "leg", "TransfemoralLeg.fmu", &leg, Some(leg_set));
    let controller = [
        ("thigh_angle", "input", "rad"),
        ("thigh_velocity", "input", "rad/s"),
        ("knee_angle", "input", "rad"),
        ("knee_velocity", "input", "rad/s"),
        ("load", "input", "N"),
        ("knee_torque", "output", "N.m"),
    ];
    component(
        &mut w,
        "controller",
        "KneeController.fmu",
        &controller,
        Some(controller_set),
    );
    close(&mut w, "ssd:Elements");

    open(&mut w, "ssd:Connections", &[]);
    let thigh = THIGH.iter().map(|(n, _)| (("playback", *n), ("leg", *n)));
    for ((a, ac), (b, bc)) in thigh.chain(LOOP) {
        empty(
            &mut w,
            "ssd:Connection",
            &[
                ("startElement", s(a)),
                ("startConnector", s(ac)),
                ("endElement", s(b)),
                ("endConnector", s(bc)),
            ],
        );
    }
    close(&mut w, "ssd:Connections");
    oms_fixed_step_master(&mut w, LOOP_STEP);
    close(&mut w, "ssd:System");
    let units = ["rad", "rad/s", "rad/s2", "m/s2", "N", "m", "N.m", "W"];
    write_units(&mut w, "ssd:Units", &units);
    empty(
        &mut w,
        "ssd:DefaultExperiment",
        &[("startTime", s("0")), ("stopTime", fmt_real(stop))],
    );
    close(&mut w, "ssd:SystemStructureDescription");
    finish(w)
}
