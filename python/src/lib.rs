//! `transfemoral_knee._native`: the library's knee model and readers for
//! Python, behind the pure-Python face of `python/transfemoral_knee/`
//! (which takes DataFrames apart into columns and puts the results back in
//! the caller's kind). The same engine as the CLI and the FMU: evaluation
//! is `Coefficients::evaluate`, row by row, exactly as `knee evaluate`.
//!
//! Columns come in as numpy arrays and are read where they lie (a
//! contiguous float64 array is not copied); the evaluation runs with the
//! GIL released; the outputs are new arrays handed to numpy without a
//! copy. Errors are `KneeError` (a `ValueError`) with the library's
//! message: the file, the column or the row, the value and what to pass.
//! No `unsafe` here: pyo3 and rust-numpy own the boundary.

#![forbid(unsafe_code)]

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::path::PathBuf;
use transfemoral_knee::c3d::C3dFile;
use transfemoral_knee::forceplate::{self, PlateOptions};
use transfemoral_knee::model::{
    DEFAULT_BETA2, FrictionModel, GrfPoint, Inputs, Outputs, Params as ModelParams,
};
use transfemoral_knee::opensim::{LengthUnit, Storage, TrcFile};
use transfemoral_knee::osim::OsimModel;

pyo3::create_exception!(
    transfemoral_knee,
    KneeError,
    PyValueError,
    "An error of the transfemoral-knee library: its message names the file, the column, variable or row, the value, the reason and what to pass instead."
);

/// The library's error as a `KneeError`, its causes joined.
fn knee_error(e: &dyn std::error::Error) -> PyErr {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        source = cause.source();
    }
    KneeError::new_err(message)
}

/// The segment parameters under their paper symbols, in the order of the
/// constructor's keywords.
const FIELDS: [&str; 10] = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"];

fn field<'a>(p: &'a mut ModelParams, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "m1" => &mut p.m1,
        "r1" => &mut p.r1,
        "I1" => &mut p.i1,
        "L1" => &mut p.l1,
        "m2" => &mut p.m2,
        "r2" => &mut p.r2,
        "I2" => &mut p.i2,
        "L2" => &mut p.l2,
        "g" => &mut p.g,
        "beta1" => &mut p.beta1,
        _ => return None,
    })
}

fn friction_word(f: FrictionModel) -> &'static str {
    match f {
        FrictionModel::PaperAbsolute => "paper",
        FrictionModel::RelativeKnee => "relative",
    }
}

fn friction_of(word: &str) -> PyResult<FrictionModel> {
    match word {
        "paper" => Ok(FrictionModel::PaperAbsolute),
        "relative" => Ok(FrictionModel::RelativeKnee),
        other => Err(KneeError::new_err(format!(
            "friction_model = {other:?}: expected \"paper\" (beta2 * omega2, the paper's) or \"relative\" (beta2 * (omega2 - omega1), a knee damper)"
        ))),
    }
}

fn grf_word(g: GrfPoint) -> &'static str {
    match g {
        GrfPoint::FootPoint => "foot_point",
        GrfPoint::Given => "inputs",
    }
}

fn grf_of(word: &str) -> PyResult<GrfPoint> {
    match word {
        "foot_point" => Ok(GrfPoint::FootPoint),
        "inputs" => Ok(GrfPoint::Given),
        other => Err(KneeError::new_err(format!(
            "grf_point = {other:?}: expected \"foot_point\" (L2 along the shank, the paper's) or \"inputs\" (the cop_dx, cop_dy columns: from the knee to where the force acts)"
        ))),
    }
}

/// The model's parameters (MODEL.md §5; the paper's Table 1 by default):
/// masses in kg, lengths in m, inertias about the centre of mass in
/// kg·m², g in m/s², the hip's friction β1 in N·m·s/rad, the friction
/// model of β2 and where the ground reaction force acts.
#[pyclass(module = "transfemoral_knee", name = "Params", eq, frozen)]
#[derive(Clone, PartialEq)]
struct Params {
    inner: ModelParams,
}

