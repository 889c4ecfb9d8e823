//! Benchmarks (criterion): (a) one model evaluation, (b) one co-simulation
//! step through the C ABI of the built shared library (dlopen), (c)
//! instantiate + initialize + free, (d) batch evaluation, (e) the three
//! phases of `knee evaluate` on a 1-million-row CSV; beside (b), the same
//! call shape in Model Exchange (fmi2SetTime instead of fmi2DoStep).
//!
//! Run: `cargo bench -p build-fmu --bench knee`, then `python3 benches/report.py` for the
//! ratios of docs/performance.md.

#![allow(unsafe_code)]

mod common;

use build_fmu::importer::FmuLibrary;
use common::samples;
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use transfemoral_knee::model::{Inputs, Outputs, Params};
use transfemoral_knee::table::{KinematicsTable, write_outputs};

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

fn c_abi(c: &mut Criterion) {
    let fmu = FmuLibrary::build_and_load();
    let xs: Vec<[f64; Inputs::COUNT]> = samples(1024).iter().map(Inputs::to_array).collect();
    let comp = fmu.initialized_instance();
    let (mut k, dt) = (0usize, 1e-3);
    let mut t = 0.0;
    let mut out = [0.0; 2];
    c.bench_function("b_step_set11_dostep_get2", |b| {
        b.iter(|| {
            // SAFETY: a live Co-Simulation instance of this library.
            unsafe { fmu.step(comp, t, dt, &xs[k & 1023], &mut out) };
            t += dt;
            k += 1;
            black_box(&out);
        })
    });
    // SAFETY: freed once.
    unsafe { (fmu.free)(comp) };
    // For comparison (no target): Model Exchange, the call shape of an integrator.
    let comp = fmu.continuous_time_instance();
    let mut t = 0.0;
    c.bench_function("b_me_settime_set11_get2", |b| {
        b.iter(|| {
            // SAFETY: a live Model Exchange instance of this library.
            unsafe { fmu.me_evaluation(comp, t, &xs[k & 1023], &mut out) };
            t += dt;
            k += 1;
            black_box(&out);
        })
    });
    // SAFETY: freed once.
    unsafe { (fmu.free)(comp) };
    c.bench_function("c_instantiate_initialize_free", |b| {
        b.iter(|| {
            let comp = fmu.initialized_instance();
            // SAFETY: freed once.
            unsafe { (fmu.free)(black_box(comp)) };
        })
    });
}

fn knee_evaluate(c: &mut Criterion) {
    let rows = 1_000_000;
    let xs = samples(rows);
    let mut text = String::from("time");
    for name in Inputs::NAMES {
        text += ",";
        text += name;
    }
    text.push('\n');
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
    let outputs: Vec<Outputs> = params.evaluate_all(&inputs).unwrap();
    let mut group = c.benchmark_group("e_knee_evaluate_1M_rows");
    group.sample_size(10);
    group.throughput(Throughput::Elements(rows as u64));
    group.bench_function("parse", |b| {
        b.iter(|| black_box(KinematicsTable::parse(path, &text).unwrap()))
    });
    group.bench_function("model", |b| {
        b.iter(|| black_box(params.evaluate_all(&inputs).unwrap()))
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
