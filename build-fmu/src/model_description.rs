//! modelDescription.xml from the variable table, written with quick-xml.
//! ModelStructure dependencies are derived from the model's equations by
//! sampling its analytic Jacobian and its parameter sensitivity.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use transfemoral_knee::fmi::instance::LOG_CATEGORIES;
use transfemoral_knee::knee_fmu::CAPABILITIES;
use transfemoral_knee::model::input_index::{ALPHA1, ALPHA2, OMEGA1, OMEGA2, THETA1, THETA2};
use transfemoral_knee::model::{FrictionModel, GrfPoint, Inputs, Outputs, Params};
use transfemoral_knee::variables::{
    self, CHOICES, Causality, Kind, MODEL_IDENTIFIER, Storage, VARIABLES,
};

/// A unit: name, base-unit exponents (kg, m, s, rad) and display units (name, factor).
pub(crate) struct UnitDefinition {
    pub(crate) name: &'static str,
    pub(crate) exponents: [(&'static str, i32); 4],
    pub(crate) display: Option<(&'static str, f64)>,
}

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

pub(crate) const UNITS: [UnitDefinition; 11] = [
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

/// Winter's record: 106 samples at Δt = 0.0143 s.
pub const DEFAULT_STOP_TIME: f64 = 105.0 * 0.0143;
pub const DEFAULT_STEP_SIZE: f64 = 0.0143;
/// The default relative tolerance. The model is algebraic (no integration, no
/// iteration), so no result depends on it; it is stated because importers
/// such as FMI Library warn when the DefaultExperiment has none.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// How a known enters an unknown (FMI 2.0 `dependenciesKind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DependencyKind {
    /// c·v with a constant c.
    Constant,
    /// c·v with c depending on fixed parameters only.
    Fixed,
    /// Anything else.
    Dependent,
}

impl DependencyKind {
    fn as_str(self) -> &'static str {
        match self {
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Dependent => "dependent",
        }
    }
}

/// A small deterministic generator for sample points.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn inputs(&mut self) -> Inputs {
        let mut a = [0.0; Inputs::COUNT];
        for v in a.iter_mut() {
            *v = self.next(-2.0, 2.0);
        }
        Inputs::from_array(a)
    }
    fn params(&mut self, friction_model: FrictionModel, grf_point: GrfPoint) -> Params {
        let d = Params::default();
        Params {
            m1: d.m1 * self.next(0.5, 1.5),
            r1: d.r1 * self.next(0.5, 1.5),
            i1: d.i1 * self.next(0.5, 1.5),
            l1: d.l1 * self.next(0.5, 1.5),
            m2: d.m2 * self.next(0.5, 1.5),
            r2: d.r2 * self.next(0.5, 1.5),
            i2: d.i2 * self.next(0.5, 1.5),
            l2: d.l2 * self.next(0.5, 1.5),
            g: d.g * self.next(0.5, 1.5),
            beta1: self.next(0.1, 1.0),
            friction_model,
            grf_point,
        }
    }
}

/// Every combination of the choice parameters that change the equations.
const EQUATION_VARIANTS: [(FrictionModel, GrfPoint); 4] = [
    (FrictionModel::PaperAbsolute, GrfPoint::FootPoint),
    (FrictionModel::RelativeKnee, GrfPoint::FootPoint),
    (FrictionModel::PaperAbsolute, GrfPoint::Given),
    (FrictionModel::RelativeKnee, GrfPoint::Given),
];

