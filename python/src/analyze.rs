//! `analyze`: `knee analyze` for Python, the library's `lab::analyze`
//! with its hints worded as this package's keywords.

use crate::error::KneeError;
use crate::params::{Params, friction_of, grf_of};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use transfemoral_knee::lab::{self, Analysis, AxesChoice, ParamOverrides, Request, Segments};
use transfemoral_knee::model::{Inputs, Outputs};
use transfemoral_knee::opensim::LengthUnit;
use transfemoral_knee::trial::{FROM_POSE, Filtering, Hint, Leg, Wording};

/// The library's hints as `analyze`'s keywords.
pub(crate) struct Keywords;

impl Wording for Keywords {
    fn hint(&self, hint: &Hint) -> String {
        match *hint {
            Hint::FillGaps { frames } => format!(
                "; pass fill_gaps={frames} to interpolate gaps of up to {frames} frames, or start=/end= to analyse the frames around it"
            ),
            Hint::Window => {
                "; the record begins or ends in the gap: pass start=/end= to leave it out".into()
            }
            Hint::MarkerUnit { unit, metres } => {
                format!(" ({metres:.3} m if the numbers were in {unit}: pass marker_unit=\"{unit}\")")
            }
            Hint::DetectVertical => "; leave out vertical= to detect it".into(),
            Hint::ChooseVertical => "; pass vertical= to choose".into(),
            Hint::ChooseForward => "; pass forward= to choose".into(),
            Hint::HorizontalForward => " (forward=)".into(),
            Hint::GiveForward => {
                "; pass forward= with the axis the subject walks towards (e.g. forward=\"+x\")"
                    .into()
            }
            Hint::OtherAxes => {
                "; name other markers with hip_axis= and knee_axis=, or pass axes=False for the lab's axis".into()
            }
            Hint::NameJointCentres { from_pose } => format!(
                " (name the joint centres with hip=, knee=, ankle={})",
                if from_pose {
                    format!("; {FROM_POSE}")
                } else {
                    String::new()
                }
            ),
            Hint::NoForceLowpass => " (leave out grf_lowpass=)".into(),
            Hint::NoFilter => " (filter=False uses them unfiltered)".into(),
            Hint::GiveForce => ": pass grf=FILE (an OpenSim .mot, with external_loads=FILE.xml), or no_force=True to analyse without force (the torques are then right in swing only)".into(),
            Hint::ForceFile => "; pass grf=FILE.mot".into(),
            Hint::ForcePrefix => ": pass grf_force=PREFIX".into(),
            Hint::ChooseForceSet => " Pass external_loads=FILE.xml or grf_force=PREFIX".into(),
            Hint::EventsFromForce => "; events_from_force=True finds them in the force".into(),
            Hint::BodyMass => "; pass mass=KG or osim=FILE".into(),
            Hint::SubjectSegments => "; pass osim= or mass= for the subject's".into(),
            Hint::SegmentsInstead => "; pass mass=KG (Winter's fractions of the body mass) or the segment values (overrides with m1, r1, I1, m2, r2, I2) instead".into(),
            Hint::StrideNumber { strides: 1 } => "; pass stride=1".into(),
            Hint::StrideNumber { strides } => format!("; pass stride=1 to {strides}"),
            Hint::ReferenceSense => "; pass forward= if the direction is wrong, or the model the reference belongs to as osim= (its coordinate range says which way it turns), or a reference in the model's senses (knee positive in extension, hip in flexion)".into(),
        }
    }
}

/// An option of the wrong kind or value, named by its keyword.
fn refused(keyword: &str, value: &str, expected: &str) -> PyErr {
    KneeError::new_err(format!("{keyword}={value}: {expected}"))
}

fn leg_of(word: &str) -> PyResult<Leg> {
    match word {
        "right" | "r" => Ok(Leg::Right),
        "left" | "l" => Ok(Leg::Left),
        other => Err(refused(
            "leg",
            &format!("{other:?}"),
            "expected \"right\" or \"left\"",
        )),
    }
}

