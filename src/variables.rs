//! The FMU's variable table: the single source of truth for value
//! references, modelDescription.xml, the C header, the documentation and the
//! get/set dispatch. A variable's value reference is its index in
//! [`VARIABLES`].

use crate::model::{DEFAULT_BETA2, FrictionModel, GrfPoint, Inputs, Outputs, Params};

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

/// FMI 2.0 variability (the ones this FMU uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before the end of initialization, constant afterwards.
    Fixed,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
        }
    }
}

/// Where a variable's value lives in an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// Index into the model inputs ([`Inputs::NAMES`] order).
    Input(usize),
    /// Index into the model outputs ([`Outputs::NAMES`] order).
    Output(usize),
    /// Index into the real parameters ([`PARAMETER_NAMES`] order).
    Parameter(usize),
    /// Index into the choice parameters ([`CHOICES`] order).
    Choice(usize),
}

/// A real variable's attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealAttributes {
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Start value (inputs and parameters; outputs are calculated).
    pub start: Option<f64>,
}

impl RealAttributes {
    /// The accepted range as messages write it: `[min, max]`, `-inf` and
    /// `inf` where the table has no bound.
    pub fn range(&self) -> String {
        format!(
            "[{}, {}]",
            self.min.map_or("-inf".into(), |m| format!("{m:?}")),
            self.max.map_or("inf".into(), |m| format!("{m:?}"))
        )
    }
}

/// The codes of a choice parameter: 1, 2, … in the order of `items`. A
/// choice parameter is an FMI Integer with min 1 and max the number of
/// codes, each code's meaning in its description (not an FMI Enumeration:
/// system-simulation tools such as libcosim and Ecos cannot set those).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChoiceType {
    pub name: &'static str,
    pub description: &'static str,
    /// (name, description) per item.
    pub items: &'static [(&'static str, &'static str)],
}

/// The type of a variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Real(RealAttributes),
    /// A choice parameter (an FMI Integer) with its codes (index into
    /// [`CHOICES`]) and start code.
    Choice {
        type_index: usize,
        start: i32,
    },
}

/// One scalar variable of the FMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind,
    pub storage: Storage,
}

impl Variable {
    /// The value reference (the index in [`VARIABLES`]).
    pub fn value_reference(&self) -> u32 {
        VARIABLES
            .iter()
            .position(|v| v.name == self.name)
            .expect("a variable of the table") as u32
    }

    /// The description as the model description states it: for a choice
    /// parameter with the meaning of each code.
    pub fn full_description(&self) -> String {
        match self.kind {
            Kind::Real(_) => self.description.to_owned(),
            Kind::Choice { type_index, .. } => {
                let codes: Vec<String> = CHOICES[type_index]
                    .items
                    .iter()
                    .enumerate()
                    .map(|(i, (name, meaning))| format!("{} = {name}: {meaning}", i + 1))
                    .collect();
                format!("{}. Codes: {}", self.description, codes.join("; "))
            }
        }
    }

    /// The real attributes, if a real variable.
    pub fn real(&self) -> Option<&RealAttributes> {
        match &self.kind {
            Kind::Real(r) => Some(r),
            Kind::Choice { .. } => None,
        }
    }
}

/// Real parameter names in storage order (the paper's symbols).
pub const PARAMETER_NAMES: [&str; crate::model::parameter_index::COUNT] =
    ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"];

/// Number of choice parameters (and of their code lists).
pub const CHOICE_COUNT: usize = 3;