impl Params {
    fn set(&mut self, name: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        match name {
            "friction_model" => {
                self.inner.friction_model = friction_of(&value.extract::<String>()?)?
            }
            "grf_point" => self.inner.grf_point = grf_of(&value.extract::<String>()?)?,
            _ => {
                let slot = field(&mut self.inner, name).ok_or_else(|| {
                    PyTypeError::new_err(format!(
                        "Params has no parameter {name:?}; the parameters are {}, friction_model and grf_point",
                        FIELDS.join(", ")
                    ))
                })?;
                *slot = value.extract::<f64>()?;
            }
        }
        Ok(())
    }
}

#[pymethods]
impl Params {
    /// Params(**values): the paper's defaults, with any of m1, r1, I1, L1,
    /// m2, r2, I2, L2, g, beta1, friction_model ("paper" or "relative")
    /// and grf_point ("foot_point" or "inputs") given.
    #[new]
    #[pyo3(signature = (**values))]
    fn new(values: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = Params {
            inner: ModelParams::default(),
        };
        if let Some(values) = values {
            for (key, value) in values.iter() {
                p.set(&key.extract::<String>()?, &value)?;
            }
        }
        Ok(p)
    }

    /// Winter's segment fractions of a body mass (kg) with the thigh and
    /// shank lengths L1, L2 (m).
    #[staticmethod]
    fn from_mass(mass: f64, l1: f64, l2: f64) -> PyResult<Self> {
        if !(mass.is_finite() && (10.0..=300.0).contains(&mass)) {
            return Err(KneeError::new_err(format!(
                "mass = {mass}: a body mass in kg between 10 and 300 is expected"
            )));
        }
        Ok(Params {
            inner: ModelParams::from_body_mass(mass, l1, l2),
        })
    }

    /// One leg's segments of an OpenSim model (.osim): the thigh, and the
    /// shank with the foot, as `knee analyze --osim` reads them; L1 and L2
    /// the model's joint-centre distances. leg: "right" or "left".
    #[staticmethod]
    #[pyo3(signature = (path, leg = "right"))]
    fn from_osim(path: PathBuf, leg: &str) -> PyResult<Self> {
        let s = read_leg(&path, leg)?;
        Ok(Params {
            inner: ModelParams {
                m1: s.m1,
                r1: s.r1,
                i1: s.i1,
                l1: s.l1,
                m2: s.m2,
                r2: s.r2,
                i2: s.i2,
                l2: s.l2,
                ..ModelParams::default()
            },
        })
    }

    /// Raises KneeError when a value is out of the model's range.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(|e| knee_error(&e))
    }

    /// The parameters as a dict (the constructor's keywords).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let mut p = self.inner;
        for name in FIELDS {
            d.set_item(name, *field(&mut p, name).expect("a field"))?;
        }
        d.set_item("friction_model", friction_word(p.friction_model))?;
        d.set_item("grf_point", grf_word(p.grf_point))?;
        Ok(d)
    }

    /// A copy with the given values changed.
    #[pyo3(signature = (**values))]
    fn replace(&self, values: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut p = self.clone();
        if let Some(values) = values {
            for (key, value) in values.iter() {
                p.set(&key.extract::<String>()?, &value)?;
            }
        }
        Ok(p)
    }

    // The segment parameters, read-only under their paper symbols (a
    // changed copy: `replace`).
    #[getter("m1")]
    fn get_m1(&self) -> f64 {
        self.inner.m1
    }

    #[getter("r1")]
    fn get_r1(&self) -> f64 {
        self.inner.r1
    }

    #[getter("I1")]
    fn get_i1(&self) -> f64 {
        self.inner.i1
    }

    #[getter("L1")]
    fn get_l1(&self) -> f64 {
        self.inner.l1
    }

    #[getter("m2")]
    fn get_m2(&self) -> f64 {
        self.inner.m2
    }

    #[getter("r2")]
    fn get_r2(&self) -> f64 {
        self.inner.r2
    }

    #[getter("I2")]
    fn get_i2(&self) -> f64 {
        self.inner.i2
    }

    #[getter("L2")]
    fn get_l2(&self) -> f64 {
        self.inner.l2
    }

    #[getter("g")]
    fn get_g(&self) -> f64 {
        self.inner.g
    }

    #[getter("beta1")]
    fn get_beta1(&self) -> f64 {
        self.inner.beta1
    }

    #[getter]
    fn friction_model(&self) -> &'static str {
        friction_word(self.inner.friction_model)
    }

    #[getter]
    fn grf_point(&self) -> &'static str {
        grf_word(self.inner.grf_point)
    }

    /// Pickling: the class and its keywords.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let values = slf.borrow().to_dict(py)?;
        let rebuild = py
            .import("transfemoral_knee")?
            .getattr("_params_from_dict")?;
        PyTuple::new(
            py,
            [
                rebuild.unbind(),
                PyTuple::new(py, [values])?.into_any().unbind(),
            ],
        )
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "Params(m1={:?}, r1={:?}, I1={:?}, L1={:?}, m2={:?}, r2={:?}, I2={:?}, L2={:?}, g={:?}, beta1={:?}, friction_model={:?}, grf_point={:?})",
            p.m1,
            p.r1,
            p.i1,
            p.l1,
            p.m2,
            p.r2,
            p.i2,
            p.l2,
            p.g,
            p.beta1,
            friction_word(p.friction_model),
            grf_word(p.grf_point)
        )
    }
}