fn unit_of(word: &str) -> PyResult<LengthUnit> {
    match word {
        "mm" => Ok(LengthUnit::Millimetre),
        "cm" => Ok(LengthUnit::Centimetre),
        "m" => Ok(LengthUnit::Metre),
        other => Err(refused(
            "marker_unit",
            &format!("{other:?}"),
            "expected \"mm\", \"cm\" or \"m\"",
        )),
    }
}

/// What a keyword of type `T` takes, in Python's words.
fn kind<T>() -> &'static str {
    let name = std::any::type_name::<T>();
    match name.rsplit("::").next().unwrap_or(name) {
        "f64" => "a number",
        "usize" => "a whole number, 0 or more",
        "bool" => "True or False",
        "String" => "a string",
        "PathBuf" => "a path (str or os.PathLike)",
        _ => "a dict",
    }
}

/// The keyword's value, if given and not None.
fn option<'py, T: FromPyObjectOwned<'py>>(
    options: &Bound<'py, PyDict>,
    keyword: &str,
) -> PyResult<Option<T>> {
    match options.get_item(keyword)? {
        Some(v) if !v.is_none() => Ok(Some(v.extract().map_err(|_| {
            refused(
                keyword,
                &v.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
                &format!("expected {}", kind::<T>()),
            )
        })?)),
        _ => Ok(None),
    }
}

/// `filter=`: "segments", "centres" or "none"; True (the default, the
/// segment angles) or False (none).
fn filtering(value: &Bound<'_, PyAny>) -> PyResult<Filtering> {
    if let Ok(on) = value.extract::<bool>() {
        return Ok(if on {
            Filtering::default()
        } else {
            Filtering::None
        });
    }
    let word = value.extract::<String>().ok();
    match word.as_deref() {
        Some("segments") => Ok(Filtering::SegmentAngles),
        Some("centres") => Ok(Filtering::JointCentres),
        Some("none") => Ok(Filtering::None),
        _ => Err(refused(
            "filter",
            &value.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
            "expected \"segments\", \"centres\" or \"none\" (or True, False)",
        )),
    }
}

/// The keywords of `transfemoral_knee.analyze`, every one optional.
const KEYWORDS: &[&str] = &[
    "leg",
    "hip",
    "knee",
    "ankle",
    "hip_axis",
    "knee_axis",
    "axes",
    "marker_unit",
    "grf",
    "external_loads",
    "grf_force",
    "osim",
    "mass",
    "overrides",
    "beta2",
    "compare",
    "events_from_force",
    "no_force",
    "stride",
    "per_kg",
    "vertical",
    "forward",
    "fill_gaps",
    "filter",
    "grf_lowpass",
    "force_threshold",
    "start",
    "end",
];