/// The code lists of the choice parameters.
pub static CHOICES: [ChoiceType; CHOICE_COUNT] = [
    ChoiceType {
        name: "FrictionModel",
        description: "How the knee friction coefficient beta2 enters the dissipation function",
        items: &[
            (
                "paper",
                "beta2*omega2: friction on the absolute shank velocity (the paper's form)",
            ),
            (
                "relative",
                "beta2*(omega2-omega1): a damper between thigh and shank on the knee velocity",
            ),
        ],
    },
    ChoiceType {
        name: "DerivativeSource",
        description: "Where the angular velocities and accelerations come from",
        items: &[
            ("inputs", "the omega1, omega2, alpha1, alpha2 inputs"),
            (
                "input_derivatives",
                "Co-Simulation: first and second time derivatives of theta1, theta2 set with fmi2SetRealInputDerivatives",
            ),
            (
                "differentiate",
                "Co-Simulation: backward differences of theta1, theta2 over the last three communication points",
            ),
        ],
    },
    ChoiceType {
        name: "GrfPoint",
        description: "Where the ground reaction force (F1, F2) acts on the shank and foot",
        items: &[
            (
                "foot_point",
                "the paper's foot point, L2 from the knee along the shank axis",
            ),
            (
                "inputs",
                "the point given by cop_dx, cop_dy (from the knee joint centre, lab axes), e.g. the measured centre of pressure",
            ),
        ],
    },
];

/// Codes of the `derivative_source` choice parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DerivativeSource {
    Inputs = 1,
    InputDerivatives = 2,
    Differentiate = 3,
}

impl DerivativeSource {
    pub fn from_item(value: i32) -> Option<Self> {
        match value {
            1 => Some(Self::Inputs),
            2 => Some(Self::InputDerivatives),
            3 => Some(Self::Differentiate),
            _ => None,
        }
    }
}

/// The friction model of a `friction_model` code.
pub fn friction_model_from_item(value: i32) -> Option<FrictionModel> {
    match value {
        1 => Some(FrictionModel::PaperAbsolute),
        2 => Some(FrictionModel::RelativeKnee),
        _ => None,
    }
}

/// The `friction_model` code of a friction model.
pub fn friction_model_item(model: FrictionModel) -> i32 {
    match model {
        FrictionModel::PaperAbsolute => 1,
        FrictionModel::RelativeKnee => 2,
    }
}

/// Index of the `friction_model`, `derivative_source` and `grf_point`
/// parameters in [`Storage::Choice`].
pub const FRICTION_MODEL: usize = 0;
pub const DERIVATIVE_SOURCE: usize = 1;
pub const GRF_POINT: usize = 2;

/// The point of a `grf_point` code.
pub fn grf_point_from_item(value: i32) -> Option<GrfPoint> {
    match value {
        1 => Some(GrfPoint::FootPoint),
        2 => Some(GrfPoint::Given),
        _ => None,
    }
}

/// The `grf_point` code of a point.
pub fn grf_point_item(point: GrfPoint) -> i32 {
    match point {
        GrfPoint::FootPoint => 1,
        GrfPoint::Given => 2,
    }
}

const fn input(
    index: usize,
    description: &'static str,
    unit: &'static str,
    display_unit: Option<&'static str>,
    min: Option<f64>,
    start: f64,
) -> Variable {
    Variable {
        name: Inputs::NAMES[index],
        description,
        causality: Causality::Input,
        variability: Variability::Continuous,
        kind: Kind::Real(RealAttributes {
            unit,
            display_unit,
            min,
            max: None,
            start: Some(start),
        }),
        storage: Storage::Input(index),
    }
}

const fn parameter(
    index: usize,
    description: &'static str,
    unit: &'static str,
    min: f64,
    max: f64,
    start: f64,
) -> Variable {
    Variable {
        name: PARAMETER_NAMES[index],
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Real(RealAttributes {
            unit,
            display_unit: None,
            min: Some(min),
            max: Some(max),
            start: Some(start),
        }),
        storage: Storage::Parameter(index),
    }
}

const fn output(
    index: usize,
    description: &'static str,
    unit: &'static str,
    display_unit: Option<&'static str>,
) -> Variable {
    Variable {
        name: Outputs::NAMES[index],
        description,
        causality: Causality::Output,
        variability: Variability::Continuous,
        kind: Kind::Real(RealAttributes {
            unit,
            display_unit,
            min: None,
            max: None,
            start: None,
        }),
        storage: Storage::Output(index),
    }
}