/// Output dependencies on inputs for the Outputs list: per output (in
/// [`Outputs::NAMES`] order) the inputs it depends on with their kind. The
/// structure of ∂outputs/∂inputs is sampled from the analytic Jacobian over
/// both friction models and both points of the ground force; in the `differentiate` mode ω and α are computed
/// from θ, so whatever depends on ωi or αi also depends on θi.
pub fn output_dependencies() -> Vec<Vec<(usize, DependencyKind)>> {
    let mut rng = Lcg(2024);
    let mut structure = [[None::<DependencyKind>; Inputs::COUNT]; Outputs::COUNT];
    for (model, point) in EQUATION_VARIANTS {
        let param_sets: Vec<Params> = (0..4).map(|_| rng.params(model, point)).collect();
        let points: Vec<Inputs> = (0..6).map(|_| rng.inputs()).collect();
        let jacobians: Vec<Vec<_>> = param_sets
            .iter()
            .map(|p| points.iter().map(|x| p.jacobian(x)).collect())
            .collect();
        for (i, row) in structure.iter_mut().enumerate() {
            for (j, slot) in row.iter_mut().enumerate() {
                let entries: Vec<Vec<f64>> = jacobians
                    .iter()
                    .map(|per_point| per_point.iter().map(|jac| jac[(i, j)]).collect())
                    .collect();
                if entries.iter().flatten().all(|v| *v == 0.0) {
                    continue;
                }
                let varies_with_inputs = entries.iter().any(|e| e.iter().any(|v| *v != e[0]));
                let varies_with_params = entries.iter().any(|e| e[0] != entries[0][0]);
                let kind = if varies_with_inputs {
                    DependencyKind::Dependent
                } else if varies_with_params {
                    DependencyKind::Fixed
                } else {
                    DependencyKind::Constant
                };
                *slot = Some(match *slot {
                    None => kind,
                    Some(previous) if previous == kind => kind,
                    // differs between the friction models (a fixed parameter)
                    Some(previous) => previous.max_with(kind),
                });
            }
        }
    }
    for row in structure.iter_mut() {
        for (theta, omega, alpha) in [(THETA1, OMEGA1, ALPHA1), (THETA2, OMEGA2, ALPHA2)] {
            if row[omega].is_some() || row[alpha].is_some() {
                row[theta] = Some(DependencyKind::Dependent);
            }
        }
    }
    structure
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .filter_map(|(j, k)| k.map(|k| (j, k)))
                .collect()
        })
        .collect()
}

impl DependencyKind {
    fn max_with(self, other: DependencyKind) -> DependencyKind {
        if self == DependencyKind::Dependent || other == DependencyKind::Dependent {
            DependencyKind::Dependent
        } else {
            DependencyKind::Fixed
        }
    }
}

/// Which parameters (value references) each output depends on in
/// initialization: real parameters by perturbation of the model, the
/// friction model by comparing both, and the derivative source wherever ω
/// or α enter.
pub fn parameter_dependencies() -> Vec<Vec<u32>> {
    let mut rng = Lcg(7);
    let inputs_deps = output_dependencies();
    let mut deps = vec![Vec::new(); Outputs::COUNT];
    for v in &VARIABLES {
        if v.causality != Causality::Parameter {
            continue;
        }
        let vr = v.value_reference();
        let mut depends = [false; Outputs::COUNT];
        match v.storage {
            Storage::Parameter(k) => {
                for (model, point) in EQUATION_VARIANTS {
                    for _ in 0..6 {
                        let p = rng.params(model, point);
                        let x = rng.inputs();
                        let mut values =
                            [p.m1, p.r1, p.i1, p.l1, p.m2, p.r2, p.i2, p.l2, p.g, p.beta1];
                        let base = p.evaluate_unchecked(&x).to_array();
                        values[k] *= 1.1;
                        let q = variables::params_from_values(&values, model, point);
                        let changed = q.evaluate_unchecked(&x).to_array();
                        for i in 0..Outputs::COUNT {
                            depends[i] |= changed[i] != base[i];
                        }
                    }
                }
            }
            Storage::Choice(choice @ (variables::FRICTION_MODEL | variables::GRF_POINT)) => {
                for _ in 0..6 {
                    let p = rng.params(FrictionModel::PaperAbsolute, GrfPoint::FootPoint);
                    let q = if choice == variables::FRICTION_MODEL {
                        Params {
                            friction_model: FrictionModel::RelativeKnee,
                            ..p
                        }
                    } else {
                        Params {
                            grf_point: GrfPoint::Given,
                            ..p
                        }
                    };
                    let x = rng.inputs();
                    let (a, b) = (
                        p.evaluate_unchecked(&x).to_array(),
                        q.evaluate_unchecked(&x).to_array(),
                    );
                    for i in 0..Outputs::COUNT {
                        depends[i] |= a[i] != b[i];
                    }
                }
            }
            Storage::Choice(_) => {
                for (i, row) in inputs_deps.iter().enumerate() {
                    depends[i] = row
                        .iter()
                        .any(|(j, _)| [OMEGA1, OMEGA2, ALPHA1, ALPHA2].contains(j));
                }
            }
            _ => unreachable!("parameters are real or enumeration parameters"),
        }
        for (i, d) in depends.iter().enumerate() {
            if *d {
                deps[i].push(vr);
            }
        }
    }
    deps
}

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

