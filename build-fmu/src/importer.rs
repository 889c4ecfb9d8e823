//! A minimal FMI 2.0 importer over `dlopen`: the functions a Co-Simulation
//! or Model Exchange loop calls, resolved once. Used by the demo that
//! `build-fmu` runs on the packaged binary and by the benchmarks (which call
//! the stored function pointers directly, as a master's inner loop does).
//! (Importer-side `unsafe`: calling a C library; the FMU's own `unsafe` is
//! confined to `fmu/exports/`.)
#![allow(unsafe_code)]

use anyhow::{Context, Result, bail};
use libloading::Library;
use std::ffi::CString;
use std::path::Path;
use std::ptr::{null, null_mut};
use transfemoral_knee::Inputs;
use transfemoral_knee::fmi::*;
use transfemoral_knee::variables::{self, KneeVariable, by_name};

/// The FMU's shared library and the functions the loops call.
pub struct FmuLibrary {
    instantiate: fmi2InstantiateTYPE,
    setup: fmi2SetupExperimentTYPE,
    enter: fmi2ComponentFunctionTYPE,
    exit: fmi2ComponentFunctionTYPE,
    terminate: fmi2ComponentFunctionTYPE,
    pub set_real: fmi2SetRealTYPE,
    pub get_real: fmi2GetRealTYPE,
    pub do_step: fmi2DoStepTYPE,
    pub free: fmi2FreeInstanceTYPE,
    pub set_time: fmi2SetTimeTYPE,
    enter_continuous_time_mode: fmi2ComponentFunctionTYPE,
    /// Value references of the inputs (model order) and of tau1, tau2.
    pub inputs: Vec<u32>,
    pub outputs: [u32; 2],
    name: CString,
    guid: CString,
    callbacks: fmi2CallbackFunctions,
    _library: Library,
}

/// The function `name` of `library`, typed as `T`.
///
/// # Safety
/// `T` must be the function's signature.
unsafe fn symbol<T: Copy>(library: &Library, binary: &Path, name: &str) -> Result<T> {
    // SAFETY: the caller gives the signature; the value is a function pointer.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .with_context(|| format!("{}: missing symbol {name}", binary.display()))
}

fn check(status: fmi2Status, what: &str) -> Result<()> {
    if status > 1 {
        bail!("{what} returned status {status}");
    }
    Ok(())
}

impl FmuLibrary {
    /// Loads the library at `binary`, which must be of the build with `guid`.
    pub fn load(binary: &Path, guid: &str) -> Result<Self> {
        // SAFETY: loading the FMU's shared library runs no initialisers of
        // ours beyond Rust's standard runtime setup.
        let library = unsafe { Library::new(binary) }
            .with_context(|| format!("cannot load {}", binary.display()))?;
        // SAFETY: each name is an FMI 2.0 function and the field its standard
        // signature; the pointers stay valid while `_library` is loaded.
        unsafe {
            macro_rules! function {
                ($name:literal) => {
                    symbol(&library, binary, $name)?
                };
            }
            Ok(FmuLibrary {
                instantiate: function!("fmi2Instantiate"),
                setup: function!("fmi2SetupExperiment"),
                enter: function!("fmi2EnterInitializationMode"),
                exit: function!("fmi2ExitInitializationMode"),
                terminate: function!("fmi2Terminate"),
                set_real: function!("fmi2SetReal"),
                get_real: function!("fmi2GetReal"),
                do_step: function!("fmi2DoStep"),
                free: function!("fmi2FreeInstance"),
                set_time: function!("fmi2SetTime"),
                enter_continuous_time_mode: function!("fmi2EnterContinuousTimeMode"),
                inputs: Inputs::NAMES
                    .iter()
                    .map(|n| by_name(n).expect("an input").value_reference())
                    .collect(),
                outputs: [
                    by_name("tau1").expect("an output").value_reference(),
                    by_name("tau2").expect("an output").value_reference(),
                ],
                name: CString::new("importer")?,
                guid: CString::new(guid)?,
                callbacks: fmi2CallbackFunctions {
                    logger: None,
                    allocateMemory: None,
                    freeMemory: None,
                    stepFinished: None,
                    componentEnvironment: null_mut(),
                },
                _library: library,
            })
        }
    }

    /// Builds the host library with the packaging's cargo invocation
    /// ([`crate::cargo`]) and loads it (for the benchmarks; panics on failure).
    pub fn build_and_load() -> FmuLibrary {
        let root = crate::repository_root();
        let path = crate::cargo::build_host_library(&root).unwrap_or_else(|e| panic!("{e}"));
        FmuLibrary::load(&path, variables::guid()).unwrap_or_else(|e| panic!("{e:#}"))
    }