const fn choice(name: &'static str, description: &'static str, index: usize) -> Variable {
    Variable {
        name,
        description,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        kind: Kind::Choice {
            type_index: index,
            start: 1,
        },
        storage: Storage::Choice(index),
    }
}

const P: Params = Params::DEFAULT;

/// Number of variables: value references 0 to `VARIABLE_COUNT - 1`.
pub const VARIABLE_COUNT: usize = 37;

/// Every variable of the FMU; the value reference is the index.
pub static VARIABLES: [Variable; VARIABLE_COUNT] = TABLE;

const TABLE: [Variable; VARIABLE_COUNT] = [
    input(
        0,
        "Absolute thigh angle from the downward vertical, positive with the knee ahead of the hip",
        "rad",
        Some("deg"),
        None,
        0.0,
    ),
    input(
        1,
        "Absolute shank angle from the downward vertical, positive with the ankle ahead of the knee",
        "rad",
        Some("deg"),
        None,
        0.0,
    ),
    input(
        2,
        "Thigh angular velocity d(theta1)/dt",
        "rad/s",
        Some("deg/s"),
        None,
        0.0,
    ),
    input(
        3,
        "Shank angular velocity d(theta2)/dt",
        "rad/s",
        Some("deg/s"),
        None,
        0.0,
    ),
    input(
        4,
        "Thigh angular acceleration d2(theta1)/dt2",
        "rad/s2",
        Some("deg/s2"),
        None,
        0.0,
    ),
    input(
        5,
        "Shank angular acceleration d2(theta2)/dt2",
        "rad/s2",
        Some("deg/s2"),
        None,
        0.0,
    ),
    input(
        6,
        "Horizontal (forward) acceleration of the hip joint",
        "m/s2",
        None,
        None,
        0.0,
    ),
    input(
        7,
        "Vertical (upward) acceleration of the hip joint",
        "m/s2",
        None,
        None,
        0.0,
    ),
    input(
        8,
        "Knee friction coefficient beta2 (an input, so that a controller can vary the damping)",
        "N.m.s/rad",
        None,
        Some(0.0),
        DEFAULT_BETA2,
    ),
    input(
        9,
        "Horizontal ground reaction force on the foot, positive forward",
        "N",
        None,
        None,
        0.0,
    ),
    input(
        10,
        "Vertical ground reaction force on the foot, positive upward",
        "N",
        None,
        None,
        0.0,
    ),
    parameter(0, "Thigh mass", "kg", 0.01, 100.0, P.m1),
    parameter(
        1,
        "Distance from the hip to the thigh centre of mass",
        "m",
        0.0,
        2.0,
        P.r1,
    ),
    parameter(
        2,
        "Thigh moment of inertia about its centre of mass",
        "kg.m2",
        1e-6,
        10.0,
        P.i1,
    ),
    parameter(3, "Thigh length, hip to knee", "m", 0.01, 2.0, P.l1),
    parameter(
        4,
        "Shank and foot (prosthesis) mass",
        "kg",
        0.01,
        100.0,
        P.m2,
    ),
    parameter(
        5,
        "Distance from the knee to the shank centre of mass",
        "m",
        0.0,
        2.0,
        P.r2,
    ),
    parameter(
        6,
        "Shank moment of inertia about its centre of mass",
        "kg.m2",
        1e-6,
        10.0,
        P.i2,
    ),
    parameter(
        7,
        "Shank length, knee to the paper's foot point where the ground reaction force acts (unused when grf_point = inputs)",
        "m",
        0.01,
        2.0,
        P.l2,
    ),
    parameter(8, "Gravitational acceleration", "m/s2", 0.0, 30.0, P.g),
    parameter(
        9,
        "Hip friction coefficient beta1",
        "N.m.s/rad",
        0.0,
        1000.0,
        P.beta1,
    ),
    choice(
        "friction_model",
        "How beta2 enters the dissipation: paper (absolute shank velocity) or relative (knee velocity)",
        FRICTION_MODEL,
    ),
    choice(
        "derivative_source",
        "Where omega and alpha come from: the inputs, input derivatives or differentiation (the last two in Co-Simulation only)",
        DERIVATIVE_SOURCE,
    ),
    output(
        0,
        "Generalized torque conjugate to theta1 (the paper's tau1): hip joint torque minus knee joint torque",
        "N.m",
        None,
    ),
    output(
        1,
        "Knee joint torque exerted by the thigh side on the shank",
        "N.m",
        None,
    ),
    output(
        2,
        "Hip joint torque exerted by the pelvis on the thigh (tau1 + tau2)",
        "N.m",
        None,
    ),
    output(
        3,
        "Knee flexion angle theta1 - theta2 (0 at full extension, positive in flexion)",
        "rad",
        Some("deg"),
    ),
    output(
        4,
        "Knee joint power tau2*(omega2 - omega1), positive when the knee actuator does positive work",
        "W",
        None,
    ),
    output(
        5,
        "Inertial part of tau2: (I2 + m2 r2^2) alpha2 + m2 L1 r2 cos(theta1 - theta2) alpha1",
        "N.m",
        None,
    ),
    output(
        6,
        "Centripetal part of tau2: -m2 L1 r2 sin(theta1 - theta2) omega1^2",
        "N.m",
        None,
    ),
    output(
        7,
        "Hip-acceleration part of tau2: m2 r2 (hip_ax cos theta2 + hip_ay sin theta2)",
        "N.m",
        None,
    ),
    output(8, "Gravity part of tau2: m2 g r2 sin theta2", "N.m", None),
    output(
        9,
        "Friction part of tau2: beta2 omega2 (paper) or beta2 (omega2 - omega1) (relative)",
        "N.m",
        None,
    ),
    output(
        10,
        "Ground-reaction part of tau2: -L2 (F1 cos theta2 + F2 sin theta2) at the foot point, -(cop_dx F2 - cop_dy F1) at the given point",
        "N.m",
        None,
    ),
    // Appended (issue #11): the value references above keep their numbers.
    input(
        11,
        "Horizontal distance from the knee joint centre to where the ground reaction force acts (+ forward), used when grf_point = inputs",
        "m",
        None,
        None,
        0.0,
    ),
    input(
        12,
        "Vertical distance from the knee joint centre to where the ground reaction force acts (+ up; negative below the knee), used when grf_point = inputs",
        "m",
        None,
        None,
        0.0,
    ),
    choice(
        "grf_point",
        "Where F1, F2 act: foot_point (the paper's, L2 along the shank) or inputs (the point cop_dx, cop_dy from the knee, e.g. the measured centre of pressure)",
        GRF_POINT,
    ),
];