/// The inputs of `knee evaluate` in `Inputs::NAMES` order; those without
/// a default are required.
fn default_of(name: &str) -> Option<f64> {
    match name {
        "beta2" => Some(DEFAULT_BETA2),
        "F1" | "F2" | "cop_dx" | "cop_dy" => Some(0.0),
        _ => None,
    }
}

/// evaluate_columns(params, columns, rows): the model on every row.
/// `columns` maps input names to 1-D float64 arrays of `rows` values or to
/// one float for every row; beta2 (0.3), F1, F2, cop_dx and cop_dy (0) may
/// be left out. Returns a dict of the outputs (`Outputs::NAMES`).
#[pyfunction]
fn evaluate_columns<'py>(
    py: Python<'py>,
    params: PyRef<'_, Params>,
    columns: &Bound<'py, PyDict>,
    rows: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params.inner;
    p.validate().map_err(|e| knee_error(&e))?;
    let mut arrays: Vec<Option<PyReadonlyArray1<'py, f64>>> = Vec::new();
    let mut values = [0.0; Inputs::COUNT];
    for (k, name) in Inputs::NAMES.iter().enumerate() {
        match columns.get_item(name)? {
            Some(v) if v.extract::<f64>().is_ok() && !v.hasattr("shape")? => {
                values[k] = v.extract()?;
                arrays.push(None);
            }
            Some(v) => {
                let a: PyReadonlyArray1<'py, f64> = v.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "column {name}: a 1-D float64 array or one number is expected"
                    ))
                })?;
                if a.len() != rows {
                    return Err(KneeError::new_err(format!(
                        "column {name} has {} values where the other columns have {rows}; pass columns of one length",
                        a.len()
                    )));
                }
                arrays.push(Some(a));
            }
            None => match default_of(name) {
                Some(v) => {
                    values[k] = v;
                    arrays.push(None);
                }
                None => {
                    return Err(KneeError::new_err(format!(
                        "no column {name}; the inputs are {} (beta2, F1, F2, cop_dx, cop_dy optional)",
                        Inputs::NAMES.join(", ")
                    )));
                }
            },
        }
    }
    // Contiguous arrays are read where they lie; others are copied once.
    let owned: Vec<Option<Vec<f64>>> = arrays
        .iter()
        .map(|a| {
            a.as_ref()
                .and_then(|a| a.as_slice().is_err().then(|| a.as_array().to_vec()))
        })
        .collect();
    // One row: the values given once, then each column's value over them.
    let columns: Vec<(usize, &[f64])> = (0..Inputs::COUNT)
        .filter_map(|k| match (&arrays[k], &owned[k]) {
            (_, Some(v)) => Some((k, v.as_slice())),
            (Some(a), None) => Some((k, a.as_slice().expect("contiguous"))),
            (None, _) => None,
        })
        .collect();
    let coefficients = p.coefficients();
    let result = py.detach(|| {
        let mut out: Vec<Vec<f64>> = (0..Outputs::COUNT).map(|_| vec![0.0; rows]).collect();
        for i in 0..rows {
            let mut x = values;
            for &(k, column) in &columns {
                x[k] = column[i];
            }
            let o = coefficients
                .evaluate(&Inputs::from_array(x))
                .map_err(|e| (i, e))?;
            for (column, v) in out.iter_mut().zip(o.to_array()) {
                column[i] = v;
            }
        }
        Ok(out)
    });
    let out = result.map_err(|(i, e): (usize, _)| KneeError::new_err(format!("row {i}: {e}")))?;
    let d = PyDict::new(py);
    for (name, column) in Outputs::NAMES.iter().zip(out) {
        d.set_item(name, column.into_pyarray(py))?;
    }
    Ok(d)
}