/// The request of `options` (keyword → value) for the marker file.
fn request(markers: PathBuf, options: &Bound<'_, PyDict>) -> PyResult<Request> {
    for key in options.keys() {
        let key: String = key.extract()?;
        if !KEYWORDS.contains(&key.as_str()) {
            return Err(KneeError::new_err(format!(
                "analyze: no keyword {key}; the keywords are {}",
                KEYWORDS.join(", ")
            )));
        }
    }
    let mut r = Request::new(markers);
    if let Some(leg) = option::<String>(options, "leg")? {
        r.leg = leg_of(&leg)?;
    }
    r.hip = option(options, "hip")?;
    r.knee = option(options, "knee")?;
    r.ankle = option(options, "ankle")?;
    let hip_axis: Option<String> = option(options, "hip_axis")?;
    let knee_axis: Option<String> = option(options, "knee_axis")?;
    r.axes = match (option::<bool>(options, "axes")?, hip_axis, knee_axis) {
        (Some(false), None, None) => AxesChoice::Lab,
        (Some(false), ..) => {
            return Err(KneeError::new_err(
                "axes=False takes the lab's axis: leave out hip_axis= and knee_axis=, or pass axes=True",
            ));
        }
        (_, Some(hip), Some(knee)) => AxesChoice::Named { hip, knee },
        (_, None, None) => AxesChoice::ByConvention,
        _ => {
            return Err(KneeError::new_err(
                "pass both hip_axis= and knee_axis= (or neither)",
            ));
        }
    };
    if let Some(unit) = option::<String>(options, "marker_unit")? {
        r.marker_unit = Some(unit_of(&unit)?);
    }
    r.grf = option(options, "grf")?;
    r.external_loads = option(options, "external_loads")?;
    r.grf_force = option(options, "grf_force")?;
    r.segments = match (
        option::<PathBuf>(options, "osim")?,
        option::<f64>(options, "mass")?,
    ) {
        (Some(_), Some(_)) => {
            return Err(KneeError::new_err(
                "osim= and mass= both give the segments: pass one",
            ));
        }
        (Some(path), None) => Segments::Osim(path),
        (None, Some(kg)) => Segments::BodyMass(kg),
        (None, None) => Segments::FromTrial,
    };
    if let Some(overrides) = option::<Bound<'_, PyDict>>(options, "overrides")? {
        r.overrides = param_overrides(&overrides)?;
    }
    if let Some(beta2) = option(options, "beta2")? {
        r.beta2 = beta2;
    }
    r.compare = option(options, "compare")?;
    r.events_from_force = option(options, "events_from_force")?.unwrap_or(false);
    r.require_force = !option(options, "no_force")?.unwrap_or(false);
    if let Some(stride) = option(options, "stride")? {
        r.stride = stride;
    }
    r.per_kg = option(options, "per_kg")?.unwrap_or(false);
    for (keyword, axis) in [
        ("vertical", &mut r.trial.up),
        ("forward", &mut r.trial.forward),
    ] {
        if let Some(word) = option::<String>(options, keyword)? {
            *axis = Some(
                word.parse()
                    .map_err(|e: String| refused(keyword, &format!("{word:?}"), &e))?,
            );
        }
    }
    if let Some(frames) = option(options, "fill_gaps")? {
        r.trial.fill_gaps = frames;
    }
    if let Some(value) = options.get_item("filter")?.filter(|v| !v.is_none()) {
        r.trial.filter = filtering(&value)?;
    }
    r.trial.grf_lowpass = option(options, "grf_lowpass")?;
    if let Some(threshold) = option(options, "force_threshold")? {
        r.trial.force_threshold = threshold;
    }
    r.trial.start = option(options, "start")?;
    r.trial.end = option(options, "end")?;
    Ok(r)
}

/// The parameters given one by one (the keywords of `Params`).
fn param_overrides(values: &Bound<'_, PyDict>) -> PyResult<ParamOverrides> {
    let mut o = ParamOverrides::default();
    for (key, value) in values.iter() {
        let key: String = key.extract()?;
        let number = || -> PyResult<Option<f64>> {
            value.extract::<f64>().map(Some).map_err(|_| {
                refused(
                    &format!("overrides[{key:?}]"),
                    &value.repr().map_or_else(|_| "?".into(), |r| r.to_string()),
                    "a number is expected",
                )
            })
        };
        match key.as_str() {
            "m1" => o.m1 = number()?,
            "r1" => o.r1 = number()?,
            "I1" => o.i1 = number()?,
            "L1" => o.l1 = number()?,
            "m2" => o.m2 = number()?,
            "r2" => o.r2 = number()?,
            "I2" => o.i2 = number()?,
            "L2" => o.l2 = number()?,
            "g" => o.g = number()?,
            "beta1" => o.beta1 = number()?,
            "friction_model" => o.friction_model = Some(friction_of(&value.extract::<String>()?)?),
            "grf_point" => o.grf_point = Some(grf_of(&value.extract::<String>()?)?),
            other => {
                return Err(KneeError::new_err(format!(
                    "overrides: no parameter {other}; the parameters are m1, r1, I1, L1, m2, r2, I2, L2, g, beta1, friction_model, grf_point"
                )));
            }
        }
    }
    Ok(o)
}

/// Columns of f64 as a dict of numpy arrays.
fn columns<'py>(
    py: Python<'py>,
    columns: impl IntoIterator<Item = (String, Vec<f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in columns {
        d.set_item(name, values.into_pyarray(py))?;
    }
    Ok(d)
}