    /// A Co-Simulation instance after initialization; free it with `free`.
    pub fn initialized_instance(&self) -> fmi2Component {
        self.initialized(1).expect("the FMU initializes")
    }

    /// A Model Exchange instance in continuous-time mode; free it with `free`.
    pub fn continuous_time_instance(&self) -> fmi2Component {
        let c = self.initialized(0).expect("the FMU initializes");
        // SAFETY: a live instance in event mode.
        assert_eq!(unsafe { (self.enter_continuous_time_mode)(c) }, 0);
        c
    }

    fn initialized(&self, kind: fmi2Type) -> Result<fmi2Component> {
        // SAFETY: valid strings and callbacks; the caller frees the instance.
        unsafe {
            let c = (self.instantiate)(
                self.name.as_ptr(),
                kind,
                self.guid.as_ptr(),
                null(),
                &self.callbacks,
                0,
                0,
            );
            if c.is_null() {
                bail!("fmi2Instantiate returned NULL");
            }
            let init = (|| -> Result<()> {
                check((self.setup)(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")?;
                check((self.enter)(c), "fmi2EnterInitializationMode")?;
                check((self.exit)(c), "fmi2ExitInitializationMode")
            })();
            if let Err(e) = init {
                (self.free)(c);
                return Err(e);
            }
            Ok(c)
        }
    }

    /// One co-simulation step: all inputs, the step, tau1 and tau2.
    ///
    /// # Safety
    /// `c` is a live Co-Simulation instance of this library.
    #[inline(always)]
    pub unsafe fn step(
        &self,
        c: fmi2Component,
        t: f64,
        dt: f64,
        x: &[f64; Inputs::COUNT],
        out: &mut [f64; 2],
    ) {
        // SAFETY: a live instance (the caller's promise) and arrays of the
        // stated lengths.
        unsafe {
            (self.set_real)(c, self.inputs.as_ptr(), self.inputs.len(), x.as_ptr());
            (self.do_step)(c, t, dt, 1);
            (self.get_real)(c, self.outputs.as_ptr(), 2, out.as_mut_ptr());
        }
    }

    /// One Model Exchange evaluation as an integrator makes it: the time,
    /// all inputs, tau1 and tau2.
    ///
    /// # Safety
    /// `c` is a live Model Exchange instance of this library.
    #[inline(always)]
    pub unsafe fn me_evaluation(
        &self,
        c: fmi2Component,
        t: f64,
        x: &[f64; Inputs::COUNT],
        out: &mut [f64; 2],
    ) {
        // SAFETY: a live instance (the caller's promise) and arrays of the
        // stated lengths.
        unsafe {
            (self.set_time)(c, t);
            (self.set_real)(c, self.inputs.as_ptr(), self.inputs.len(), x.as_ptr());
            (self.get_real)(c, self.outputs.as_ptr(), 2, out.as_mut_ptr());
        }
    }

    /// A Co-Simulation run: at every sample the inputs are set and the
    /// outputs `read` are taken (direct feedthrough), then one step is made.
    pub fn co_simulate(
        &self,
        dt: f64,
        inputs: &[Vec<(fmi2ValueReference, f64)>],
        read: &[fmi2ValueReference],
    ) -> Result<Vec<Vec<f64>>> {
        let c = self.initialized(1)?;
        let mut rows = Vec::with_capacity(inputs.len());
        // SAFETY: standard FMI 2.0 calls with valid, live arguments.
        let run = unsafe {
            (|| -> Result<()> {
                let mut out = vec![0.0; read.len()];
                for (k, sample) in inputs.iter().enumerate() {
                    let (vrs, values): (Vec<_>, Vec<_>) = sample.iter().copied().unzip();
                    check(
                        (self.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                        "fmi2SetReal",
                    )?;
                    check(
                        (self.get_real)(c, read.as_ptr(), read.len(), out.as_mut_ptr()),
                        "fmi2GetReal",
                    )?;
                    rows.push(out.clone());
                    check((self.do_step)(c, k as f64 * dt, dt, 1), "fmi2DoStep")?;
                }
                check((self.terminate)(c), "fmi2Terminate")
            })()
        };
        // SAFETY: freed once.
        unsafe { (self.free)(c) };
        run?;
        Ok(rows)
    }
}