/// What fmi2GetReal needs of a variable, packed for the step path: derived
/// at compile time from [`VARIABLES`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealAccess {
    /// Where the value lives ([`RealAccess::NOT_REAL`] for choice parameters).
    pub target: u8,
    /// Index into that storage.
    pub index: u8,
}

impl RealAccess {
    pub const NOT_REAL: u8 = 0;
    pub const INPUT: u8 = 1;
    pub const PARAMETER: u8 = 2;
    pub const OUTPUT: u8 = 3;
}

const fn real_access(table: &[Variable; VARIABLE_COUNT]) -> [RealAccess; VARIABLE_COUNT + 1] {
    let mut out = [RealAccess {
        target: RealAccess::NOT_REAL,
        index: 0,
    }; VARIABLE_COUNT + 1];
    let mut i = 0;
    while i < table.len() {
        if let Kind::Real(_) = &table[i].kind {
            let (target, index) = match table[i].storage {
                Storage::Input(k) => (RealAccess::INPUT, k),
                Storage::Parameter(k) => (RealAccess::PARAMETER, k),
                Storage::Output(k) => (RealAccess::OUTPUT, k),
                Storage::Choice(k) => (RealAccess::NOT_REAL, k),
            };
            out[i] = RealAccess {
                target,
                index: index as u8,
            };
        }
        i += 1;
    }
    out
}