/// (n, 3) float64 from rows of three.
fn rows3<'py>(py: Python<'py>, v: impl ExactSizeIterator<Item = [f64; 3]>) -> Bound<'py, PyAny> {
    let n = v.len();
    let flat: Vec<f64> = v.flat_map(|r| r.into_iter()).collect();
    Array2::from_shape_vec((n, 3), flat)
        .expect("three per row")
        .into_pyarray(py)
        .into_any()
}

/// read_trc(path): a marker file as OpenSim reads it. Returns a dict:
/// data_rate (Hz), unit (the file's), frames, time (s) and markers, each
/// an (n, 3) array in metres (NaN where the file has no value).
#[pyfunction]
fn read_trc<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let trc = py
        .detach(|| TrcFile::read(&path))
        .map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("data_rate", trc.data_rate)?;
    d.set_item(
        "unit",
        match trc.unit {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Centimetre => "cm",
            LengthUnit::Metre => "m",
        },
    )?;
    d.set_item("frames", trc.frames.clone().into_pyarray(py))?;
    d.set_item("time", trc.time.clone().into_pyarray(py))?;
    let markers = PyDict::new(py);
    for (m, name) in trc.markers.iter().enumerate() {
        markers.set_item(name, rows3(py, trc.coordinates.iter().map(|row| row[m])))?;
    }
    d.set_item("markers", markers)?;
    Ok(d)
}

/// read_storage(path): an OpenSim storage file (.mot, .sto). Returns a
/// dict: name, in_degrees (angles in degrees, as the file says) and
/// columns (label → array, the first "time").
#[pyfunction]
fn read_storage<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let s = py
        .detach(|| Storage::read(&path))
        .map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("name", &s.name)?;
    d.set_item("in_degrees", s.in_degrees)?;
    let columns = PyDict::new(py);
    for (j, label) in s.labels.iter().enumerate() {
        let column: Vec<f64> = s.rows.iter().map(|r| r[j]).collect();
        columns.set_item(label, column.into_pyarray(py))?;
    }
    d.set_item("columns", columns)?;
    Ok(d)
}

