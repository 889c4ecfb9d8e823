"""The Python package's throughput (python/, `transfemoral_knee.evaluate`) on
one call of many rows, against two references measured in the same run:

- the floor: the library's own batch evaluation in Rust
  (`Params::evaluate_all` on the same inputs, timed inside Rust by the
  extension's `batch_floor_seconds`, no Python in the loop);
- FMPy's loop: TransfemoralKnee.fmu in Co-Simulation, one instance reused,
  fmi2SetReal, fmi2DoStep and fmi2GetReal per row (how an FMPy script
  evaluates a table), on fewer rows.

Before it reports, it checks that the package's torques equal the FMU's on
the FMPy rows bit for bit (the same engine). Prints one JSON object: rows/s
of each, and the package's rate as a multiple of each. Best of --runs.

Run (the wheel installed, or its folder on PYTHONPATH): python3
benches/python_package.py --fmu target/fmu/TransfemoralKnee.fmu
"""

import argparse
import json
import time

import numpy as np

import transfemoral_knee as tk
from transfemoral_knee import _native


def inputs(rows, seed=2026):
    """Gait-like inputs (rad, rad/s, rad/s², m/s², N), contiguous float64."""
    rng = np.random.default_rng(seed)
    ranges = {"theta1": 0.6, "theta2": 1.0, "omega1": 4.0, "omega2": 8.0, "alpha1": 40.0, "alpha2": 80.0,
              "hip_ax": 3.0, "hip_ay": 3.0}
    columns = {n: rng.uniform(-r, r, rows) for n, r in ranges.items()}
    columns["F1"] = rng.uniform(-150.0, 150.0, rows)
    columns["F2"] = rng.uniform(0.0, 900.0, rows)
    return columns


def best(runs, f):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def fmpy_loop(fmu_path, columns, rows):
    """FMPy's loop over `rows` rows: (rows/s, tau2 per row)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(fmu_path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="loop")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    names = list(columns)
    refs = [vr[n] for n in names]
    table = np.stack([columns[n][:rows] for n in names], axis=1)
    out = [vr["tau2"]]
    tau2 = np.empty(rows)
    start = time.perf_counter()
    for i in range(rows):
        fmu.setReal(refs, list(table[i]))
        fmu.doStep(currentCommunicationPoint=i * 1e-3, communicationStepSize=1e-3)
        tau2[i] = fmu.getReal(out)[0]
    seconds = time.perf_counter() - start
    fmu.terminate()
    fmu.freeInstance()
    return rows / seconds, tau2


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument("--runs", type=int, default=11)
    parser.add_argument("--fmu", help="TransfemoralKnee.fmu, for FMPy's loop")
    parser.add_argument("--fmpy-rows", type=int, default=20_000)
    args = parser.parse_args()
    columns = inputs(args.rows)
    params = tk.Params()
    package = best(args.runs, lambda: tk.evaluate(columns, params))
    floor = min(_native.batch_floor_seconds(params, columns, args.rows) for _ in range(args.runs))
    report = {
        "rows": args.rows,
        "package_rows_per_s": args.rows / package,
        "rust_batch_rows_per_s": args.rows / floor,
        "package_over_rust_batch": floor / package,
    }
    if args.fmu:
        fmpy_rate, fmu_tau2 = fmpy_loop(args.fmu, columns, args.fmpy_rows)
        ours = tk.evaluate({n: c[: args.fmpy_rows] for n, c in columns.items()}, params)["tau2"]
        if not np.array_equal(ours, fmu_tau2):
            raise SystemExit(f"the package and the FMU differ: {np.abs(ours - fmu_tau2).max()} N·m")
        report["fmpy_rows"] = args.fmpy_rows
        report["fmpy_loop_rows_per_s"] = fmpy_rate
        report["package_over_fmpy_loop"] = report["package_rows_per_s"] / fmpy_rate
    print(json.dumps(report))


if __name__ == "__main__":
    main()
