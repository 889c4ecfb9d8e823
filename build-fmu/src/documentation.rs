//! `documentation/index.html` of the FMU, from the variable table.

use transfemoral_knee::knee_fmu::CAPABILITIES;
use transfemoral_knee::variables::{self, CHOICES, Kind, KneeVariable, VARIABLES};

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The documentation page.
pub fn index_html() -> String {
    let rows = variable_rows();
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>TransfemoralKnee FMU</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; }} td, th {{ border: 1px solid #ccc; padding: 0.2em 0.5em; vertical-align: top; }}
pre {{ background: #f6f6f6; padding: 0.5em; }}
</style>
</head>
<body>
<h1>TransfemoralKnee</h1>
<p>FMI 2.0 (Model Exchange and Co-Simulation) model of the knee and hip torques of a single-leg
transfemoral prosthesis during walking, after Kameni Nteutse &amp; Geletu (2024). Version {version},
GUID <code>{guid}</code>.</p>
<h2>Model</h2>
<p>Two rigid segments in the sagittal plane, thigh (1) and shank with foot (2), driven at the hip.
x forward, y up, gravity &minus;g&middot;y. θ1, θ2 are absolute angles from the downward vertical,
positive when the distal end is ahead of the proximal end. The inverse dynamics (Euler&ndash;Lagrange with
Rayleigh dissipation and the ground reaction force F = (F1, F2) at the foot point) are</p>
<pre>
tau2 = (I2 + m2 r2^2) alpha2 + m2 L1 r2 cos(theta1 - theta2) alpha1
     - m2 L1 r2 sin(theta1 - theta2) omega1^2
     + m2 r2 (hip_ax cos theta2 + hip_ay sin theta2)
     + m2 g r2 sin theta2
     + beta2 omega2                      (friction_model = paper; relative: beta2 (omega2 - omega1))
     - L2 (F1 cos theta2 + F2 sin theta2)

tau1 = (I1 + m1 r1^2 + m2 L1^2) alpha1 + m2 L1 r2 cos(theta1 - theta2) alpha2
     + m2 L1 r2 sin(theta1 - theta2) omega2^2
     + (m1 r1 + m2 L1)(hip_ax cos theta1 + hip_ay sin theta1)
     + (m1 r1 + m2 L1) g sin theta1
     + beta1 omega1                      (relative: beta1 omega1 - beta2 (omega2 - omega1))
     - L1 (F1 cos theta1 + F2 sin theta1)
</pre>
<p><code>tau2</code> is the knee joint torque (thigh on shank); <code>tau1</code> is the generalized torque
of θ1, so the hip joint torque is <code>tau_hip = tau1 + tau2</code>. The six <code>tau2_*</code>
outputs are the lines of the first equation and add up to <code>tau2</code>.</p>
<h2>Angular rates</h2>
<p><code>derivative_source</code>: <b>inputs</b> (default) uses the omega and alpha inputs.
In FMI 2.0 Co-Simulation, <b>input_derivatives</b> takes ω and α from the first and second derivatives of
theta1 and theta2 set with <code>fmi2SetRealInputDerivatives</code> (FMI 3.0 has no such call: an FMI 3.0
instance refuses this code rather than run with ω = α = 0); in Co-Simulation <b>differentiate</b> estimates
them from the θ values the master set, at the times it set them (a value set twice at one time is one
sample): second-order backward differences over the last three samples, exact for quadratics on a
variable grid, held with the inputs until θ is set again. Differentiation lags: the acceleration
estimate is the second difference centred one step in the past, and both estimates amplify
measurement noise by 1/h and 1/h²; the first two samples give fewer points (ω from a first-order
difference, α = 0). A Model Exchange instance refuses both when they are set.</p>
<p>Capabilities: inputs follow their Taylor polynomials over a communication step when derivatives
are set (canInterpolateInputs = {interpolates}, input derivatives up to order {max_input}), so the
outputs at the end of a step belong to the inputs at that time; maxOutputDerivativeOrder =
{max_output}; directional derivatives: {directional} (with respect to the inputs, and in
Initialization Mode also the real parameters); FMU states: get and set {get_set}, serialize
{serialize}.</p>
<h2>Variables</h2>
<table>
<tr><th>name</th><th>value reference</th><th>causality</th><th>unit</th><th>start</th><th>range</th><th>description</th></tr>
{rows}</table>
<h2>Errors</h2>
<p>Illegal calls, bad arguments and rejected values return <code>fmi2Error</code> and leave the instance
unchanged. A non-finite result: <code>fmi2DoStep</code> returns <code>fmi2Discard</code> and the step is
not taken; a read writes every value and returns <code>fmi2Discard</code> in Model Exchange,
<code>fmi2Warning</code> in Co-Simulation, and <code>fmi2OK</code> when the values it asks for are finite.
An internal fault returns <code>fmi2Fatal</code>. Every message names the function, the variable and the
value, and goes to the importer's logger.</p>
</body>
</html>
"#,
        version = env!("CARGO_PKG_VERSION"),
        guid = variables::guid(),
        interpolates = CAPABILITIES.can_interpolate_inputs,
        max_input = CAPABILITIES.max_input_derivative_order,
        max_output = CAPABILITIES.max_output_derivative_order,
        directional = CAPABILITIES.provides_directional_derivative,
        get_set = CAPABILITIES.can_get_and_set_fmu_state,
        serialize = CAPABILITIES.can_serialize_fmu_state,
    )
}

/// One table row per variable: name, value reference, causality, unit,
/// start, range and description.
fn variable_rows() -> String {
    let mut rows = String::new();
    for (vr, v) in VARIABLES.iter().enumerate() {
        let (unit, start, range) = match v.kind {
            Kind::Real(r) => (
                r.unit.to_owned(),
                r.start.map_or(String::new(), |s| format!("{s:?}")),
                match (r.min, r.max) {
                    (None, None) => String::new(),
                    (lo, hi) => format!(
                        "[{}, {}]",
                        lo.map_or("-inf".into(), |v| format!("{v:?}")),
                        hi.map_or("inf".into(), |v| format!("{v:?}"))
                    ),
                },
            ),
            Kind::Choice { type_index, start } => {
                let e = &CHOICES[type_index];
                let items: Vec<String> = e
                    .items
                    .iter()
                    .enumerate()
                    .map(|(i, (n, _))| format!("{} = {n}", i + 1))
                    .collect();
                (
                    format!("Integer code ({})", e.name),
                    start.to_string(),
                    items.join(", "),
                )
            }
            Kind::String { start } => ("String".to_owned(), start.to_owned(), String::new()),
        };
        rows += &format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.name),
            v.causality.as_str(),
            escape(&unit),
            escape(&start),
            escape(&range),
            escape(&v.full_description())
        );
    }
    rows
}
