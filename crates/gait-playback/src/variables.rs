//! GaitPlayback's variable table, the single source of its value
//! references, its modelDescription.xml and its get/set dispatch. The
//! played signals are the knee's inputs except β2 (a property of the
//! prosthesis, not of the recording), with the knee table's names, units and
//! meanings, so that each output connects to the knee input of its name.

use knee_fmu::variables as knee;

use fmi_layer::variables::{
    Causality, ChoiceType, Kind, RealAttributes, Storage, Variability, Variable, VariableTable,
};
use knee_model::input_index::*;

/// One played signal: a knee input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    pub name: &'static str,
    /// Index into the knee's inputs ([`knee_model::Inputs::NAMES`]).
    pub knee_input: usize,
}

const fn signal(knee_input: usize) -> Signal {
    Signal {
        name: knee_model::Inputs::NAMES[knee_input],
        knee_input,
    }
}

/// The outputs, value references 0 to 11.
pub const SIGNALS: [Signal; 12] = [
    signal(THETA1),
    signal(THETA2),
    signal(OMEGA1),
    signal(OMEGA2),
    signal(ALPHA1),
    signal(ALPHA2),
    signal(HIP_AX),
    signal(HIP_AY),
    signal(F1),
    signal(F2),
    signal(COP_DX),
    signal(COP_DY),
];

/// The value reference of the `interpolation` parameter (an Integer).
pub(crate) const INTERPOLATION_VR: u32 = SIGNALS.len() as u32;

/// The interpolation codes and their meanings.
pub(crate) const INTERPOLATION_CODES: [(&str, &str); 3] = [
    (
        "hold",
        "the last sample's value until the next sample (zero-order hold)",
    ),
    (
        "linear",
        "the straight line between the two samples around the time",
    ),
    ("cubic", "a natural cubic spline through every sample"),
];

/// The value reference of the `record` parameter (a String), appended
/// after `interpolation` so that no earlier value reference moves.
pub(crate) const RECORD_VR: u32 = INTERPOLATION_VR + 1;

/// What the `record` parameter says of itself in the model description.
const RECORD_DESCRIPTION: &str = "The record played: a CSV with a time column and any of the played signals' columns (as knee inputs and knee analyze write it), by its path (absolute, or relative to the FMU's resources folder) or a file URI; read when set, played at its own times. The start, trial.csv, is the record embedded in the FMU";

/// The start code of `interpolation`: linear.
pub(crate) const INTERPOLATION_START: i32 = 2;

/// The code list of `interpolation`.
pub static CHOICES: [ChoiceType; 1] = [ChoiceType {
    name: "Interpolation",
    description: "How the outputs are made between the record's samples",
    items: &INTERPOLATION_CODES,
}];

/// A played signal as an output: the knee input's name, unit and display
/// unit (taken from the knee's table at compile time); its description is
/// the knee input's, prefixed, written out because a constant cannot be
/// formatted (a test holds the two together).
const fn played(knee_input: usize, description: &'static str) -> Variable {
    let knee = &knee::ROWS[knee_input_row(knee_input)];
    let Kind::Real(r) = knee.kind else {
        panic!("a knee input is real")
    };
    Variable {
        name: knee.name,
        description,
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real(RealAttributes {
            unit: r.unit,
            display_unit: r.display_unit,
            min: None,
            max: None,
            start: None,
            derivative_of: None,
        }),
        storage: Storage::Output(knee_input_index(knee_input)),
    }
}

/// The knee table's row of knee input `i`.
const fn knee_input_row(i: usize) -> usize {
    let mut row = 0;
    while row < knee::ROWS.len() {
        if let Storage::Input(k) = knee::ROWS[row].storage
            && k == i
        {
            return row;
        }
        row += 1;
    }
    panic!("every knee input has a row")
}

/// The output index (the signal) that plays knee input `i`.
const fn knee_input_index(i: usize) -> usize {
    let mut s = 0;
    while s < SIGNALS.len() {
        if SIGNALS[s].knee_input == i {
            return s;
        }
        s += 1;
    }
    panic!("a played knee input")
}

