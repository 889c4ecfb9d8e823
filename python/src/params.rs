//! `Params`: the model's parameters for Python, under the paper's symbols.

use crate::error::{KneeError, knee_error};
use crate::readers::read_leg;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;
use transfemoral_knee::model::{FrictionModel, GrfPoint, Params as ModelParams};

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

pub(crate) fn friction_of(word: &str) -> PyResult<FrictionModel> {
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

pub(crate) fn grf_of(word: &str) -> PyResult<GrfPoint> {
    match word {
        "foot_point" => Ok(GrfPoint::FootPoint),
        "inputs" => Ok(GrfPoint::Given),
        other => Err(KneeError::new_err(format!(
            "grf_point = {other:?}: expected \"foot_point\" (L2 along the shank, the paper's) or \"inputs\" (the cop_dx, cop_dy columns: from the knee to where the force acts)"
        ))),
    }
}

/// The model's parameters (docs/model.md §5; the paper's Table 1 by default):
/// masses in kg, lengths in m, inertias about the centre of mass in
/// kg·m², g in m/s², the hip's friction β1 in N·m·s/rad, the friction
/// model of β2 and where the ground reaction force acts.
#[pyclass(module = "transfemoral_knee", name = "Params", eq, frozen)]
#[derive(Clone, PartialEq)]
pub(crate) struct Params {
    pub(crate) inner: ModelParams,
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
