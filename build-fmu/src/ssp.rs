//! The SSP 1.0 system model `TransfemoralKnee.ssp`: GaitPlayback's
//! kinematic outputs connected to TransfemoralKnee's inputs of the same
//! names, units on every connector, and parameter sets (.ssv) for the
//! paper's base case, its six Table 2 cases and OpenSim's subject01.
//!
//! The knee's ground reaction force (F1, F2, cop_dx, cop_dy) and β2 are
//! left unconnected: the parameter sets give them (Winter's record has no
//! force); for a record with forces, connect them as the kinematics and set
//! grf_point = 2.

use crate::knee::{DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME};
use crate::model_description::{UNITS, W, close, empty, fmt_real, open, s, unit_element};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use std::path::Path;
use transfemoral_knee::osim::OsimModel;
use transfemoral_knee::playback::variables::SIGNALS;
use transfemoral_knee::study::TABLE2;
use transfemoral_knee::variables::{Causality, VARIABLES};

pub(crate) const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub(crate) const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub(crate) const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// OpenModelica's annotation namespace (OMSimulator's schema/oms.xsd).
pub(crate) const OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";

/// The playback outputs connected to the knee: the kinematics.
pub const CONNECTED: [&str; 8] = [
    "theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay",
];

/// A parameter value of a set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
}

/// A parameter set: its name (the .ssv file's stem), a description, and
/// values of the knee's variables by name.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    pub values: Vec<(&'static str, Value)>,
}

/// The parameter sets shipped in the SSP.
pub fn parameter_sets(root: &Path) -> anyhow::Result<Vec<ParameterSet>> {
    let mut sets = vec![ParameterSet {
        name: "base".into(),
        description: "The paper's base case: beta2 = 0.3 N.m.s/rad, no ground reaction force"
            .into(),
        values: vec![
            ("beta2", Value::Real(0.3)),
            ("F1", Value::Real(0.0)),
            ("F2", Value::Real(0.0)),
        ],
    }];
    for (k, (f1, f2, beta2, _)) in TABLE2.iter().enumerate() {
        sets.push(ParameterSet {
            name: format!("table2-case{}", k + 1),
            description: format!(
                "The paper's Table 2, case {}: F1 = {f1} N, F2 = {f2} N constant, beta2 = {beta2} N.m.s/rad",
                k + 1
            ),
            values: vec![("beta2", Value::Real(*beta2)), ("F1", Value::Real(*f1)), ("F2", Value::Real(*f2))],
        });
    }
    let osim = root.join("data/opensim-subject01/subject01_simbody.osim");
    let leg = OsimModel::read(&osim)?.leg("r")?;
    sets.push(ParameterSet {
        name: "subject01".into(),
        description: format!(
            "OpenSim's subject01 ({:.1} kg), right leg: the scaled model's thigh and shank with foot (locked ankle), no prosthesis friction",
            leg.body_mass
        ),
        values: vec![
            ("m1", Value::Real(leg.m1)),
            ("r1", Value::Real(leg.r1)),
            ("I1", Value::Real(leg.i1)),
            ("L1", Value::Real(leg.l1)),
            ("m2", Value::Real(leg.m2)),
            ("r2", Value::Real(leg.r2)),
            ("I2", Value::Real(leg.i2)),
            ("L2", Value::Real(leg.l2)),
            ("beta2", Value::Real(0.0)),
        ],
    });
    Ok(sets)
}

pub(crate) fn start(w: &mut W) {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to memory");
}

pub(crate) fn finish(w: W) -> String {
    let mut text = String::from_utf8(w.into_inner()).expect("UTF-8");
    text.push('\n');
    text
}

/// One .ssv file.
pub fn ssv(set: &ParameterSet) -> String {
    let unit_of = |name: &str| {
        VARIABLES
            .iter()
            .find(|x| x.name == name)
            .and_then(|x| x.real())
            .map(|r| r.unit)
    };
    let values: Vec<(&str, Value, Option<&str>)> = set
        .values
        .iter()
        .map(|(name, value)| {
            let unit = match value {
                Value::Real(_) => Some(unit_of(name).expect("a real knee variable")),
                Value::Integer(_) => None,
            };
            (*name, *value, unit)
        })
        .collect();
    parameter_set(&set.name, &set.description, &values)
}

