//! KneeController's variable table: the single source of its value
//! references and modelDescription.xml.

use fmi_layer::variables::{
    Causality, ChoiceType, Kind, RealAttributes, Storage, Variability, Variable, VariableTable,
};

/// The phase-based law's defaults: the start of its parameters.
const PHASE: knee_model::gait_phase::PhaseGains = knee_model::gait_phase::PhaseGains::DEFAULT;

/// The model identifier of the FMU.
pub const MODEL_IDENTIFIER: &str = "KneeController";

/// The table as the FMI layer reads it.
pub const TABLE: VariableTable = VariableTable {
    variables: &VARIABLES,
    choices: &CHOICES,
};

/// Input indices.
pub mod input {
    pub const KNEE_ANGLE: usize = 0;
    pub const KNEE_VELOCITY: usize = 1;
    pub(crate) const LOAD: usize = 2;
    pub const THIGH_ANGLE: usize = 3;
    pub const THIGH_VELOCITY: usize = 4;
    pub const COUNT: usize = 5;
}

/// Value references of the outputs.
pub mod vr {
    pub const KNEE_TORQUE: u32 = 3;
    pub const PHASE: u32 = 4;
    pub const TIME_IN_PHASE: u32 = 5;
    pub const INITIAL_PHASE: u32 = 24;
    pub const MODE: u32 = 27;
    pub const GAIT_PHASE: u32 = 31;
}

/// Real parameter indices: stiffness, damping and equilibrium per phase
/// (phase p at 3 (p − 1)), then the transitions' thresholds.
pub mod parameter {
    pub(crate) const PER_PHASE: usize = 3;
    pub(crate) const MIN_PHASE_TIME: usize = 12;
    pub(crate) const SWING_LOAD: usize = 13;
    pub(crate) const STANCE_LOAD: usize = 14;
    pub(crate) const SWING_FLEXION: usize = 15;
    pub(crate) const HEEL_STRIKE_FLEXION: usize = 16;
    pub(crate) const TORQUE_LIMIT: usize = 17;
    pub(crate) const PHASE_STIFFNESS: usize = 18;
    pub(crate) const PHASE_DAMPING: usize = 19;
    pub(crate) const SAMPLE_PERIOD: usize = 20;
    pub(crate) const BODY_MASS: usize = 21;
    pub(crate) const STANCE_LOAD_FRACTION: usize = 22;
    pub(crate) const SWING_LOAD_FRACTION: usize = 23;
    pub(crate) const REFERENCE_SCALE: usize = 24;
    pub(crate) const REFERENCE_SHIFT: usize = 25;
    pub const COUNT: usize = 26;
}

/// The codes of `mode`.
pub mod mode {
    pub const PHASE_BASED: i32 = 1;
    pub const FINITE_STATE: i32 = 2;
}

/// The code lists: the phase output's, the mode's.
pub static CHOICES: [ChoiceType; 2] = [PHASES, MODES];

const MODES: ChoiceType = ChoiceType {
    name: "Mode",
    description: "How the controller follows the gait",
    items: &[
        (
            "phase_based",
            "a continuous gait phase measured from the thigh (thigh_angle, thigh_velocity), Winter's normal knee over that phase tracked by an impedance (phase_stiffness, phase_damping), sampled every sample_period",
        ),
        (
            "finite_state",
            "the hand-calibrated baseline: four phases switched on the knee's and the load's cues, each an impedance about its own equilibrium",
        ),
    ],
};

const PHASES: ChoiceType = ChoiceType {
    name: "Phase",
    description: "The phase of the gait cycle the controller is in",
    items: &[
        (
            "early_stance",
            "from heel strike until the stance flexion peaks (the knee extends again)",
        ),
        (
            "late_stance",
            "until toe-off (the load falls below swing_load, or the knee flexes past swing_flexion)",
        ),
        (
            "early_swing",
            "until the swing flexion peaks (the knee extends again)",
        ),
        (
            "late_swing",
            "until heel strike (the load rises above stance_load, or the knee, extended to heel_strike_flexion, flexes again)",
        ),
    ],
};

const fn real(
    name: &'static str,
    description: &'static str,
    causality: Causality,
    unit: &'static str,
    range: (Option<f64>, Option<f64>),
    start: Option<f64>,
    storage: Storage,
) -> Variable {
    Variable {
        name,
        description,
        causality,
        variability: match causality {
            Causality::Parameter => Variability::Fixed,
            _ => Variability::Continuous,
        },
        kind: Kind::Real(RealAttributes {
            unit,
            display_unit: match unit.as_bytes() {
                b"rad" => Some("deg"),
                b"rad/s" => Some("deg/s"),
                _ => None,
            },
            min: range.0,
            max: range.1,
            start,
            derivative_of: None,
        }),
        storage,
    }
}

