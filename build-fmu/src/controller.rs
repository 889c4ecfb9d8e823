//! KneeController's part of its modelDescription.xml: the torque depends
//! directly on the knee angle and velocity (the phase's impedance); the
//! phase and the time in it change at communication points only.

use crate::model_description::{
    DEFAULT_TOLERANCE, ModelSpecifics, Unknown, fmt_real, of_causality,
};
use transfemoral_knee::controller_fmu::KneeController;
use transfemoral_knee::controller_fmu::variables::{MODEL_IDENTIFIER, TABLE, vr};
use transfemoral_knee::fmi::variables::Causality;

fn by_name(name: &str) -> u32 {
    TABLE.value_reference(TABLE.by_name(name).expect("a variable"))
}

/// KneeController's modelDescription.xml.
pub fn model_description() -> String {
    crate::model_description::model_description::<KneeController>(MODEL_IDENTIFIER, &specifics())
}

/// KneeController's FMI 3.0 modelDescription.xml: the same variables and
/// structure.
pub fn model_description3() -> String {
    crate::model_description3::model_description3::<KneeController>(MODEL_IDENTIFIER, &specifics())
}

fn specifics() -> ModelSpecifics {
    let law = vec![by_name("knee_angle"), by_name("knee_velocity")];
    let unknown = Unknown::new;
    let parameters = of_causality(&TABLE, Causality::Parameter);
    ModelSpecifics {
        description: "A controller of a powered prosthetic knee. Phase-based (the default): a gait phase measured from the thigh's angle and velocity (an IMU on the socket) and restarted at heel strike by the load, Winter's normal knee over that phase tracked by an impedance, sampled every sample_period. Finite-state (the hand-calibrated baseline): four gait phases, each an impedance (stiffness, damping, equilibrium flexion) on the knee angle and velocity, with transitions on the load, the knee's motion and the time in the phase",
        default_experiment: vec![
            ("startTime", "0".into()),
            ("stopTime", fmt_real(1.0)),
            ("stepSize", fmt_real(1e-3)),
            ("tolerance", fmt_real(DEFAULT_TOLERANCE)),
        ],
        outputs: vec![
            unknown(vr::KNEE_TORQUE, law.clone()),
            unknown(vr::PHASE, Vec::new()),
            unknown(vr::TIME_IN_PHASE, Vec::new()),
            // Sampled at steps: no direct dependency.
            unknown(vr::GAIT_PHASE, Vec::new()),
        ],
        derivatives: Vec::new(),
        initial_unknowns: vec![
            unknown(vr::KNEE_TORQUE, [law, parameters].concat()),
            unknown(vr::PHASE, Vec::new()),
            unknown(vr::TIME_IN_PHASE, Vec::new()),
            unknown(vr::GAIT_PHASE, Vec::new()),
        ],
    }
}