/// [`RealAccess`] per value reference, and past the table one row
/// ([`RealSetters::row`]) that is not real.
pub static REAL_ACCESS: [RealAccess; VARIABLE_COUNT + 1] = real_access(&TABLE);

/// Number of reals fmi2SetReal can store: the inputs, then the real parameters.
pub const SETTABLE_REALS: usize = Inputs::COUNT + PARAMETER_NAMES.len();

/// What fmi2SetReal needs of the variables in one phase of the instance,
/// per value reference, derived at compile time from [`VARIABLES`]; columns
/// rather than records, so that a run of values is checked in vector
/// registers. One row more than there are variables: a value reference past
/// the table reads that row ([`RealSetters::row`]), which no value passes,
/// so that a call is checked without a branch per value.
#[derive(Debug, Clone, PartialEq)]
pub struct RealSetters {
    /// Accepted range: the table's bounds, or ±`f64::MAX` where it has none,
    /// so that `min <= v && v <= max` also rejects NaN and ±∞. NaN for a
    /// variable that cannot be set in this phase: no value passes.
    pub min: [f64; VARIABLE_COUNT + 1],
    pub max: [f64; VARIABLE_COUNT + 1],
    /// Slot in the inputs followed by the real parameters
    /// ([`SETTABLE_REALS`] of them); 0 where no value passes.
    pub slot: [u8; VARIABLE_COUNT + 1],
}

impl RealSetters {
    /// The row of value reference `vr`: its own, or past the table the
    /// last, which accepts nothing.
    #[inline]
    pub fn row(vr: u32) -> usize {
        (vr as usize).min(VARIABLE_COUNT)
    }

    /// Whether fmi2SetReal accepts `value` for value reference `vr`: two
    /// compares, false for NaN and for a variable not settable now.
    #[inline]
    pub fn accepts(&self, vr: u32, value: f64) -> bool {
        let row = Self::row(vr);
        (self.min[row] <= value) & (value <= self.max[row])
    }
}

/// The two phases of fmi2SetReal: parameters are settable until
/// fmi2ExitInitializationMode, inputs always.
pub const BEFORE_INITIALIZED: usize = 0;
pub const INITIALIZED: usize = 1;

const fn real_setters(
    table: &[Variable; VARIABLE_COUNT],
    parameters_settable: bool,
) -> RealSetters {
    let mut out = RealSetters {
        min: [f64::NAN; VARIABLE_COUNT + 1],
        max: [f64::NAN; VARIABLE_COUNT + 1],
        slot: [0; VARIABLE_COUNT + 1],
    };
    let mut i = 0;
    while i < table.len() {
        if let Kind::Real(r) = &table[i].kind {
            let slot = match table[i].storage {
                Storage::Input(k) => Some(k),
                Storage::Parameter(k) if parameters_settable => Some(Inputs::COUNT + k),
                _ => None,
            };
            if let Some(slot) = slot {
                out.min[i] = match r.min {
                    Some(m) => m,
                    None => f64::MIN,
                };
                out.max[i] = match r.max {
                    Some(m) => m,
                    None => f64::MAX,
                };
                out.slot[i] = slot as u8;
            }
        }
        i += 1;
    }
    out
}

/// [`RealSetters`] per phase ([`BEFORE_INITIALIZED`], [`INITIALIZED`]).
pub static REAL_SETTERS: [RealSetters; 2] =
    [real_setters(&TABLE, true), real_setters(&TABLE, false)];

/// The inputs' value references and accepted ranges in [`Inputs::NAMES`]
/// order, for the usual fmi2SetReal call that sets all inputs at once.
#[derive(Debug, Clone, PartialEq)]
pub struct InputBlock {
    pub value_references: [u32; Inputs::COUNT],
    /// As in [`RealSetters`]: ±`f64::MAX` where the table has no bound.
    pub min: [f64; Inputs::COUNT],
    pub max: [f64; Inputs::COUNT],
}