const fn input(
    name: &'static str,
    description: &'static str,
    unit: &'static str,
    i: usize,
) -> Variable {
    real(
        name,
        description,
        Causality::Input,
        unit,
        (None, None),
        Some(0.0),
        Storage::Input(i),
    )
}

const fn parameter(
    name: &'static str,
    description: &'static str,
    unit: &'static str,
    (min, max, start): (f64, f64, f64),
    i: usize,
) -> Variable {
    real(
        name,
        description,
        Causality::Parameter,
        unit,
        (Some(min), Some(max)),
        Some(start),
        Storage::Parameter(i),
    )
}

/// Number of variables.
pub const VARIABLE_COUNT: usize = 37;

/// Stiffness, damping and equilibrium of a phase's impedance.
const fn impedance(
    [k, b, e]: [&'static str; 3],
    (stiffness, damping, equilibrium): (f64, f64, f64),
    first: usize,
) -> [Variable; 3] {
    [
        parameter(
            k,
            "Stiffness of the phase's impedance: knee_torque = stiffness * (knee_angle - equilibrium) + damping * knee_velocity",
            "N.m/rad",
            (0.0, 2000.0, stiffness),
            first,
        ),
        parameter(
            b,
            "Damping of the phase's impedance",
            "N.m.s/rad",
            (0.0, 100.0, damping),
            first + 1,
        ),
        parameter(
            e,
            "Equilibrium knee flexion of the phase's impedance",
            "rad",
            (-0.2, 2.5, equilibrium),
            first + 2,
        ),
    ]
}

const ES: [Variable; 3] = impedance(
    [
        "stiffness_early_stance",
        "damping_early_stance",
        "equilibrium_early_stance",
    ],
    (120.0, 3.0, 0.25),
    0,
);
const LS: [Variable; 3] = impedance(
    [
        "stiffness_late_stance",
        "damping_late_stance",
        "equilibrium_late_stance",
    ],
    (55.0, 2.0, 0.15),
    3,
);
const ESW: [Variable; 3] = impedance(
    [
        "stiffness_early_swing",
        "damping_early_swing",
        "equilibrium_early_swing",
    ],
    (2.0, 0.3, 1.0),
    6,
);
const LSW: [Variable; 3] = impedance(
    [
        "stiffness_late_swing",
        "damping_late_swing",
        "equilibrium_late_swing",
    ],
    (6.0, 0.4, 0.05),
    9,
);

/// Every variable; the value reference is the index.
pub static VARIABLES: [Variable; VARIABLE_COUNT] = [
    input(
        "knee_angle",
        "Knee flexion, 0 at full extension, positive in flexion (the plant's knee_angle)",
        "rad",
        input::KNEE_ANGLE,
    ),
    input(
        "knee_velocity",
        "Knee flexion rate (the plant's knee_velocity)",
        "rad/s",
        input::KNEE_VELOCITY,
    ),
    input(
        "load",
        "Vertical load on the foot, positive upward (the force plate's or the pylon's F2)",
        "N",
        input::LOAD,
    ),
    real(
        "knee_torque",
        "The torque command on the shank, positive in extension (the plant's knee_torque): the phase's impedance, limited to +-torque_limit",
        Causality::Output,
        "N.m",
        (None, None),
        None,
        Storage::Output(0),
    ),
    Variable {
        name: "phase",
        description: "The controller's phase",
        causality: Causality::Output,
        variability: Variability::Discrete,
        kind: Kind::Choice {
            type_index: 0,
            start: 1,
        },
        storage: Storage::Output(1),
    },
    real(
        "time_in_phase",
        "Time since the phase began",
        Causality::Output,
        "s",
        (None, None),
        None,
        Storage::Output(2),
    ),
    ES[0],
    ES[1],
    ES[2],
    LS[0],
    LS[1],
    LS[2],
    ESW[0],
    ESW[1],
    ESW[2],
    LSW[0],
    LSW[1],
    LSW[2],
    parameter(
        "min_phase_time",
        "The shortest time in a phase before a transition (a debounce)",
        "s",
        (0.0, 1.0, 0.05),
        parameter::MIN_PHASE_TIME,
    ),
    parameter(
        "swing_load",
        "Toe-off: late stance ends when the load falls below this (0, the default: no load cue, for a loop without a force signal; with one, about 5 % of body weight)",
        "N",
        (0.0, 5000.0, 0.0),
        parameter::SWING_LOAD,
    ),
    parameter(
        "stance_load",
        "Heel strike: late swing ends when the load rises above this (with a force signal, about 10 % of body weight)",
        "N",
        (0.0, 5000.0, 0.0),
        parameter::STANCE_LOAD,
    ),
    parameter(
        "swing_flexion",
        "Toe-off without a load signal: late stance ends when the knee flexes past this",
        "rad",
        (0.0, 2.5, 0.3),
        parameter::SWING_FLEXION,
    ),
    parameter(
        "heel_strike_flexion",
        "Heel strike without a load signal: late swing ends when the knee, extended to below this, flexes again",
        "rad",
        (0.0, 1.0, 0.15),
        parameter::HEEL_STRIKE_FLEXION,
    ),
    parameter(
        "torque_limit",
        "The actuator's torque limit",
        "N.m",
        (0.0, 1000.0, 150.0),
        parameter::TORQUE_LIMIT,
    ),
    Variable {
        name: "initial_phase",
        description: "The phase the run starts in (a record that starts in swing starts in early or late swing)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Choice {
            type_index: 0,
            start: 1,
        },
        storage: Storage::Choice(0),
    },
    input(
        "thigh_angle",
        "Thigh angle from the vertical, positive in flexion (the plant's theta1; an IMU on the socket), for the phase-based mode",
        "rad",
        input::THIGH_ANGLE,
    ),
    input(
        "thigh_velocity",
        "Thigh angular velocity (the plant's omega1; the IMU's gyroscope), for the phase-based mode",
        "rad/s",
        input::THIGH_VELOCITY,
    ),
    Variable {
        name: "mode",
        description: "How the controller follows the gait",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Choice {
            type_index: 1,
            start: mode::PHASE_BASED,
        },
        storage: Storage::Choice(1),
    },
    parameter(
        "phase_stiffness",
        "Phase-based mode: stiffness of the impedance about the normal knee at the gait phase, knee_torque = phase_stiffness * (knee_angle - reference) + phase_damping * (knee_velocity - reference rate)",
        "N.m/rad",
        (0.0, 5000.0, PHASE.stiffness),
        parameter::PHASE_STIFFNESS,
    ),
    parameter(
        "phase_damping",
        "Phase-based mode: damping of the impedance about the normal knee",
        "N.m.s/rad",
        (0.0, 100.0, PHASE.damping),
        parameter::PHASE_DAMPING,
    ),
    parameter(
        "sample_period",
        "Phase-based mode: the controller's sampling period; the torque is held between samples (a step longer than this samples once, at its start)",
        "s",
        (1e-5, 0.1, 0.001),
        parameter::SAMPLE_PERIOD,
    ),
    real(
        "gait_phase",
        "Phase-based mode: the gait phase measured from the thigh, 0 to 2*pi over a stride from heel strike (2*pi times the fraction of the stride)",
        Causality::Output,
        "rad",
        (None, None),
        None,
        Storage::Output(3),
    ),
    parameter(
        "body_mass",
        "Phase-based mode: the wearer's body mass, which the load thresholds are fractions of the weight of",
        "kg",
        (1.0, 500.0, 75.0),
        parameter::BODY_MASS,
    ),
    parameter(
        "stance_load_fraction",
        "Phase-based mode: heel strike where the load rises above this fraction of body weight (the stride restarts there)",
        "1",
        (0.0, 2.0, 0.1),
        parameter::STANCE_LOAD_FRACTION,
    ),
    parameter(
        "swing_load_fraction",
        "Phase-based mode: the foot unloaded where the load falls below this fraction of body weight",
        "1",
        (0.0, 2.0, 0.05),
        parameter::SWING_LOAD_FRACTION,
    ),
    parameter(
        "reference_scale",
        "Phase-based mode: the reference knee is Winter's normal knee times this (1: as it is; a patient's fit from knee analyze --loop --tune)",
        "1",
        (0.5, 1.5, PHASE.reference_scale),
        parameter::REFERENCE_SCALE,
    ),
    parameter(
        "reference_shift",
        "Phase-based mode: the reference knee is read this fraction of a stride later (0: as it is; a patient's fit)",
        "1",
        (-0.2, 0.2, PHASE.reference_shift),
        parameter::REFERENCE_SHIFT,
    ),
];

/// The parameter defaults.
pub(crate) fn default_parameters() -> [f64; parameter::COUNT] {
    TABLE.real_starts(|s| match s {
        Storage::Parameter(i) => Some(i),
        _ => None,
    })
}

/// A GUID derived from the variable table and the crate version.
pub fn guid() -> &'static str {
    static GUID: std::sync::OnceLock<[u8; 38]> = std::sync::OnceLock::new();
    let bytes = GUID
        .get_or_init(|| TABLE.guid(MODEL_IDENTIFIER, 0x2a6f_0d93_c18e_4b57_8e34_9b1c_77d0_5a62));
    std::str::from_utf8(bytes).expect("ASCII")
}