/// read_c3d(path, threshold=20.0, lowpass=None): a C3D file (Intel, DEC,
/// SGI). Returns a dict: point_rate (Hz), first_frame, point_unit (the
/// file's POINT:UNITS), point_labels and points ((frames, points, 3) in
/// metres, NaN where the file marks the sample invalid), analog_rate (Hz),
/// analog_labels, analog ((channels, samples), each in its unit of
/// analog_units), events (dicts of
/// label, context, time in s) and plates (dicts of number, time in s,
/// force in N and cop in m as (n, 3) arrays in lab axes, free_moment in
/// N·m, normal): the centre of pressure where the plate carries at least
/// `threshold` N, the channels low-passed at `lowpass` Hz if given.
#[pyfunction]
#[pyo3(signature = (path, threshold = 20.0, lowpass = None))]
fn read_c3d<'py>(
    py: Python<'py>,
    path: PathBuf,
    threshold: f64,
    lowpass: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let options = PlateOptions { threshold, lowpass };
    let (c3d, records) = py
        .detach(|| {
            let c3d = C3dFile::read(&path)?;
            let records = forceplate::plates(&c3d)?
                .iter()
                .map(|plate| forceplate::record(&c3d, plate, &options))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((c3d, records))
        })
        .map_err(|e: transfemoral_knee::c3d::C3dError| knee_error(&e))?;
    let metres = c3d.point_metres().map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    d.set_item("point_rate", c3d.point_rate)?;
    d.set_item("first_frame", c3d.first_frame)?;
    d.set_item("point_unit", &c3d.point_unit)?;
    // Arrays with their label lists, not dicts: a file may repeat a label
    // (or leave some empty).
    let (frames, count) = (c3d.points.len(), c3d.point_labels.len());
    let flat: Vec<f64> = c3d
        .points
        .iter()
        .flat_map(|frame| frame.iter().flat_map(|p| p.map(|v| v * metres)))
        .collect();
    let points = numpy::ndarray::Array3::from_shape_vec((frames, count, 3), flat)
        .expect("three per point")
        .into_pyarray(py);
    d.set_item("point_labels", c3d.point_labels.clone())?;
    d.set_item("points", points)?;
    d.set_item("analog_rate", c3d.analog_rate)?;
    let samples = c3d.analog.first().map_or(0, Vec::len);
    let flat: Vec<f64> = c3d.analog.iter().flatten().copied().collect();
    let analog = Array2::from_shape_vec((c3d.analog.len(), samples), flat)
        .expect("channels of one length")
        .into_pyarray(py);
    d.set_item("analog_labels", c3d.analog_labels.clone())?;
    d.set_item("analog", analog)?;
    d.set_item("analog_units", c3d.analog_units.clone())?;
    let events = PyList::empty(py);
    for e in &c3d.events {
        let event = PyDict::new(py);
        event.set_item("label", &e.label)?;
        event.set_item("context", &e.context)?;
        event.set_item("time", e.time)?;
        events.append(event)?;
    }
    d.set_item("events", events)?;
    let plates = PyList::empty(py);
    for r in records {
        let plate = PyDict::new(py);
        plate.set_item("number", r.number)?;
        plate.set_item("time", r.time.into_pyarray(py))?;
        plate.set_item("force", rows3(py, r.force.into_iter()))?;
        plate.set_item("cop", rows3(py, r.cop.into_iter()))?;
        plate.set_item("free_moment", r.free_moment.into_pyarray(py))?;
        plate.set_item("normal", r.normal.to_vec())?;
        plates.append(plate)?;
    }
    d.set_item("plates", plates)?;
    Ok(d)
}

fn read_leg(path: &std::path::Path, leg: &str) -> PyResult<transfemoral_knee::osim::LegSegments> {
    let suffix = match leg {
        "right" | "r" => "r",
        "left" | "l" => "l",
        other => {
            return Err(KneeError::new_err(format!(
                "leg = {other:?}: expected \"right\" or \"left\""
            )));
        }
    };
    let instead = |e: &dyn std::error::Error| {
        let message = knee_error(e).to_string();
        KneeError::new_err(format!(
            "{}; pass Params.from_mass(kg, L1, L2) (Winter's fractions of the body mass) or the segment values (Params(m1=…, r1=…, I1=…, m2=…, r2=…, I2=…)) instead",
            message.trim_start_matches("KneeError: ")
        ))
    };
    let model = OsimModel::read(path).map_err(|e| instead(&e))?;
    model.leg(suffix).map_err(|e| instead(&e))
}

