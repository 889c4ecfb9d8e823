//! GaitPlayback's variable table, the single source of its value
//! references, its modelDescription.xml and its get/set dispatch. The
//! played signals are the knee's inputs except β2 (a property of the
//! prosthesis, not of the recording), with the knee table's names, units and
//! meanings, so that each output connects to the knee input of its name.

use crate::variables as knee;

/// One played signal: a knee input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    pub name: &'static str,
    /// Index into the knee's inputs ([`crate::Inputs::NAMES`]).
    pub knee_input: usize,
}

const fn signal(knee_input: usize) -> Signal {
    Signal {
        name: crate::Inputs::NAMES[knee_input],
        knee_input,
    }
}

use crate::model::input_index::*;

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
pub const INTERPOLATION_VR: u32 = SIGNALS.len() as u32;

/// The interpolation codes and their meanings.
pub const INTERPOLATION_CODES: [(&str, &str); 3] = [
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

/// The start code of `interpolation`: linear.
pub const INTERPOLATION_START: i32 = 2;

/// The model identifier.
pub const MODEL_IDENTIFIER: &str = "GaitPlayback";

/// The record file in the FMU's resources folder.
pub const RECORD_FILE: &str = "trial.csv";

impl Signal {
    /// The knee input of the same name: its unit and meaning.
    pub fn knee_variable(&self) -> &'static knee::Variable {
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

/// The description of the `interpolation` parameter with its codes.
pub fn interpolation_description() -> String {
    let codes: Vec<String> = INTERPOLATION_CODES
        .iter()
        .enumerate()
        .map(|(i, (name, meaning))| format!("{} = {name}: {meaning}", i + 1))
        .collect();
    format!(
        "How the outputs are made between the record's samples. Codes: {}",
        codes.join("; ")
    )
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
        let namespace = uuid::Uuid::from_u128(0x1b7e_52c0_83a4_4f61_9d2e_6c0a_f4b8_3e57);
        let id = format!("{{{}}}", uuid::Uuid::new_v5(&namespace, text.as_bytes()));
        id.as_bytes()
            .try_into()
            .expect("a braced UUID has 38 characters")
    });
    std::str::from_utf8(bytes).expect("ASCII")
}