const fn input_block(table: &[Variable; VARIABLE_COUNT]) -> InputBlock {
    let setters = real_setters(table, false);
    let mut out = InputBlock {
        value_references: [u32::MAX; Inputs::COUNT],
        min: [f64::NAN; Inputs::COUNT],
        max: [f64::NAN; Inputs::COUNT],
    };
    let mut vr = 0;
    while vr < table.len() {
        if let Storage::Input(i) = table[vr].storage {
            out.value_references[i] = vr as u32;
            out.min[i] = setters.min[vr];
            out.max[i] = setters.max[vr];
        }
        vr += 1;
    }
    out
}

impl InputBlock {
    /// Whether every input value lies in its range (false for NaN and ±∞):
    /// fixed-size compares without branches, for the step path.
    #[inline(always)]
    pub fn accepts(&self, values: &[f64; Inputs::COUNT]) -> bool {
        (self.min.iter().zip(&self.max).zip(values)).fold(true, |ok, ((min, max), value)| {
            ok & (min <= value) & (value <= max)
        })
    }
}

/// [`InputBlock`] of this FMU.
pub static INPUT_BLOCK: InputBlock = input_block(&TABLE);

/// The variable with a value reference.
pub fn by_value_reference(vr: u32) -> Option<&'static Variable> {
    VARIABLES.get(vr as usize)
}

/// The variable with a name.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

/// Value reference of the model input with index `i` ([`Inputs::NAMES`] order).
pub fn input_value_reference(i: usize) -> u32 {
    VARIABLES
        .iter()
        .position(|v| v.storage == Storage::Input(i))
        .expect("every input is in the table") as u32
}

/// Value reference of the model output with index `i` ([`Outputs::NAMES`] order).
pub fn output_value_reference(i: usize) -> u32 {
    VARIABLES
        .iter()
        .position(|v| v.storage == Storage::Output(i))
        .expect("every output is in the table") as u32
}

/// The model parameters from their stored values.
pub fn params_from_values(
    values: &[f64; crate::model::parameter_index::COUNT],
    friction_model: FrictionModel,
    grf_point: GrfPoint,
) -> Params {
    let [m1, r1, i1, l1, m2, r2, i2, l2, g, beta1] = *values;
    Params {
        m1,
        r1,
        i1,
        l1,
        m2,
        r2,
        i2,
        l2,
        g,
        beta1,
        friction_model,
        grf_point,
    }
}

/// The model identifier of the FMU.
pub const MODEL_IDENTIFIER: &str = "TransfemoralKnee";

/// A GUID derived from the variable table and the crate version: any change
/// of a variable changes it.
pub fn guid() -> &'static str {
    // Computed once, kept without a heap allocation: the library may be
    // unloaded (dlclose) with its statics, and a heap block would leak.
    static GUID: std::sync::OnceLock<[u8; 38]> = std::sync::OnceLock::new();
    let bytes = GUID.get_or_init(|| {
        let text = guid_of(&VARIABLES, &CHOICES, env!("CARGO_PKG_VERSION"));
        text.as_bytes()
            .try_into()
            .expect("a braced UUID has 38 characters")
    });
    std::str::from_utf8(bytes).expect("ASCII")
}

