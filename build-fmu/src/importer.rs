//! A minimal FMI 2.0 Co-Simulation importer over `dlopen`, used by the demo
//! that `build-fmu` runs on the packaged binary. (Importer-side `unsafe`:
//! calling a C library; the FMU's own `unsafe` is confined to `src/fmi.rs`.)
#![allow(unsafe_code)]

use anyhow::{Context, Result, bail};
use libloading::{Library, Symbol};
use std::ffi::CString;
use std::path::Path;
use transfemoral_knee::fmi::{
    fmi2CallbackFunctions, fmi2ComponentFunctionTYPE, fmi2DoStepTYPE, fmi2FreeInstanceTYPE,
    fmi2GetRealTYPE, fmi2InstantiateTYPE, fmi2SetRealTYPE, fmi2SetupExperimentTYPE, fmi2Status,
    fmi2ValueReference,
};

/// The loaded shared library.
pub struct Fmu {
    library: Library,
    guid: String,
}

fn check(status: fmi2Status, what: &str) -> Result<()> {
    if status > 1 {
        bail!("{what} returned status {status}");
    }
    Ok(())
}

impl Fmu {
    pub fn load(binary: &Path, guid: &str) -> Result<Self> {
        // SAFETY: loading the FMU's shared library runs no initialisers of
        // ours beyond Rust's standard runtime setup.
        let library = unsafe { Library::new(binary) }
            .with_context(|| format!("cannot load {}", binary.display()))?;
        Ok(Fmu {
            library,
            guid: guid.to_owned(),
        })
    }

    fn symbol<T>(&self, name: &str) -> Result<Symbol<'_, T>> {
        // SAFETY: each name is an FMI 2.0 function and T its standard signature.
        unsafe { self.library.get(name.as_bytes()) }
            .with_context(|| format!("missing symbol {name}"))
    }

    /// A Co-Simulation run: at every sample the inputs are set and the
    /// outputs `read` are taken (direct feedthrough), then one step is made.
    pub fn co_simulate(
        &self,
        dt: f64,
        inputs: &[Vec<(fmi2ValueReference, f64)>],
        read: &[fmi2ValueReference],
    ) -> Result<Vec<Vec<f64>>> {
        let instantiate: Symbol<fmi2InstantiateTYPE> = self.symbol("fmi2Instantiate")?;
        let setup: Symbol<fmi2SetupExperimentTYPE> = self.symbol("fmi2SetupExperiment")?;
        let enter: Symbol<fmi2ComponentFunctionTYPE> =
            self.symbol("fmi2EnterInitializationMode")?;
        let exit: Symbol<fmi2ComponentFunctionTYPE> = self.symbol("fmi2ExitInitializationMode")?;
        let terminate: Symbol<fmi2ComponentFunctionTYPE> = self.symbol("fmi2Terminate")?;
        let set_real: Symbol<fmi2SetRealTYPE> = self.symbol("fmi2SetReal")?;
        let get_real: Symbol<fmi2GetRealTYPE> = self.symbol("fmi2GetReal")?;
        let do_step: Symbol<fmi2DoStepTYPE> = self.symbol("fmi2DoStep")?;
        let free: Symbol<fmi2FreeInstanceTYPE> = self.symbol("fmi2FreeInstance")?;
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let name = CString::new("build-fmu demo")?;
        let guid = CString::new(self.guid.as_str())?;
        // SAFETY: standard FMI 2.0 calls with valid, live arguments.
        unsafe {
            let c = instantiate(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            if c.is_null() {
                bail!("fmi2Instantiate returned NULL");
            }
            let mut rows = Vec::with_capacity(inputs.len());
            let run = (|| -> Result<()> {
                check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment")?;
                check(enter(c), "fmi2EnterInitializationMode")?;
                check(exit(c), "fmi2ExitInitializationMode")?;
                let mut out = vec![0.0; read.len()];
                for (k, sample) in inputs.iter().enumerate() {
                    let (vrs, values): (Vec<_>, Vec<_>) = sample.iter().copied().unzip();
                    check(
                        set_real(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                        "fmi2SetReal",
                    )?;
                    check(
                        get_real(c, read.as_ptr(), read.len(), out.as_mut_ptr()),
                        "fmi2GetReal",
                    )?;
                    rows.push(out.clone());
                    check(do_step(c, k as f64 * dt, dt, 1), "fmi2DoStep")?;
                }
                check(terminate(c), "fmi2Terminate")
            })();
            free(c);
            run?;
            Ok(rows)
        }
    }
}