/// An .ssv document: the parameters (a Real with its unit, an Integer)
/// and the units they use (no Units element when none: an empty one is
/// invalid). Both system models' parameter sets are written by it.
pub(crate) fn parameter_set(
    name: &str,
    description: &str,
    values: &[(&str, Value, Option<&str>)],
) -> String {
    let mut w: W = Writer::new_with_indent(Vec::new(), b' ', 2);
    start(&mut w);
    open(
        &mut w,
        "ssv:ParameterSet",
        &[
            ("xmlns:ssc", s(SSC)),
            ("xmlns:ssv", s(SSV)),
            ("version", s("1.0")),
            ("name", s(name)),
            ("description", s(description)),
        ],
    );
    open(&mut w, "ssv:Parameters", &[]);
    for (name, value, unit) in values {
        open(&mut w, "ssv:Parameter", &[("name", s(name))]);
        match (value, unit) {
            (Value::Real(v), Some(unit)) => empty(
                &mut w,
                "ssv:Real",
                &[("value", fmt_real(*v)), ("unit", s(unit))],
            ),
            (Value::Real(v), None) => empty(&mut w, "ssv:Real", &[("value", fmt_real(*v))]),
            (Value::Integer(v), _) => empty(&mut w, "ssv:Integer", &[("value", v.to_string())]),
        }
        close(&mut w, "ssv:Parameter");
    }
    close(&mut w, "ssv:Parameters");
    let units: Vec<&str> = values.iter().filter_map(|(_, _, u)| *u).collect();
    if !units.is_empty() {
        write_units(&mut w, "ssv:Units", &units);
    }
    close(&mut w, "ssv:ParameterSet");
    finish(w)
}

pub(crate) fn write_units(w: &mut W, element: &str, used: &[&str]) {
    open(w, element, &[]);
    for u in UNITS.iter().filter(|u| used.contains(&u.name)) {
        unit_element(w, u, "ssc:", false);
    }
    close(w, element);
}

/// A Real connector with its unit (every connector of the system is one).
pub(crate) fn connector(w: &mut W, name: &str, kind: &str, unit: &str) {
    open(w, "ssd:Connector", &[("name", s(name)), ("kind", s(kind))]);
    empty(w, "ssc:Real", &[("unit", s(unit))]);
    close(w, "ssd:Connector");
}

/// Begins an SSD: the document element (the SSP namespaces, then
/// `namespaces`) and its system.
pub(crate) fn open_system(
    w: &mut W,
    document: &str,
    namespaces: &[(&str, &str)],
    system: &str,
    description: &str,
) {
    start(w);
    let mut attributes = vec![
        ("xmlns:ssc", s(SSC)),
        ("xmlns:ssd", s(SSD)),
        ("xmlns:ssv", s(SSV)),
    ];
    attributes.extend(namespaces.iter().map(|(name, uri)| (*name, s(uri))));
    attributes.extend([
        ("version", s("1.0")),
        ("name", s(document)),
        (
            "generationTool",
            format!("build-fmu {}", env!("CARGO_PKG_VERSION")),
        ),
    ]);
    open(w, "ssd:SystemStructureDescription", &attributes);
    open(
        w,
        "ssd:System",
        &[("name", s(system)), ("description", s(description))],
    );
}

/// SystemStructure.ssd.
pub fn ssd() -> String {
    let mut w: W = Writer::new_with_indent(Vec::new(), b' ', 2);
    open_system(
        &mut w,
        "TransfemoralKnee",
        &[("xmlns:oms", OMS)],
        "Gait",
        "A recorded gait trial (GaitPlayback) drives the knee model (TransfemoralKnee): thigh and shank kinematics and hip accelerations connected; ground reaction force and beta2 from the parameter set",
    );
    elements(&mut w);
    connections(&mut w);
    close(&mut w, "ssd:System");

    let mut used: Vec<&str> = VARIABLES
        .iter()
        .filter_map(|v| v.real().map(|r| r.unit))
        .collect();
    used.extend(SIGNALS.iter().map(|sig| sig.unit()));
    write_units(&mut w, "ssd:Units", &used);
    empty(
        &mut w,
        "ssd:DefaultExperiment",
        &[
            ("startTime", s("0")),
            ("stopTime", fmt_real(DEFAULT_STOP_TIME)),
        ],
    );
    close(&mut w, "ssd:SystemStructureDescription");
    finish(w)
}