/// read_osim_segments(path, leg="right"): one leg's planar segments of an
/// OpenSim model, as `knee analyze --osim` reads them: m1, m2 (kg), r1,
/// r2, L1, L2 (m), I1, I2 (kg·m², about the centre of mass, sagittal) and
/// the model's body_mass (kg).
#[pyfunction]
#[pyo3(signature = (path, leg = "right"))]
fn read_osim_segments<'py>(
    py: Python<'py>,
    path: PathBuf,
    leg: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = read_leg(&path, leg)?;
    let d = PyDict::new(py);
    for (name, v) in [
        ("m1", s.m1),
        ("r1", s.r1),
        ("I1", s.i1),
        ("L1", s.l1),
        ("m2", s.m2),
        ("r2", s.r2),
        ("I2", s.i2),
        ("L2", s.l2),
        ("body_mass", s.body_mass),
    ] {
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The figures of a swing as a dict (times after toe-off in s, angles in
/// degrees of knee flexion).
fn swing_figures<'py>(
    py: Python<'py>,
    f: &transfemoral_knee::swing::SwingFigures,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("peak_flexion_deg", f.peak_flexion.to_degrees())?;
    d.set_item("peak_time_s", f.peak_time)?;
    d.set_item(
        "flexion_at_heel_strike_deg",
        f.flexion_at_heel_strike.to_degrees(),
    )?;
    d.set_item("full_extension_time_s", f.full_extension_time)?;
    Ok(d)
}

/// simulate_swing(params, beta2, stiffness, rest_flexion, kinematics=None,
/// toe_off=None, heel_strike=None, torque=None): the passive swing of
/// `knee swing` (docs/forward-dynamics.md). The shank let go at toe-off
/// with the record's state and swung to heel strike under the recorded
/// thigh, the knee's damper β2 (in params' friction model), spring and
/// stops; `torque` (one value per swing sample, N·m) drives the knee.
/// Without `kinematics`: Winter's record and its detected events; with it:
/// a mapping of the kinematics columns (time, theta1 … hip_ay) and the
/// toe-off and heel-strike times (s). Returns a dict: time (s after
/// toe-off) and flexion (deg) on the integrator's output grid, figures
/// and recorded (peak flexion, its time, the flexion at heel strike, the
/// time of full extension), rmse_deg and max_error_deg against the record.
#[pyfunction]
#[pyo3(signature = (params, beta2, stiffness, rest_flexion, kinematics = None, toe_off = None, heel_strike = None, torque = None))]
#[allow(clippy::too_many_arguments)] // the Python function's keywords
fn simulate_swing<'py>(
    py: Python<'py>,
    params: PyRef<'_, Params>,
    beta2: f64,
    stiffness: f64,
    rest_flexion: f64,
    kinematics: Option<&Bound<'py, PyDict>>,
    toe_off: Option<f64>,
    heel_strike: Option<f64>,
    torque: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    use transfemoral_knee::gait::{KINEMATICS_COLUMNS, Kinematics};
    use transfemoral_knee::model::KneeJoint;
    use transfemoral_knee::study::Study;
    use transfemoral_knee::swing::{self, SwingRecord};
    let p = params.inner;
    let record = match kinematics {
        None => {
            let study = Study::winter(p).map_err(|e| knee_error(&e))?;
            SwingRecord::from_events(study.kinematics, &study.events, "Winter's Table A.1")
                .map_err(|e| knee_error(&e))?
        }
        Some(columns) => {
            let mut values: Vec<Vec<f64>> = Vec::new();
            for name in KINEMATICS_COLUMNS {
                let column = columns.get_item(name)?.ok_or_else(|| {
                    KneeError::new_err(format!(
                        "kinematics: no column {name}; the columns are {}",
                        KINEMATICS_COLUMNS.join(", ")
                    ))
                })?;
                let a: PyReadonlyArray1<'py, f64> = column.extract()?;
                values.push(a.as_array().to_vec());
            }
            let [
                time,
                theta1,
                theta2,
                omega1,
                omega2,
                alpha1,
                alpha2,
                hip_ax,
                hip_ay,
            ]: [Vec<f64>; 9] = values.try_into().expect("nine columns");
            let k = Kinematics {
                time,
                theta1,
                theta2,
                omega1,
                omega2,
                alpha1,
                alpha2,
                hip_ax,
                hip_ay,
            };
            let n = k.time.len();
            for (name, column) in KINEMATICS_COLUMNS.iter().zip([
                &k.time, &k.theta1, &k.theta2, &k.omega1, &k.omega2, &k.alpha1, &k.alpha2,
                &k.hip_ax, &k.hip_ay,
            ]) {
                if column.len() != n {
                    return Err(KneeError::new_err(format!(
                        "kinematics: column {name} has {} values where time has {n}; pass columns of one length",
                        column.len()
                    )));
                }
            }
            let (Some(toe_off), Some(heel_strike)) = (toe_off, heel_strike) else {
                return Err(KneeError::new_err(
                    "kinematics given without toe_off and heel_strike: pass the swing's toe-off and heel-strike times, s",
                ));
            };
            SwingRecord::from_times(k, toe_off, heel_strike, "kinematics")
                .map_err(|e| knee_error(&e))?
        }
    };
    let knee = KneeJoint {
        beta2,
        stiffness,
        rest_flexion,
        ..KneeJoint::default()
    };
    let torque: Option<Vec<f64>> = torque.map(|t| t.as_array().to_vec());
    let s = py
        .detach(|| swing::simulate(&p, &record, knee, torque.as_deref()))
        .map_err(|e| knee_error(&e))?;
    let d = PyDict::new(py);
    let (time, flexion): (Vec<f64>, Vec<f64>) = s
        .trajectory
        .iter()
        .map(|&(t, phi)| (t, phi.to_degrees()))
        .unzip();
    d.set_item("time", time.into_pyarray(py))?;
    d.set_item("flexion", flexion.into_pyarray(py))?;
    d.set_item("figures", swing_figures(py, &s.figures)?)?;
    d.set_item(
        "recorded",
        swing_figures(py, &swing::SwingFigures::of_record(&record))?,
    )?;
    d.set_item("rmse_deg", s.rmse.to_degrees())?;
    d.set_item("max_error_deg", s.max_error.to_degrees())?;
    Ok(d)
}