/// GaitPlayback's variables; the value reference is the index.
pub static VARIABLES: [Variable; 14] = [
    played(
        THETA1,
        "Played from the record: Absolute thigh angle from the downward vertical, positive with the knee ahead of the hip",
    ),
    played(
        THETA2,
        "Played from the record: Absolute shank angle from the downward vertical, positive with the ankle ahead of the knee",
    ),
    played(
        OMEGA1,
        "Played from the record: Thigh angular velocity d(theta1)/dt",
    ),
    played(
        OMEGA2,
        "Played from the record: Shank angular velocity d(theta2)/dt",
    ),
    played(
        ALPHA1,
        "Played from the record: Thigh angular acceleration d2(theta1)/dt2",
    ),
    played(
        ALPHA2,
        "Played from the record: Shank angular acceleration d2(theta2)/dt2",
    ),
    played(
        HIP_AX,
        "Played from the record: Horizontal (forward) acceleration of the hip joint",
    ),
    played(
        HIP_AY,
        "Played from the record: Vertical (upward) acceleration of the hip joint",
    ),
    played(
        F1,
        "Played from the record: Horizontal ground reaction force on the foot, positive forward",
    ),
    played(
        F2,
        "Played from the record: Vertical ground reaction force on the foot, positive upward",
    ),
    played(
        COP_DX,
        "Played from the record: Horizontal distance from the knee joint centre to where the ground reaction force acts (+ forward), used when grf_point = inputs",
    ),
    played(
        COP_DY,
        "Played from the record: Vertical distance from the knee joint centre to where the ground reaction force acts (+ up; negative below the knee), used when grf_point = inputs",
    ),
    Variable {
        name: "interpolation",
        description: "How the outputs are made between the record's samples",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Choice {
            type_index: 0,
            start: INTERPOLATION_START,
        },
        storage: Storage::Choice(0),
    },
    Variable {
        name: "record",
        description: RECORD_DESCRIPTION,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::String { start: RECORD_FILE },
        storage: Storage::String(0),
    },
];

/// The table as the FMI layer reads it.
pub const TABLE: VariableTable = VariableTable {
    variables: &VARIABLES,
    choices: &CHOICES,
};

/// The model identifier.
pub const MODEL_IDENTIFIER: &str = "GaitPlayback";

/// The record file in the FMU's resources folder: the start of `record`.
pub const RECORD_FILE: &str = "trial.csv";

impl Signal {
    /// The knee input of the same name: its unit and meaning.
    pub(crate) fn knee_variable(&self) -> &'static knee::Variable {
        knee::by_value_reference(knee::input_value_reference(self.knee_input))
            .expect("a knee input")
    }

    pub fn unit(&self) -> &'static str {
        self.knee_variable().real().expect("a real input").unit
    }

    pub fn display_unit(&self) -> Option<&'static str> {
        self.knee_variable()
            .real()
            .expect("a real input")
            .display_unit
    }

    pub fn description(&self) -> String {
        format!(
            "Played from the record: {}",
            self.knee_variable().description
        )
    }
}

/// A GUID derived from the variable table and the crate version.
pub fn guid() -> &'static str {
    static GUID: std::sync::OnceLock<[u8; 38]> = std::sync::OnceLock::new();
    let bytes = GUID.get_or_init(|| {
        let mut text = format!("{MODEL_IDENTIFIER} {}\n", env!("CARGO_PKG_VERSION"));
        for (vr, s) in SIGNALS.iter().enumerate() {
            text += &format!("{vr} {} {} {}\n", s.name, s.unit(), s.description());
        }
        text += &format!(
            "{INTERPOLATION_VR} interpolation {INTERPOLATION_CODES:?} {INTERPOLATION_START}\n"
        );
        text += &format!("{RECORD_VR} record {RECORD_FILE:?} {RECORD_DESCRIPTION}\n");
        let namespace = uuid::Uuid::from_u128(0x1b7e_52c0_83a4_4f61_9d2e_6c0a_f4b8_3e57);
        let id = format!("{{{}}}", uuid::Uuid::new_v5(&namespace, text.as_bytes()));
        id.as_bytes()
            .try_into()
            .expect("a braced UUID has 38 characters")
    });
    std::str::from_utf8(bytes).expect("ASCII")
}