/// The GUID of a variable table: a name-based UUID (v5) of its full content.
fn guid_of(variables: &[Variable], enumerations: &[ChoiceType], version: &str) -> String {
    let mut text = format!("{MODEL_IDENTIFIER} {version}\n");
    for (vr, v) in variables.iter().enumerate() {
        text += &format!("{vr} {v:?}\n");
    }
    for e in enumerations {
        text += &format!("{e:?}\n");
    }
    let namespace = uuid::Uuid::from_u128(0x5f1c_4a2e_9d8b_4c1e_a7f0_3b6d_2e9c_1a04);
    format!("{{{}}}", uuid::Uuid::new_v5(&namespace, text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The compile-time tables of fmi2SetReal say what the variable table says.
    #[test]
    fn set_real_tables_follow_the_variable_table() {
        for (phase, parameters_settable) in [(BEFORE_INITIALIZED, true), (INITIALIZED, false)] {
            let setters = &REAL_SETTERS[phase];
            for (vr, v) in VARIABLES.iter().enumerate() {
                let settable = match v.storage {
                    Storage::Input(_) => true,
                    Storage::Parameter(_) => parameters_settable,
                    _ => false,
                };
                if !settable {
                    assert!(
                        setters.min[vr].is_nan() && setters.max[vr].is_nan(),
                        "{}",
                        v.name
                    );
                    continue;
                }
                let r = v.real().unwrap();
                assert_eq!(setters.min[vr], r.min.unwrap_or(f64::MIN), "{}", v.name);
                assert_eq!(setters.max[vr], r.max.unwrap_or(f64::MAX), "{}", v.name);
                let slot = match v.storage {
                    Storage::Input(i) => i,
                    Storage::Parameter(i) => Inputs::COUNT + i,
                    _ => unreachable!(),
                };
                assert_eq!(setters.slot[vr] as usize, slot, "{}", v.name);
            }
            // Past the table: nothing is accepted.
            assert!(setters.min[VARIABLE_COUNT].is_nan() && setters.max[VARIABLE_COUNT].is_nan());
            for vr in [VARIABLE_COUNT as u32, u32::MAX] {
                assert!(!setters.accepts(vr, 0.0));
            }
        }
        for (i, name) in Inputs::NAMES.iter().enumerate() {
            let vr = input_value_reference(i);
            assert_eq!(INPUT_BLOCK.value_references[i], vr, "{name}");
            assert_eq!(
                INPUT_BLOCK.min[i],
                REAL_SETTERS[INITIALIZED].min[vr as usize]
            );
            assert_eq!(
                INPUT_BLOCK.max[i],
                REAL_SETTERS[INITIALIZED].max[vr as usize]
            );
        }
    }

    #[test]
    fn storage_indices_cover_every_model_quantity_once() {
        for i in 0..Inputs::COUNT {
            assert_eq!(
                VARIABLES
                    .iter()
                    .filter(|v| v.storage == Storage::Input(i))
                    .count(),
                1
            );
        }
        for i in 0..Outputs::COUNT {
            assert_eq!(
                VARIABLES
                    .iter()
                    .filter(|v| v.storage == Storage::Output(i))
                    .count(),
                1
            );
        }
        for (i, name) in PARAMETER_NAMES.iter().enumerate() {
            let v = by_name(name).unwrap();
            assert_eq!(v.storage, Storage::Parameter(i));
        }
        let mut names: Vec<_> = VARIABLES.iter().map(|v| v.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), VARIABLES.len());
    }

    #[test]
    fn parameter_start_values_are_the_model_defaults() {
        let values: Vec<f64> = PARAMETER_NAMES
            .iter()
            .map(|n| by_name(n).unwrap().real().unwrap().start.unwrap())
            .collect();
        let p = params_from_values(
            &values.try_into().unwrap(),
            FrictionModel::PaperAbsolute,
            GrfPoint::FootPoint,
        );
        assert_eq!(p, Params::default());
    }

    #[test]
    fn guid_changes_with_any_variable_and_the_version() {
        let base = guid_of(&VARIABLES, &CHOICES, "1.0.0");
        let mut changed = VARIABLES;
        changed[5].description = "another description";
        assert_ne!(guid_of(&changed, &CHOICES, "1.0.0"), base);
        let mut changed = VARIABLES;
        if let Kind::Real(r) = &mut changed[11].kind {
            r.start = Some(8.5);
        }
        assert_ne!(guid_of(&changed, &CHOICES, "1.0.0"), base);
        let mut swapped = VARIABLES;
        swapped.swap(0, 1);
        assert_ne!(guid_of(&swapped, &CHOICES, "1.0.0"), base);
        assert_ne!(guid_of(&VARIABLES, &CHOICES, "1.0.1"), base);
    }

    #[test]
    fn guid_is_stable_and_braced() {
        assert_eq!(guid(), guid());
        assert!(guid().starts_with('{') && guid().ends_with('}') && guid().len() == 38);
    }
}
