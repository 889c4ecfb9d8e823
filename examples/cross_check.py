"""Writes this project's FMUs and their results in the FMI cross-check
layout (github.com/modelica/fmi-cross-check), which FMPy's
`fmpy.cross_check.validate_vendor_repo` validates:

    fmus/<FMI version>/<cs|me>/<platform>/transfemoral-knee/<version>/<Model>/
        <Model>.fmu, <Model>_in.csv (inputs), <Model>_ref.csv, <Model>_ref.opt, ReadMe.txt
    results/<FMI version>/<cs|me>/<platform>/FMPy/<FMPy's version>/transfemoral-knee/<version>/<Model>/
        <Model>_out.csv, passed, ReadMe.txt

for TransfemoralKnee (Co-Simulation and Model Exchange) and GaitPlayback
(Co-Simulation), FMI 2.0 (platform linux64) and FMI 3.0 (x86_64-linux).
The references are the exporter's own deterministic path, not an
importer's run: `knee evaluate` on Winter's kinematics (the inputs), which
a Model Exchange master reproduces row by row; a Co-Simulation master
under the cross-check rules sets the inputs at a step's start and reads
the outputs at its end, so its reference is `knee evaluate`'s row before
(README: the one-row lag of FMI 2.0 Co-Simulation without input
derivatives). GaitPlayback's reference is its embedded record at its own
samples. The results are FMPy's `simulate_fmu` with its defaults but the
reference's times.

    python3 examples/cross_check.py OUT [--fmus target/fmu] [--knee target/release/knee]
"""

import argparse
import csv
import shutil
import subprocess
import tempfile
from pathlib import Path

import fmpy
import numpy as np
from fmpy import read_model_description, simulate_fmu

ROOT = Path(__file__).resolve().parents[1]
VERSION = "0.1.0"
TOOL = "transfemoral-knee"
PLATFORMS = {"2.0": "linux64", "3.0": "x86_64-linux"}
KINEMATICS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay"]
KNEE_OUTPUTS = ["tau2", "tau_hip"]


def read_table(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    return {name: values[:, i] for i, name in enumerate(header)}


def write_table(path, columns):
    names = list(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(len(columns[names[0]])):
            w.writerow([repr(float(columns[n][i])) for n in names])


def write_opt(path, start, stop, step):
    path.write_text(f"StartTime, {start!r}\nStopTime, {stop!r}\nStepSize, {step!r}\nRelTol, 1e-06\n")


def knee_references(knee, folder):
    """Winter's kinematics (the inputs) and `knee evaluate`'s outputs on them."""
    inputs, outputs = folder / "winter.csv", folder / "evaluated.csv"
    subprocess.run([knee, "inputs", ROOT / "data" / "WinterTableA1.txt", "-o", inputs], check=True,
                   capture_output=True)
    subprocess.run([knee, "evaluate", inputs, "-o", outputs], check=True, capture_output=True)
    return read_table(inputs), read_table(outputs)


def cases(fmus, knee, scratch):
    """(FMI version, interface, model, FMU path, inputs or None, reference, step)."""
    kinematics, evaluated = knee_references(knee, scratch)
    time = kinematics["time"]
    step = float(time[1] - time[0])
    me_reference = {"time": time, **{n: evaluated[n] for n in KNEE_OUTPUTS}}
    # Co-Simulation: the row after a step from t_k holds the outputs of the
    # inputs at t_k; the first row those at the start.
    cs_reference = {"time": time, **{n: np.concatenate([evaluated[n][:1], evaluated[n][:-1]]) for n in KNEE_OUTPUTS}}
    inputs = {"time": time, **{n: kinematics[n] for n in KINEMATICS}}
    record = read_table(ROOT / "modelDescription" / "GaitPlayback" / "resources" / "trial.csv")
    played = {n: record[n] for n in record}
    for version, folder in [("2.0", fmus), ("3.0", fmus / "fmi3")]:
        knee_fmu = folder / "TransfemoralKnee.fmu"
        yield version, "cs", "TransfemoralKnee", knee_fmu, inputs, cs_reference, step
        yield version, "me", "TransfemoralKnee", knee_fmu, inputs, me_reference, step
        yield version, "cs", "GaitPlayback", folder / "GaitPlayback.fmu", None, played, step


def write(out, fmus, knee):
    with tempfile.TemporaryDirectory() as scratch:
        for version, kind, model, fmu, inputs, reference, step in cases(fmus, knee, Path(scratch)):
            platform = PLATFORMS[version]
            start, stop = float(reference["time"][0]), float(reference["time"][-1])
            exported = out / "fmus" / version / kind / platform / TOOL / VERSION / model
            exported.mkdir(parents=True, exist_ok=True)
            shutil.copy(fmu, exported / f"{model}.fmu")
            if inputs is not None:
                write_table(exported / f"{model}_in.csv", inputs)
            write_table(exported / f"{model}_ref.csv", reference)
            write_opt(exported / f"{model}_ref.opt", start, stop, step)
            (exported / "ReadMe.txt").write_text(
                f"{model} {VERSION} ({'Co-Simulation' if kind == 'cs' else 'Model Exchange'}, FMI {version}), "
                "exported by build-fmu of the transfemoral-knee project. The reference is the exporter's own "
                "deterministic path (examples/cross_check.py says which).\n")
            signals = None
            if inputs is not None:
                names = list(inputs)
                signals = np.array([tuple(row) for row in zip(*(inputs[n] for n in names))],
                                   dtype=[(n, np.float64) for n in names])
            result = simulate_fmu(str(fmu), fmi_type="CoSimulation" if kind == "cs" else "ModelExchange",
                                  start_time=start, stop_time=stop, output_interval=step, input=signals,
                                  output=[n for n in reference if n != "time"])
            imported = (out / "results" / version / kind / platform / "FMPy" / fmpy.__version__ / TOOL / VERSION
                        / model)
            imported.mkdir(parents=True, exist_ok=True)
            write_table(imported / f"{model}_out.csv", {n: result[n] for n in result.dtype.names})
            (imported / "passed").write_text("")
            (imported / "ReadMe.txt").write_text(
                f"simulate_fmu of FMPy {fmpy.__version__} with its defaults but the reference's start, stop and "
                f"output interval ({step} s).\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", type=Path)
    p.add_argument("--fmus", type=Path, default=ROOT / "target" / "fmu")
    p.add_argument("--knee", type=Path, default=ROOT / "target" / "release" / "knee")
    args = p.parse_args()
    write(args.out, args.fmus, args.knee)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
