//! Benchmarks (criterion): (a) one model evaluation, (b) one co-simulation
//! step through the C ABI of the built shared library (dlopen), (c)
//! instantiate + initialize + free, (d) batch evaluation, (e) the three
//! phases of `knee evaluate` on a 1-million-row CSV.
//!
//! Run: `cargo bench --bench knee`, then `python3 benches/report.py` for the
//! ratios of docs/performance.md.

#![allow(unsafe_code)]

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use libloading::{Library, Symbol};
use std::ffi::CString;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use transfemoral_knee::fmi::*;
use transfemoral_knee::gait::{Kinematics, Markers};
use transfemoral_knee::model::{Inputs, Outputs, Params};
use transfemoral_knee::table::{KinematicsTable, write_outputs};
use transfemoral_knee::variables::{self, by_name};

/// Varied inputs (Winter's kinematics with varying forces), cycled through.
fn samples(n: usize) -> Vec<Inputs> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let markers = Markers::read(&root.join("data/WinterTableA1.txt")).unwrap();
    let kin = Kinematics::from_markers(&markers, true).unwrap();
    let base = kin.inputs(0.3, 0.0, 0.0, None);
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

fn model(c: &mut Criterion) {
    let params = Params::default();
    let xs = samples(1024);
    let mut i = 0;
    c.bench_function("a_evaluate", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(params.evaluate_unchecked(black_box(&xs[i])))
        })
    });
    let n = 100_000;
    let xs = samples(n);
    let mut out = vec![Outputs::default(); n];
    let mut group = c.benchmark_group("d_batch");
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("evaluate_100k", |b| {
        b.iter(|| {
            for (o, x) in out.iter_mut().zip(&xs) {
                *o = params.evaluate_unchecked(x);
            }
            black_box(&out);
        })
    });
    group.finish();
}

fn library_path() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    // The profile build-fmu packages (LTO, one codegen unit).
    target.join("fmu-release/libtransfemoral_knee.so")
}

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type Setup = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    fmi2Real,
    fmi2Real,
    fmi2Boolean,
    fmi2Real,
) -> fmi2Status;
type Unary = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
type Free = unsafe extern "C" fn(fmi2Component);

fn c_abi(c: &mut Criterion) {
    // `cargo bench` builds the rlib only: bring the FMU's shared library up to date.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = std::process::Command::new(cargo)
        .args([
            "build",
            "--profile",
            "fmu-release",
            "--lib",
            "-p",
            "transfemoral-knee",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("cargo runs");
    assert!(status.success(), "cargo build of the shared library failed");
    let path = library_path();
    // SAFETY: the FMU's own shared library, built by this `cargo bench`.
    let lib = unsafe { Library::new(&path) }.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // SAFETY: the FMI 2.0 functions with their standard signatures.
    let (instantiate, setup, enter, exit, set_real, get_real, do_step, free) = unsafe {
        let instantiate: Symbol<Instantiate> = lib.get(b"fmi2Instantiate").unwrap();
        let setup: Symbol<Setup> = lib.get(b"fmi2SetupExperiment").unwrap();
        let enter: Symbol<Unary> = lib.get(b"fmi2EnterInitializationMode").unwrap();
        let exit: Symbol<Unary> = lib.get(b"fmi2ExitInitializationMode").unwrap();
        let set_real: Symbol<SetReal> = lib.get(b"fmi2SetReal").unwrap();
        let get_real: Symbol<GetReal> = lib.get(b"fmi2GetReal").unwrap();
        let do_step: Symbol<DoStep> = lib.get(b"fmi2DoStep").unwrap();
        let free: Symbol<Free> = lib.get(b"fmi2FreeInstance").unwrap();
        (
            instantiate,
            setup,
            enter,
            exit,
            set_real,
            get_real,
            do_step,
            free,
        )
    };
    let name = CString::new("bench").unwrap();
    let guid = CString::new(variables::guid()).unwrap();
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let new_instance = || {
        // SAFETY: valid arguments; the caller frees the instance.
        unsafe {
            let comp = instantiate(name.as_ptr(), 1, guid.as_ptr(), null(), &callbacks, 0, 0);
            assert!(!comp.is_null());
            assert_eq!(setup(comp, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(enter(comp), 0);
            assert_eq!(exit(comp), 0);
            comp
        }
    };
    let inputs: Vec<u32> = Inputs::NAMES
        .iter()
        .map(|n| by_name(n).unwrap().value_reference())
        .collect();
    let outputs = [
        by_name("tau1").unwrap().value_reference(),
        by_name("tau2").unwrap().value_reference(),
    ];
    let xs: Vec<[f64; Inputs::COUNT]> = samples(1024).iter().map(Inputs::to_array).collect();
    let comp = new_instance();
    let (mut k, dt) = (0usize, 1e-3);
    let mut out = [0.0; 2];
    c.bench_function("b_step_set11_dostep_get2", |b| {
        b.iter(|| {
            let x = &xs[k & 1023];
            // SAFETY: a live instance and arrays of the stated lengths.
            unsafe {
                set_real(comp, inputs.as_ptr(), inputs.len(), x.as_ptr());
                do_step(comp, k as f64 * dt, dt, 1);
                get_real(comp, outputs.as_ptr(), 2, out.as_mut_ptr());
            }
            k += 1;
            black_box(&out);
        })
    });
    // SAFETY: freed once.
    unsafe { free(comp) };
    c.bench_function("c_instantiate_initialize_free", |b| {
        b.iter(|| {
            let comp = new_instance();
            // SAFETY: freed once.
            unsafe { free(black_box(comp)) };
        })
    });
}

fn knee_evaluate(c: &mut Criterion) {
    let rows = 1_000_000;
    let xs = samples(rows);
    let mut text =
        String::from("time,theta1,theta2,omega1,omega2,alpha1,alpha2,hip_ax,hip_ay,beta2,F1,F2\n");
    for (i, x) in xs.iter().enumerate() {
        text += &format!("{:?}", i as f64 * 0.001);
        for v in x.to_array() {
            text += &format!(",{v:?}");
        }
        text.push('\n');
    }
    let path = Path::new("bench.csv");
    let params = Params::default();
    let table = KinematicsTable::parse(path, &text).unwrap();
    let inputs = table.kinematics.inputs(0.3, 100.0, 400.0, None);
    let outputs: Vec<Outputs> = inputs.iter().map(|x| params.evaluate(x).unwrap()).collect();
    let mut group = c.benchmark_group("e_knee_evaluate_1M_rows");
    group.sample_size(10);
    group.throughput(Throughput::Elements(rows as u64));
    group.bench_function("parse", |b| {
        b.iter(|| black_box(KinematicsTable::parse(path, &text).unwrap()))
    });
    group.bench_function("model", |b| {
        b.iter(|| {
            black_box(
                inputs
                    .iter()
                    .map(|x| params.evaluate(x).unwrap())
                    .collect::<Vec<_>>(),
            )
        })
    });
    group.bench_function("format", |b| {
        b.iter_batched(
            || Vec::with_capacity(300 * rows),
            |mut sink| {
                write_outputs(&mut sink, &table.kinematics.time, &outputs).unwrap();
                sink
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, model, c_abi, knee_evaluate);
criterion_main!(benches);
