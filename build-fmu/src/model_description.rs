//! modelDescription.xml for any model of the FMI layer, written with
//! quick-xml: the header, the interfaces its capabilities declare, the units
//! its variables use, the log categories, the variables from its table, and
//! the default experiment and ModelStructure its part (`knee.rs`,
//! `playback.rs`) supplies.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use transfemoral_knee::fmi::instance::LOG_CATEGORIES;
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::fmi::variables::{Causality, Kind, RealAttributes, VariableTable};

/// A unit: name, base-unit exponents (kg, m, s, rad) and display units (name, factor).
pub(crate) struct UnitDefinition {
    pub(crate) name: &'static str,
    pub(crate) exponents: [(&'static str, i32); 4],
    pub(crate) display: Option<(&'static str, f64)>,
}

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

pub(crate) const UNITS: [UnitDefinition; 14] = [
    unit("rad", [0, 0, 0, 1], Some(("deg", DEG_PER_RAD))),
    unit("rad/s", [0, 0, -1, 1], Some(("deg/s", DEG_PER_RAD))),
    unit("rad/s2", [0, 0, -2, 1], Some(("deg/s2", DEG_PER_RAD))),
    unit("m/s2", [0, 1, -2, 0], None),
    unit("N.m.s/rad", [1, 2, -1, -1], None),
    unit("N", [1, 1, -2, 0], None),
    unit("N.m", [1, 2, -2, 0], None),
    unit("W", [1, 2, -3, 0], None),
    unit("kg", [1, 0, 0, 0], None),
    unit("m", [0, 1, 0, 0], None),
    unit("kg.m2", [1, 2, 0, 0], None),
    unit("N.m/rad", [1, 2, -2, -1], None),
    unit("s", [0, 0, 1, 0], None),
    // Dimensionless (a ratio such as a restitution coefficient).
    unit("1", [0, 0, 0, 0], None),
];

const fn unit(
    name: &'static str,
    e: [i32; 4],
    display: Option<(&'static str, f64)>,
) -> UnitDefinition {
    UnitDefinition {
        name,
        exponents: [("kg", e[0]), ("m", e[1]), ("s", e[2]), ("rad", e[3])],
        display,
    }
}

/// The default relative tolerance. The knee and the playback are algebraic
/// (no result depends on it); for the leg it is the tolerance a Model
/// Exchange master's integrator starts from. It is stated because
/// importers such as FMI Library warn when the DefaultExperiment has none.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

pub(crate) fn fmt_real(v: f64) -> String {
    format!("{v:?}")
}

pub(crate) type W = Writer<Vec<u8>>;

pub(crate) fn empty(w: &mut W, name: &str, attrs: &[(&str, String)]) {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    w.write_event(Event::Empty(e)).expect("writing to memory");
}

pub(crate) fn open(w: &mut W, name: &str, attrs: &[(&str, String)]) {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    w.write_event(Event::Start(e)).expect("writing to memory");
}

pub(crate) fn close(w: &mut W, name: &str) {
    w.write_event(Event::End(BytesEnd::new(name)))
        .expect("writing to memory");
}

pub(crate) fn s(v: &str) -> String {
    v.to_owned()
}

/// One unit element: FMI's `Unit` (prefix "", with its display unit) or
/// SSP's `ssc:Unit` (prefix "ssc:", base units only).
pub(crate) fn unit_element(w: &mut W, u: &UnitDefinition, prefix: &str, display: bool) {
    open(w, &format!("{prefix}Unit"), &[("name", s(u.name))]);
    let base: Vec<(&str, String)> = u
        .exponents
        .iter()
        .filter(|(_, e)| *e != 0)
        .map(|(k, e)| (*k, e.to_string()))
        .collect();
    empty(w, &format!("{prefix}BaseUnit"), &base);
    if let (true, Some((name, factor))) = (display, u.display) {
        empty(
            w,
            &format!("{prefix}DisplayUnit"),
            &[("name", s(name)), ("factor", fmt_real(factor))],
        );
    }
    close(w, &format!("{prefix}Unit"));
}

/// An unknown of the ModelStructure: its value reference, the value
/// references of its knowns and, where the model states them, their
/// dependenciesKind.
pub struct Unknown {
    pub value_reference: u32,
    pub dependencies: Vec<u32>,
    pub kinds: Option<Vec<&'static str>>,
}

impl Unknown {
    /// An unknown with its knowns in the order FMI asks (ascending, each
    /// once) and no dependenciesKind.
    pub fn new(value_reference: u32, mut dependencies: Vec<u32>) -> Self {
        dependencies.sort_unstable();
        dependencies.dedup();
        Unknown {
            value_reference,
            dependencies,
            kinds: None,
        }
    }
}

/// The value references of a table's variables of one causality.
pub fn of_causality(table: &VariableTable, causality: Causality) -> Vec<u32> {
    (0u32..)
        .zip(table.variables)
        .filter(|(_, v)| v.causality == causality)
        .map(|(r, _)| r)
        .collect()
}

/// What a model's part supplies beside its table and capabilities.
pub struct ModelSpecifics {
    pub description: &'static str,
    /// The DefaultExperiment's attributes, as written.
    pub default_experiment: Vec<(&'static str, String)>,
    pub outputs: Vec<Unknown>,
    /// The state derivatives' dependencies, in the table's order of the
    /// derivatives (the states' order); empty for a model without states.
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// A description's writer, its XML declaration and `<fmiModelDescription>`
/// opened with `attributes`.
pub(crate) fn new_description(attributes: &[(&str, String)]) -> W {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to memory");
    open(&mut w, "fmiModelDescription", attributes);
    w
}

/// The attributes of `<fmiModelDescription>` both versions have; `version`
/// is the FMI version and its attribute for the GUID (FMI 3.0's
/// instantiationToken).
pub(crate) fn root_attributes<M: Model>(
    version: (&str, &'static str),
    model_identifier: &str,
    specifics: &ModelSpecifics,
) -> Vec<(&'static str, String)> {
    let (fmi_version, guid_attribute) = version;
    vec![
        ("fmiVersion", s(fmi_version)),
        ("modelName", s(model_identifier)),
        (guid_attribute, s(M::guid())),
        ("description", s(specifics.description)),
        ("version", s(env!("CARGO_PKG_VERSION"))),
        (
            "generationTool",
            format!("build-fmu {}", env!("CARGO_PKG_VERSION")),
        ),
        ("license", s("MIT OR Apache-2.0")),
        ("variableNamingConvention", s("flat")),
    ]
}

/// The complete modelDescription.xml of model `M` under `model_identifier`.
pub fn model_description<M: Model>(model_identifier: &str, specifics: &ModelSpecifics) -> String {
    let table = M::VARIABLES;
    let mut attributes = root_attributes::<M>(("2.0", "guid"), model_identifier, specifics);
    attributes.push(("numberOfEventIndicators", M::EVENT_INDICATORS.to_string()));
    let mut w = new_description(&attributes);
    interfaces::<M>(&mut w, model_identifier);

    open(&mut w, "UnitDefinitions", &[]);
    let used = |name: &str| {
        table
            .variables
            .iter()
            .any(|v| v.real().is_some_and(|r| r.unit == name))
    };
    for u in UNITS.iter().filter(|u| used(u.name)) {
        unit_element(&mut w, u, "", true);
    }
    for v in table.variables {
        if let Some(r) = v.real() {
            assert!(
                UNITS.iter().any(|u| u.name == r.unit),
                "{}: unit {:?} has no UnitDefinition (add it to UNITS)",
                v.name,
                r.unit
            );
        }
    }
    close(&mut w, "UnitDefinitions");

    // No TypeDefinitions: the choice parameters are Integers (their codes'
    // meanings are in their descriptions), since tools that drop FMI
    // Enumerations (libcosim, Ecos) must be able to set them.

    open(&mut w, "LogCategories", &[]);
    for (name, description) in LOG_CATEGORIES {
        empty(
            &mut w,
            "Category",
            &[("name", s(name)), ("description", s(description))],
        );
    }
    close(&mut w, "LogCategories");

    empty(&mut w, "DefaultExperiment", &specifics.default_experiment);

    model_variables(&mut w, &table);

    assert_eq!(
        specifics
            .derivatives
            .iter()
            .map(|u| u.value_reference)
            .collect::<Vec<_>>(),
        table.derivatives().map(|(d, _)| d).collect::<Vec<_>>(),
        "the <Derivatives> are the table's derivatives, in its order"
    );
    open(&mut w, "ModelStructure", &[]);
    for (section, unknowns) in [
        ("Outputs", &specifics.outputs),
        ("Derivatives", &specifics.derivatives),
        ("InitialUnknowns", &specifics.initial_unknowns),
    ] {
        if section == "Derivatives" && unknowns.is_empty() {
            continue; // a model without states has no such section
        }
        open(&mut w, section, &[]);
        for u in unknowns {
            unknown(&mut w, u);
        }
        close(&mut w, section);
    }
    close(&mut w, "ModelStructure");
    close(&mut w, "fmiModelDescription");
    let mut text = String::from_utf8(w.into_inner()).expect("UTF-8");
    text.push('\n');
    text
}

/// The attributes of the table's row `vr` both versions write, with its
/// `description` in the version's words.
pub(crate) fn variable_attributes(
    table: &VariableTable,
    vr: usize,
    description: String,
) -> Vec<(&'static str, String)> {
    let v = &table.variables[vr];
    let mut attrs = vec![
        ("name", s(v.name)),
        ("valueReference", vr.to_string()),
        ("description", description),
        ("causality", s(v.causality.as_str())),
        ("variability", s(v.variability.as_str())),
    ];
    // Parameters, and states that are outputs with a start (the initial
    // state), are exact; other outputs are calculated.
    if v.causality == Causality::Parameter || table.is_exact_state(vr as u32) {
        attrs.push(("initial", s("exact")));
    }
    attrs
}

/// A real variable's unit, range and start, and the state it is the
/// derivative of, named by `state_reference` (FMI 2.0: the state's index,
/// FMI 3.0: its value reference).
pub(crate) fn real_attributes(
    r: &RealAttributes,
    state_reference: impl Fn(u32) -> u32,
) -> Vec<(&'static str, String)> {
    let mut a = vec![("unit", s(r.unit))];
    if let Some(d) = r.display_unit {
        a.push(("displayUnit", s(d)));
    }
    if let Some(m) = r.min {
        a.push(("min", fmt_real(m)));
    }
    if let Some(m) = r.max {
        a.push(("max", fmt_real(m)));
    }
    if let Some(st) = r.start {
        a.push(("start", fmt_real(st)));
    }
    if let Some(state) = r.derivative_of {
        a.push(("derivative", state_reference(state).to_string()));
    }
    a
}

/// The ModelVariables: every row of the table with its attributes.
fn model_variables(w: &mut W, table: &VariableTable) {
    open(w, "ModelVariables", &[]);
    for (vr, v) in table.variables.iter().enumerate() {
        let attrs = variable_attributes(table, vr, table.full_description(v));
        open(w, "ScalarVariable", &attrs);
        match v.kind {
            Kind::Real(r) => {
                // A derivative names its state's ScalarVariable index (value
                // reference + 1).
                empty(w, "Real", &real_attributes(&r, |state| state + 1));
            }
            Kind::Choice { start, .. } => {
                let codes = table.choice_type(v).expect("a choice's codes");
                let mut a = vec![("min", "1".into()), ("max", codes.items.len().to_string())];
                // A parameter starts at its code; an output is calculated.
                if v.causality != Causality::Output {
                    a.insert(0, ("start", start.to_string()));
                }
                empty(w, "Integer", &a);
            }
            Kind::String { start } => empty(w, "String", &[("start", s(start))]),
        }
        close(w, "ScalarVariable");
    }
    close(w, "ModelVariables");
}

/// The ModelExchange element (if the model has that interface) and the
/// CoSimulation element, from the model's capabilities.
fn interfaces<M: Model>(w: &mut W, model_identifier: &str) {
    let c = M::CAPABILITIES;
    let flag = |b: bool| s(if b { "true" } else { "false" });
    let common = [
        ("modelIdentifier", s(model_identifier)),
        (
            "canNotUseMemoryManagementFunctions",
            flag(c.can_not_use_memory_management_functions),
        ),
        ("canGetAndSetFMUstate", flag(c.can_get_and_set_fmu_state)),
        ("canSerializeFMUstate", flag(c.can_serialize_fmu_state)),
        (
            "providesDirectionalDerivative",
            flag(c.provides_directional_derivative),
        ),
    ];
    if c.model_exchange {
        let mut me = common.to_vec();
        me.push((
            "completedIntegratorStepNotNeeded",
            flag(c.completed_integrator_step_not_needed),
        ));
        empty(w, "ModelExchange", &me);
    }
    let mut cs = common.to_vec();
    cs.extend([
        (
            "canHandleVariableCommunicationStepSize",
            flag(c.can_handle_variable_communication_step_size),
        ),
        ("canInterpolateInputs", flag(c.can_interpolate_inputs)),
        (
            "maxOutputDerivativeOrder",
            c.max_output_derivative_order.to_string(),
        ),
    ]);
    empty(w, "CoSimulation", &cs);
}

/// A ModelStructure `Unknown`: the ScalarVariable index (value reference +
/// 1) of the unknown and of its knowns.
fn unknown(w: &mut W, u: &Unknown) {
    let index = |vr: u32| (vr + 1).to_string();
    let dependencies: Vec<String> = u.dependencies.iter().map(|&vr| index(vr)).collect();
    let mut attrs = vec![
        ("index", index(u.value_reference)),
        ("dependencies", dependencies.join(" ")),
    ];
    if let Some(kinds) = &u.kinds {
        attrs.push(("dependenciesKind", kinds.join(" ")));
    }
    empty(w, "Unknown", &attrs);
}
