//! Shared by the benchmarks: the varied inputs, and the FMU's shared library
//! (built with the profile that build-fmu packages) loaded with dlopen.
#![allow(dead_code)] // each benchmark uses a subset

use libloading::Library;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::model::{Inputs, Params};
use transfemoral_knee::study::Study;
use transfemoral_knee::variables::{self, by_name};

/// Varied inputs (Winter's kinematics with varying forces), cycled through.
pub fn samples(n: usize) -> Vec<Inputs> {
    let study = Study::winter(Params::default()).unwrap();
    let base = study.kinematics.inputs(0.3, 0.0, 0.0, None);
    (0..n)
        .map(|i| {
            let x = base[i % base.len()];
            Inputs {
                beta2: 0.3 + 0.001 * (i % 97) as f64,
                f1: 150.0 + (i % 31) as f64,
                f2: 400.0 + (i % 53) as f64,
                ..x
            }
        })
        .collect()
}

/// The FMU's shared library and the functions a co-simulation step uses.
pub struct FmuLibrary {
    instantiate: fmi2InstantiateTYPE,
    setup: fmi2SetupExperimentTYPE,
    enter: fmi2ComponentFunctionTYPE,
    exit: fmi2ComponentFunctionTYPE,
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

impl FmuLibrary {
    /// Builds the library with cargo (`cargo bench` builds only the rlib)
    /// and loads it.
    pub fn build_and_load() -> FmuLibrary {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = std::process::Command::new(cargo)
            .args([
                "rustc",
                "--profile",
                "fmu-release",
                "--lib",
                "-p",
                "transfemoral-knee",
            ])
            .args(["--crate-type", "cdylib"]) // as build-fmu builds it
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .expect("cargo runs");
        assert!(status.success(), "cargo build of the shared library failed");
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
        // The profile build-fmu packages (LTO, one codegen unit).
        let path = target.join("fmu-release/libtransfemoral_knee.so");
        // SAFETY: the FMU's own shared library, just built.
        let library =
            unsafe { Library::new(&path) }.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // SAFETY: the FMI 2.0 functions with their standard signatures; the
        // pointers stay valid while `_library` is loaded (it is kept here).
        unsafe {
            FmuLibrary {
                instantiate: *library.get(b"fmi2Instantiate").unwrap(),
                setup: *library.get(b"fmi2SetupExperiment").unwrap(),
                enter: *library.get(b"fmi2EnterInitializationMode").unwrap(),
                exit: *library.get(b"fmi2ExitInitializationMode").unwrap(),
                set_real: *library.get(b"fmi2SetReal").unwrap(),
                get_real: *library.get(b"fmi2GetReal").unwrap(),
                do_step: *library.get(b"fmi2DoStep").unwrap(),
                free: *library.get(b"fmi2FreeInstance").unwrap(),
                set_time: *library.get(b"fmi2SetTime").unwrap(),
                enter_continuous_time_mode: *library.get(b"fmi2EnterContinuousTimeMode").unwrap(),
                inputs: Inputs::NAMES
                    .iter()
                    .map(|n| by_name(n).unwrap().value_reference())
                    .collect(),
                outputs: [
                    by_name("tau1").unwrap().value_reference(),
                    by_name("tau2").unwrap().value_reference(),
                ],
                name: CString::new("bench").unwrap(),
                guid: CString::new(variables::guid()).unwrap(),
                callbacks: fmi2CallbackFunctions {
                    logger: None,
                    allocateMemory: None,
                    freeMemory: None,
                    stepFinished: None,
                    componentEnvironment: null_mut(),
                },
                _library: library,
            }
        }
    }

    /// A Co-Simulation instance after initialization; free it with `free`.
    pub fn initialized_instance(&self) -> fmi2Component {
        self.initialized(1)
    }

    /// A Model Exchange instance in continuous-time mode; free it with `free`.
    pub fn continuous_time_instance(&self) -> fmi2Component {
        let c = self.initialized(0);
        // SAFETY: a live instance in event mode.
        assert_eq!(unsafe { (self.enter_continuous_time_mode)(c) }, 0);
        c
    }

    /// One Model Exchange evaluation as an integrator makes it: the time,
    /// all inputs, tau1 and tau2.
    #[inline(always)]
    pub fn me_evaluation(
        &self,
        c: fmi2Component,
        t: f64,
        x: &[f64; Inputs::COUNT],
        out: &mut [f64; 2],
    ) {
        // SAFETY: a live instance and arrays of the stated lengths.
        unsafe {
            (self.set_time)(c, t);
            (self.set_real)(c, self.inputs.as_ptr(), self.inputs.len(), x.as_ptr());
            (self.get_real)(c, self.outputs.as_ptr(), 2, out.as_mut_ptr());
        }
    }

    fn initialized(&self, kind: fmi2Type) -> fmi2Component {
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
            assert!(!c.is_null());
            assert_eq!((self.setup)(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!((self.enter)(c), 0);
            assert_eq!((self.exit)(c), 0);
            c
        }
    }

    /// One co-simulation step: all inputs, the step, tau1 and tau2.
    #[inline(always)]
    pub fn step(
        &self,
        c: fmi2Component,
        t: f64,
        dt: f64,
        x: &[f64; Inputs::COUNT],
        out: &mut [f64; 2],
    ) {
        // SAFETY: a live instance and arrays of the stated lengths.
        unsafe {
            (self.set_real)(c, self.inputs.as_ptr(), self.inputs.len(), x.as_ptr());
            (self.do_step)(c, t, dt, 1);
            (self.get_real)(c, self.outputs.as_ptr(), 2, out.as_mut_ptr());
        }
    }
}
