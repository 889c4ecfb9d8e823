"""Writes this project's FMUs and their results in the FMI cross-check
layout (github.com/modelica/fmi-cross-check), which FMPy's
`fmpy.cross_check.validate_vendor_repo` validates:

    fmus/<FMI version>/<cs|me>/<platform>/transfemoral-knee/<version>/<Model>/
        <Model>.fmu, <Model>_in.csv (inputs), <Model>_ref.csv, <Model>_ref.opt, ReadMe.txt
    results/<FMI version>/<cs|me>/<platform>/<importer>/<its version>/transfemoral-knee/<version>/<Model>/
        <Model>_out.csv, passed, ReadMe.txt

for every FMU: TransfemoralKnee, TransfemoralLeg and TransfemoralFreeLeg
(Co-Simulation and Model Exchange), GaitPlayback and KneeController
(Co-Simulation); FMI 2.0 (platform linux64) and FMI 3.0 (x86_64-linux).
The references are the exporter's own deterministic paths, not an
importer's run:
- TransfemoralKnee: `knee evaluate` on Winter's kinematics (the inputs),
  which a Model Exchange master reproduces row by row; a Co-Simulation
  master under the cross-check rules sets the inputs at a step's start and
  reads the outputs at its end, so its reference is `knee evaluate`'s row
  before (README: the one-row lag of FMI 2.0 Co-Simulation without input
  derivatives).
- GaitPlayback: its embedded record at its own samples.
- The legs and the controller: `knee simulate`, the model of the FMU run
  natively in Co-Simulation with the exchange of the cross-check rules.
  Model Exchange's reference is the same run: a master's integrator
  reaches it within its tolerance (the ReadMe says how far).
The inputs: Winter's stride (the knee's kinematics; the thigh of
TransfemoralLeg from the first sample where its knee can start straight at
the FMU's default start, time shifted to 0; the thigh and knee the
controller senses), and a hip torque of 5 N·m at 1 Hz swinging the free
leg from its hanging start through locks and unlocks of its knee.
The results are FMPy's `simulate_fmu` with its defaults but the
reference's times, and for FMI 2.0 Co-Simulation libcosim's (libcosimpy:
the inputs through an override manipulator before each step, the outputs
from a time-series observer).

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
LEG_OUTPUTS = ["theta2", "omega2", "knee_angle", "knee_velocity", "knee_mode"]
FREE_LEG_OUTPUTS = ["theta1", "theta2", "omega1", "omega2", "knee_angle", "knee_mode"]
CONTROLLER_OUTPUTS = ["knee_torque", "gait_phase", "phase"]
# The free leg's drive (N·m at 1 Hz): through locks and unlocks of its
# knee, the thigh within ±0.3 rad.
HIP_TORQUE = 5.0
# The options' relative tolerance (an integrator's). The legs in Model
# Exchange: the reference's substeps per step, and how far FMPy's CVode
# at that tolerance may be from the reference: (angles in rad, velocities
# in rad/s). Measured: 5.7e-3 rad and 2.0e-2 rad/s, late in the runs, after
# several locks (at 1e-8, within 2e-4 rad; tighter, CVode's step count
# runs out on the thigh's sampled motion).
RELATIVE_TOLERANCE = 1e-6
ME_SUBSTEPS = 100
ME_TOLERANCE = (1e-2, 5e-2)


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


def write_opt(path, start, stop, step, relative_tolerance):
    path.write_text(f"StartTime, {start!r}\nStopTime, {stop!r}\nStepSize, {step!r}\nRelTol, {relative_tolerance!r}\n")


def knee_run(knee, *args):
    subprocess.run([str(a) for a in (knee, *args)], check=True, capture_output=True)


def knee_references(knee, folder):
    """Winter's kinematics (the inputs) and `knee evaluate`'s outputs on them."""
    inputs, outputs = folder / "winter.csv", folder / "evaluated.csv"
    knee_run(knee, "inputs", ROOT / "data" / "WinterTableA1.txt", "-o", inputs)
    knee_run(knee, "evaluate", inputs, "-o", outputs)
    return read_table(inputs), read_table(outputs)


def simulated(knee, folder, model, inputs, step, outputs, substeps=1):
    """`knee simulate`: the FMU's model run natively (the reference), at
    `step` / `substeps` and read at every `step`. Co-Simulation holds an
    input over a step; Model Exchange's master moves it linearly between
    samples, which a native run at a hundredth of the step follows."""
    given, out = folder / f"{model}_in.csv", folder / f"{model}_simulated_{substeps}.csv"
    write_table(given, inputs)
    knee_run(knee, "simulate", model, "--input", given, "--step", repr(step / substeps), "--outputs",
             ",".join(outputs), "-o", out)
    table = read_table(out)
    rows = slice(0, None, substeps)
    return {"time": inputs["time"], **{n: table[n][rows] for n in outputs}}


def with_every_input(fmu, signals):
    """`signals` and a column at its start value for each other input of
    the FMU: the inputs file names every input."""
    time = signals["time"]
    inputs = [v for v in read_model_description(str(fmu)).modelVariables if v.causality == "input"]
    return {"time": time, **{v.name: signals[v.name] if v.name in signals else float(v.start) + 0.0 * time
                             for v in inputs}}


class Case:
    """One exported FMU of the tree: (FMI version, cs|me, model), its file,
    its inputs (None: it has none), its reference and step, and how close
    a master's integrator comes to the reference (None: bit for bit but
    the last digits)."""

    def __init__(self, version, kind, model, fmu, inputs, reference, step, tolerance=None):
        self.version, self.kind, self.model, self.fmu = version, kind, model, fmu
        self.inputs = None if inputs is None else with_every_input(fmu, inputs)
        self.reference, self.step, self.tolerance = reference, step, tolerance


def cases(fmus, knee, scratch):
    kinematics, evaluated = knee_references(knee, scratch)
    time = kinematics["time"]
    step = float(time[1] - time[0])
    me_reference = {"time": time, **{n: evaluated[n] for n in KNEE_OUTPUTS}}
    # Co-Simulation: the row after a step from t_k holds the outputs of the
    # inputs at t_k; the first row those at the start.
    cs_reference = {"time": time, **{n: np.concatenate([evaluated[n][:1], evaluated[n][:-1]]) for n in KNEE_OUTPUTS}}
    knee_inputs = {"time": time, **{n: kinematics[n] for n in KINEMATICS}}
    record = read_table(ROOT / "modelDescription" / "GaitPlayback" / "resources" / "trial.csv")
    record_step = float(record["time"][1] - record["time"][0])
    # TransfemoralLeg starts with its shank at theta2_start = 0: from the
    # first sample with the thigh flexed the knee starts within its stops.
    first = int(np.argmax(record["theta1"] >= 0.0))
    thigh = {"time": record["time"][first:] - record["time"][first],
             **{n: record[n][first:] for n in ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay"]}}
    leg = {kind: simulated(knee, scratch, "TransfemoralLeg", thigh, record_step, LEG_OUTPUTS, substeps)
           for kind, substeps in [("cs", 1), ("me", ME_SUBSTEPS)]}
    swing_time = np.arange(201) * 0.01
    hip = {"time": swing_time, "hip_torque": HIP_TORQUE * np.sin(2.0 * np.pi * swing_time)}
    free_leg = {kind: simulated(knee, scratch, "TransfemoralFreeLeg", hip, 0.01, FREE_LEG_OUTPUTS, substeps)
                for kind, substeps in [("cs", 1), ("me", ME_SUBSTEPS)]}
    sensed = {"time": record["time"], "knee_angle": record["theta1"] - record["theta2"],
              "knee_velocity": record["omega1"] - record["omega2"], "load": 0.0 * record["time"],
              "thigh_angle": record["theta1"], "thigh_velocity": record["omega1"]}
    controller = simulated(knee, scratch, "KneeController", sensed, record_step, CONTROLLER_OUTPUTS)
    for version, folder in [("2.0", fmus), ("3.0", fmus / "fmi3")]:
        knee_fmu = folder / "TransfemoralKnee.fmu"
        yield Case(version, "cs", "TransfemoralKnee", knee_fmu, knee_inputs, cs_reference, step)
        yield Case(version, "me", "TransfemoralKnee", knee_fmu, knee_inputs, me_reference, step)
        yield Case(version, "cs", "GaitPlayback", folder / "GaitPlayback.fmu", None, record, record_step)
        for kind, tolerance in [("cs", None), ("me", ME_TOLERANCE)]:
            yield Case(version, kind, "TransfemoralLeg", folder / "TransfemoralLeg.fmu", thigh, leg[kind],
                       record_step, tolerance)
            yield Case(version, kind, "TransfemoralFreeLeg", folder / "TransfemoralFreeLeg.fmu", hip,
                       free_leg[kind], 0.01, tolerance)
        yield Case(version, "cs", "KneeController", folder / "KneeController.fmu", sensed, controller, record_step)


def structured(columns):
    names = list(columns)
    return np.array([tuple(row) for row in zip(*(columns[n] for n in names))], dtype=[(n, np.float64) for n in names])


def fmpy_run(case, start, stop):
    signals = None if case.inputs is None else structured(case.inputs)
    result = simulate_fmu(str(case.fmu), fmi_type="CoSimulation" if case.kind == "cs" else "ModelExchange",
                          start_time=start, stop_time=stop, output_interval=case.step, input=signals,
                          relative_tolerance=RELATIVE_TOLERANCE,
                          output=[n for n in case.reference if n != "time"])
    return {n: result[n] for n in result.dtype.names}


def libcosim_run(case, start, stop):
    """libcosim (FMI 2.0 Co-Simulation only): the inputs at a step's start
    through an override manipulator, every output from a time-series
    observer, whose first sample is the initialization's."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    assert start == 0.0, "libcosim starts at 0"
    log_output_level(CosimLogLevel.ERROR)
    nanoseconds = int(round(case.step * 1e9))
    execution = CosimExecution.from_step_size(step_size=nanoseconds)
    slave = execution.add_local_slave(CosimLocalSlave(fmu_path=str(case.fmu), instance_name=case.model))
    variables = {v.name.decode(): v for v in execution.slave_variables(slave)}
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer)
    outputs = [n for n in case.reference if n != "time"]
    integer = {n: variables[n].type == CosimVariableType.INTEGER.value for n in outputs}
    for n in outputs:
        kind = CosimVariableType.INTEGER if integer[n] else CosimVariableType.REAL
        observer.start_time_series(slave, value_reference=variables[n].reference, variable_type=kind)
    steps = int(round((stop - start) / case.step))
    inputs = case.inputs or {"time": np.array([0.0])}
    names = [n for n in inputs if n != "time"]
    references = [variables[n].reference for n in names]
    for n, reference in zip(names, references):
        assert execution.real_initial_value(slave, reference, float(inputs[n][0]))
    for k in range(steps):
        t = k * nanoseconds * 1e-9
        if names:
            manipulator.slave_real_values(slave, references, [float(np.interp(t, inputs["time"], inputs[n]))
                                                              for n in names])
        execution.step()
    columns = {}
    for n in outputs:
        samples = (observer.time_series_integer_samples if integer[n] else observer.time_series_real_samples)
        # libcosimpy 0.0.6 trims a sample per step number 0 it returns, the
        # initialization's included: the last sample is read on its own.
        times, _, values = samples(slave, variables[n].reference, from_step=0, sample_count=steps + 1)
        last_time, _, last = samples(slave, variables[n].reference, from_step=steps, sample_count=1)
        columns.setdefault("time", np.array(times + last_time) * 1e-9)
        columns[n] = np.array(values + last, dtype=float)
    return columns


