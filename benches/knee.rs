//! Benchmarks (criterion): (a) one model evaluation, (b) one co-simulation
//! step through the C ABI of the built shared library (dlopen), (c)
//! instantiate + initialize + free, (d) batch evaluation, (e) the three
//! phases of `knee evaluate` on a 1-million-row CSV; beside (b), the same
//! call shape in Model Exchange (fmi2SetTime instead of fmi2DoStep), and
//! every call shape of docs/performance.md (b_call_shapes).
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
use transfemoral_knee::table::{
    InputColumns, KinematicsTable, Source, evaluate_plain, write_outputs,
};
use transfemoral_knee::variables::{self, KneeVariable};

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
    call_shapes(c, &fmu, &xs);
    c.bench_function("c_instantiate_initialize_free", |b| {
        b.iter(|| {
            let comp = fmu.initialized_instance();
            // SAFETY: freed once.
            unsafe { (fmu.free)(black_box(comp)) };
        })
    });
}

/// The call shapes of docs/performance.md (the C host of
/// benches/call_shapes.py measures the same against the bare equations):
/// which inputs are set, in what order, in one fmi2SetReal call or one per
/// value, and how many outputs are read; Co-Simulation (fmi2DoStep) or
/// Model Exchange (fmi2SetTime).
fn call_shapes(c: &mut Criterion, fmu: &FmuLibrary, xs: &[[f64; Inputs::COUNT]]) {
    let vr = |name: &str| variables::by_name(name).unwrap().value_reference();
    let all: Vec<usize> = (0..Inputs::COUNT).collect();
    let eleven: Vec<usize> = (0..Inputs::COUNT)
        .filter(|&i| !Inputs::NAMES[i].starts_with("cop_"))
        .collect();
    let without_beta2: Vec<usize> = eleven
        .iter()
        .copied()
        .filter(|&i| Inputs::NAMES[i] != "beta2")
        .collect();
    let outputs: Vec<u32> = Outputs::NAMES.iter().map(|n| vr(n)).collect();
    let shapes: [(&str, bool, Vec<usize>, bool, usize); 9] = [
        ("cs_13_in_order", false, all.clone(), true, 2),
        ("cs_11_in_order", false, eleven.clone(), true, 2),
        ("cs_10_without_beta2", false, without_beta2, true, 2),
        ("cs_8_kinematic", false, eleven[..8].to_vec(), true, 2),
        (
            "cs_13_reversed",
            false,
            all.iter().rev().copied().collect(),
            true,
            2,
        ),
        ("cs_11_single_calls", false, eleven.clone(), false, 2),
        (
            "cs_13_get_all_outputs",
            false,
            all.clone(),
            true,
            outputs.len(),
        ),
        ("me_13_in_order", true, all.clone(), true, 2),
        ("me_11_single_calls", true, eleven, false, 2),
    ];
    let mut group = c.benchmark_group("b_call_shapes");
    for (name, model_exchange, shape, one_call, n_outputs) in shapes {
        let vrs: Vec<u32> = shape.iter().map(|&i| vr(Inputs::NAMES[i])).collect();
        let rows: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| shape.iter().map(|&i| x[i]).collect())
            .collect();
        let comp = if model_exchange {
            fmu.continuous_time_instance()
        } else {
            fmu.initialized_instance()
        };
        let (mut t, mut k, dt) = (0.0, 0usize, 1e-3);
        let mut out = vec![0.0; n_outputs];
        group.bench_function(name, |b| {
            b.iter(|| {
                let values = &rows[k & 1023];
                // SAFETY: a live instance of this library, arrays of the stated lengths.
                unsafe {
                    if model_exchange {
                        (fmu.set_time)(comp, t);
                    }
                    if one_call {
                        (fmu.set_real)(comp, vrs.as_ptr(), vrs.len(), values.as_ptr());
                    } else {
                        for (vr, v) in vrs.iter().zip(values) {
                            (fmu.set_real)(comp, vr, 1, v);
                        }
                    }
                    if !model_exchange {
                        (fmu.do_step)(comp, t, dt, 1);
                    }
                    (fmu.get_real)(comp, outputs.as_ptr(), n_outputs, out.as_mut_ptr());
                }
                t += dt;
                k += 1;
                black_box(&out);
            })
        });
        // SAFETY: freed once.
        unsafe { (fmu.free)(comp) };
    }
    group.finish();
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
    // What `knee evaluate` does with a plain file, from its bytes in memory
    // (time in column 0, the inputs after it): read in chunks, parse,
    // evaluate and format in one pass per core.
    let columns = InputColumns {
        time: 0,
        inputs: std::array::from_fn(|k| Source::Column(k + 1)),
    };
    let coefficients = params.coefficients();
    group.bench_function("one_pass", |b| {
        b.iter(|| {
            let mut bytes = 0;
            let count = |text: &mut Vec<u8>| {
                bytes += black_box(text).len();
                Ok(())
            };
            let plain = evaluate_plain(
                text.as_bytes(),
                |_| Some(columns.clone()),
                &coefficients,
                count,
            );
            assert!(plain.unwrap(), "a plain table");
            bytes
        })
    });
    group.finish();
}

criterion_group!(benches, model, c_abi, knee_evaluate);
criterion_main!(benches);