/// The complete modelDescription.xml.
pub fn model_description() -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to memory");
    open(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", s("2.0")),
            ("modelName", s(MODEL_IDENTIFIER)),
            ("guid", s(variables::guid())),
            (
                "description",
                s(
                    "Knee and hip torques of a single-leg transfemoral prosthesis during walking (Kameni Nteutse & Geletu 2024): planar thigh-shank inverse dynamics with Rayleigh friction and a ground reaction force at the foot",
                ),
            ),
            ("version", s(env!("CARGO_PKG_VERSION"))),
            (
                "generationTool",
                format!("build-fmu {}", env!("CARGO_PKG_VERSION")),
            ),
            ("license", s("MIT OR Apache-2.0")),
            ("variableNamingConvention", s("flat")),
            ("numberOfEventIndicators", s("0")),
        ],
    );
    let c = CAPABILITIES;
    let flag = |b: bool| s(if b { "true" } else { "false" });
    let common = [
        ("modelIdentifier", s(MODEL_IDENTIFIER)),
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
    let mut me = common.to_vec();
    me.push((
        "completedIntegratorStepNotNeeded",
        flag(c.completed_integrator_step_not_needed),
    ));
    if c.model_exchange {
        empty(&mut w, "ModelExchange", &me);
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
    empty(&mut w, "CoSimulation", &cs);

    open(&mut w, "UnitDefinitions", &[]);
    for u in &UNITS {
        unit_element(&mut w, u, "", true);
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

    empty(
        &mut w,
        "DefaultExperiment",
        &[
            ("startTime", s("0")),
            ("stopTime", fmt_real(DEFAULT_STOP_TIME)),
            ("stepSize", fmt_real(DEFAULT_STEP_SIZE)),
            ("tolerance", fmt_real(DEFAULT_TOLERANCE)),
        ],
    );

    open(&mut w, "ModelVariables", &[]);
    for (vr, v) in VARIABLES.iter().enumerate() {
        let mut attrs = vec![
            ("name", s(v.name)),
            ("valueReference", vr.to_string()),
            ("description", v.full_description()),
            ("causality", s(v.causality.as_str())),
            ("variability", s(v.variability.as_str())),
        ];
        if v.causality == Causality::Parameter {
            attrs.push(("initial", s("exact")));
        }
        open(&mut w, "ScalarVariable", &attrs);
        match v.kind {
            Kind::Real(r) => {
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
                empty(&mut w, "Real", &a);
            }
            Kind::Choice { type_index, start } => {
                empty(
                    &mut w,
                    "Integer",
                    &[
                        ("start", start.to_string()),
                        ("min", "1".into()),
                        ("max", CHOICES[type_index].items.len().to_string()),
                    ],
                );
            }
        }
        close(&mut w, "ScalarVariable");
    }
    close(&mut w, "ModelVariables");

    let input_deps = output_dependencies();
    let param_deps = parameter_dependencies();
    open(&mut w, "ModelStructure", &[]);
    open(&mut w, "Outputs", &[]);
    for (i, deps) in input_deps.iter().enumerate() {
        let vr = variables::output_value_reference(i);
        let known: Vec<(u32, &str)> = deps
            .iter()
            .map(|(j, kind)| (variables::input_value_reference(*j), kind.as_str()))
            .collect();
        unknown(&mut w, vr, &known);
    }
    close(&mut w, "Outputs");
    open(&mut w, "InitialUnknowns", &[]);
    for (i, deps) in input_deps.iter().enumerate() {
        let vr = variables::output_value_reference(i);
        // knowns in initialization: inputs and the parameters (initial = exact)
        let mut known: Vec<(u32, &str)> = deps
            .iter()
            .map(|(j, kind)| {
                let kind = if *kind == DependencyKind::Constant {
                    "constant"
                } else {
                    "dependent"
                };
                (variables::input_value_reference(*j), kind)
            })
            .chain(param_deps[i].iter().map(|vr| (*vr, "dependent")))
            .collect();
        known.sort_by_key(|(vr, _)| *vr);
        unknown(&mut w, vr, &known);
    }
    close(&mut w, "InitialUnknowns");
    close(&mut w, "ModelStructure");
    close(&mut w, "fmiModelDescription");
    let mut text = String::from_utf8(w.into_inner()).expect("UTF-8");
    text.push('\n');
    text
}

/// A ModelStructure `Unknown`: the ScalarVariable index (value reference + 1)
/// of `vr` and its knowns, given as (value reference, dependenciesKind).
fn unknown(w: &mut W, vr: u32, known: &[(u32, &str)]) {
    let index = |vr: u32| (vr + 1).to_string();
    let (d, k): (Vec<String>, Vec<&str>) = known.iter().map(|(v, kind)| (index(*v), *kind)).unzip();
    empty(
        w,
        "Unknown",
        &[
            ("index", index(vr)),
            ("dependencies", d.join(" ")),
            ("dependenciesKind", k.join(" ")),
        ],
    );
}