def importers(case):
    """(importer, its version, run, what its ReadMe says) for a case."""
    yield ("FMPy", fmpy.__version__, fmpy_run,
           f"simulate_fmu of FMPy {fmpy.__version__} with its defaults but the options' start, stop, output "
           f"interval ({case.step} s) and relative tolerance ({RELATIVE_TOLERANCE}).")
    if case.version == "2.0" and case.kind == "cs":
        import libcosimpy.__about__
        version = libcosimpy.__about__.__version__
        yield ("libcosim", version, libcosim_run,
               f"libcosimpy {version} (libcosim): the FMU as a local slave, step {case.step} s in nanoseconds; the "
               "inputs linear between their samples, set before each step by an override manipulator; the outputs "
               "from a time-series observer.")


def write(out, fmus, knee):
    with tempfile.TemporaryDirectory() as scratch:
        for case in cases(fmus, knee, Path(scratch)):
            model, platform = case.model, PLATFORMS[case.version]
            start, stop = float(case.reference["time"][0]), float(case.reference["time"][-1])
            exported = out / "fmus" / case.version / case.kind / platform / TOOL / VERSION / model
            exported.mkdir(parents=True, exist_ok=True)
            shutil.copy(case.fmu, exported / f"{model}.fmu")
            if case.inputs is not None:
                write_table(exported / f"{model}_in.csv", case.inputs)
            write_table(exported / f"{model}_ref.csv", case.reference)
            write_opt(exported / f"{model}_ref.opt", start, stop, case.step, RELATIVE_TOLERANCE)
            interface = "Co-Simulation" if case.kind == "cs" else "Model Exchange"
            closeness = ("Model Exchange's reference is the native run at a hundredth of the step, the inputs "
                         "linear between their samples; FMPy's CVode at the options' relative tolerance comes "
                         f"within {case.tolerance[0]} rad and {case.tolerance[1]} rad/s of it."
                         if case.tolerance else "")
            (exported / "ReadMe.txt").write_text(
                f"{model} {VERSION} ({interface}, FMI {case.version}), exported by build-fmu of the "
                "transfemoral-knee project. The reference is the exporter's own deterministic path "
                f"(examples/cross_check.py says which). {closeness}\n")
            for importer, version, run, readme in importers(case):
                columns = run(case, start, stop)
                imported = (out / "results" / case.version / case.kind / platform / importer / version / TOOL
                            / VERSION / model)
                imported.mkdir(parents=True, exist_ok=True)
                write_table(imported / f"{model}_out.csv", columns)
                (imported / "passed").write_text("")
                (imported / "ReadMe.txt").write_text(readme + "\n")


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