/// Rows of `N` values as `N` columns, each row's array taken once.
fn transposed<const N: usize>(rows: impl Iterator<Item = [f64; N]>) -> [Vec<f64>; N] {
    let mut columns: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
    for row in rows {
        for (column, value) in columns.iter_mut().zip(row) {
            column.push(value);
        }
    }
    columns
}

/// The per-frame tables: inputs.csv's and torques.csv's columns.
fn frames<'py>(
    py: Python<'py>,
    a: &Analysis,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let time = ("time".to_string(), a.trial.kinematics.time.clone());
    let named = |names: &[&'static str], values: Vec<Vec<f64>>| -> Vec<(String, Vec<f64>)> {
        std::iter::once(time.clone())
            .chain(names.iter().map(|n| n.to_string()).zip(values))
            .collect()
    };
    let inputs = transposed(a.inputs.iter().map(Inputs::to_array));
    let outputs = transposed(a.outputs.iter().map(Outputs::to_array));
    Ok((
        columns(py, named(&Inputs::NAMES, inputs.into()))?,
        columns(py, named(&Outputs::NAMES, outputs.into()))?,
    ))
}

/// stride.csv's columns, or None.
fn stride<'py>(py: Python<'py>, a: &Analysis) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some(t) = &a.stride_table else {
        return Ok(None);
    };
    let per = if t.per_kg { "_per_kg" } else { "" };
    let mut c = vec![
        ("percent".to_string(), (0..=100).map(f64::from).collect()),
        (format!("knee_torque{per}"), t.knee_torque.clone()),
        (format!("hip_torque{per}"), t.hip_torque.clone()),
        ("knee_flexion_deg".into(), t.knee_flexion_deg.clone()),
        ("F1".into(), t.f1.clone()),
        ("F2".into(), t.f2.clone()),
    ];
    if let Some((knee, hip)) = &t.reference {
        c.push((format!("opensim_knee_moment{per}"), knee.clone()));
        c.push((format!("opensim_hip_moment{per}"), hip.clone()));
    }
    Ok(Some(columns(py, c)?))
}

/// analyze(markers, options): `knee analyze` on a trial's files, `options`
/// its keywords (see `transfemoral_knee.analyze`). Returns a dict: inputs
/// and torques (inputs.csv's and torques.csv's columns), stride
/// (stride.csv's, or None), summary_json (summary.json's text), params,
/// notes and reference (OpenSim's knee and hip moments at the frames in
/// the model's senses, NaN where it has none, or None).
#[pyfunction]
pub(crate) fn analyze<'py>(
    py: Python<'py>,
    markers: PathBuf,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let request = request(markers, options)?;
    let analysis = py
        .detach(|| lab::analyze(&request))
        .map_err(|e| KneeError::new_err(e.worded(&Keywords)))?;
    let summary = analysis.summary(&Keywords);
    let d = PyDict::new(py);
    let (inputs, torques) = frames(py, &analysis)?;
    d.set_item("inputs", inputs)?;
    d.set_item("torques", torques)?;
    d.set_item("stride", stride(py, &analysis)?)?;
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| KneeError::new_err(format!("summary: {e}")))?;
    d.set_item("summary_json", json)?;
    d.set_item(
        "params",
        Params {
            inner: analysis.params,
        },
    )?;
    d.set_item("notes", summary.notes)?;
    let reference = match &analysis.reference {
        Some(r) => {
            let values = |v: &[Option<f64>]| v.iter().map(|x| x.unwrap_or(f64::NAN)).collect();
            let c = columns(
                py,
                [
                    ("time".to_string(), analysis.trial.kinematics.time.clone()),
                    ("knee".to_string(), values(&r.knee)),
                    ("hip".to_string(), values(&r.hip)),
                ],
            )?;
            c.set_item("file", r.file.display().to_string())?;
            Some(c)
        }
        None => None,
    };
    d.set_item("reference", reference)?;
    Ok(d)
}