/// The output names in order, and the input names.
#[pyfunction]
fn names<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        [
            PyTuple::new(py, Inputs::NAMES)?.into_any(),
            PyTuple::new(py, Outputs::NAMES)?.into_any(),
        ],
    )
}

/// The Rust batch floor of the benchmark: `Params::evaluate_all` over the
/// same columns as `evaluate_columns`, timed inside Rust, in seconds (the
/// library's own batch evaluation, without Python).
#[pyfunction]
fn batch_floor_seconds(
    py: Python<'_>,
    params: PyRef<'_, Params>,
    columns: &Bound<'_, PyDict>,
    rows: usize,
) -> PyResult<f64> {
    let mut base = [0.0; Inputs::COUNT];
    for (k, name) in Inputs::NAMES.iter().enumerate() {
        base[k] = default_of(name).unwrap_or(0.0);
    }
    let mut inputs = vec![base; rows];
    for (k, name) in Inputs::NAMES.iter().enumerate() {
        if let Some(v) = columns.get_item(name)? {
            let a: PyReadonlyArray1<'_, f64> = v.extract()?;
            for (x, &value) in inputs.iter_mut().zip(a.as_array().iter()) {
                x[k] = value;
            }
        }
    }
    let inputs: Vec<Inputs> = inputs.into_iter().map(Inputs::from_array).collect();
    let p = params.inner;
    py.detach(|| {
        let start = std::time::Instant::now();
        let out = p.evaluate_all(&inputs);
        let seconds = start.elapsed().as_secs_f64();
        std::hint::black_box(&out);
        out.map(|_| seconds)
            .map_err(|(i, e)| KneeError::new_err(format!("row {i}: {e}")))
    })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Params>()?;
    m.add("KneeError", m.py().get_type::<KneeError>())?;
    m.add_function(wrap_pyfunction!(evaluate_columns, m)?)?;
    m.add_function(wrap_pyfunction!(read_trc, m)?)?;
    m.add_function(wrap_pyfunction!(read_storage, m)?)?;
    m.add_function(wrap_pyfunction!(read_c3d, m)?)?;
    m.add_function(wrap_pyfunction!(read_osim_segments, m)?)?;
    m.add_function(wrap_pyfunction!(names, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_swing, m)?)?;
    m.add_function(wrap_pyfunction!(batch_floor_seconds, m)?)?;
    Ok(())
}