/// A component: its FMU, its Real connectors (name, kind, unit) and the
/// parameter set bound to it, if any.
pub(crate) fn component(
    w: &mut W,
    name: &str,
    fmu: &str,
    connectors: &[(&str, &str, &str)],
    set: Option<&str>,
) {
    open(
        w,
        "ssd:Component",
        &[
            ("name", s(name)),
            ("type", s("application/x-fmu-sharedlibrary")),
            ("source", format!("resources/{fmu}")),
        ],
    );
    open(w, "ssd:Connectors", &[]);
    for (connector_name, kind, unit) in connectors {
        connector(w, connector_name, kind, unit);
    }
    close(w, "ssd:Connectors");
    if let Some(file) = set {
        open(w, "ssd:ParameterBindings", &[]);
        empty(
            w,
            "ssd:ParameterBinding",
            &[
                ("type", s("application/x-ssp-parameter-set")),
                ("source", format!("resources/{file}")),
            ],
        );
        close(w, "ssd:ParameterBindings");
    }
    close(w, "ssd:Component");
}

/// The two components, their connectors and the knee's parameter set.
fn elements(w: &mut W) {
    open(w, "ssd:Elements", &[]);
    let playback: Vec<(&str, &str, &str)> = SIGNALS
        .iter()
        .map(|sig| (sig.name, "output", sig.unit()))
        .collect();
    component(w, "playback", "GaitPlayback.fmu", &playback, None);
    // The connected inputs and every output: the other inputs and the
    // parameters are set by the parameter sets (masters such as FMPy set
    // every input connector at each step).
    let knee: Vec<(&str, &str, &str)> = VARIABLES
        .iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Input if CONNECTED.contains(&v.name) => "input",
                Causality::Output => "output",
                _ => return None,
            };
            Some((
                v.name,
                kind,
                v.real().expect("inputs and outputs are Real").unit,
            ))
        })
        .collect();
    component(w, "knee", "TransfemoralKnee.fmu", &knee, Some("base.ssv"));
    close(w, "ssd:Elements");
}

/// The kinematics from the playback to the knee, and OMSimulator's master.
fn connections(w: &mut W) {
    open(w, "ssd:Connections", &[]);
    for name in CONNECTED {
        empty(
            w,
            "ssd:Connection",
            &[
                ("startElement", s("playback")),
                ("startConnector", s(name)),
                ("endElement", s("knee")),
                ("endConnector", s(name)),
            ],
        );
    }
    close(w, "ssd:Connections");
    oms_fixed_step_master(w, STEP_SIZE);
}

/// OMSimulator takes a system's kind and master only from its own
/// annotation (its SSD import reads `oms:SimulationInformation`; without
/// it OMSimulator 3.0 aborts with `Model "" does not exist in the scope`),
/// the system's last child. SSP 1.0 allows tool annotations, which other
/// tools ignore. The root element declares the `oms` namespace
/// ([`OMS`]).
pub(crate) fn oms_fixed_step_master(w: &mut W, step_size: f64) {
    open(w, "ssd:Annotations", &[]);
    open(w, "ssc:Annotation", &[("type", s("org.openmodelica"))]);
    open(w, "oms:Annotations", &[]);
    open(w, "oms:SimulationInformation", &[]);
    empty(
        w,
        "oms:FixedStepMaster",
        &[
            ("description", s("oms-ma")),
            ("stepSize", fmt_real(step_size)),
        ],
    );
    close(w, "oms:SimulationInformation");
    close(w, "oms:Annotations");
    close(w, "ssc:Annotation");
    close(w, "ssd:Annotations");
}

/// The communication step of the system: Winter's sample interval.
pub const STEP_SIZE: f64 = DEFAULT_STEP_SIZE;
