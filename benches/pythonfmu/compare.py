"""TransfemoralKnee.fmu against the same model written with PythonFMU
(knee_slave.py): first the outputs (the same C host, benches/c/step_timing.c,
drives both with the same inputs and parameters), then the co-simulation
step time of each from that host. (Not through FMPy: a PythonFMU FMU loaded
into a Python process embeds a second interpreter, which crashes at exit.) Benchmark tooling for docs/performance.md;
run it with benches/pythonfmu/run.sh, after `cargo run --release -p build-fmu`.
"""

import json
import os
import pathlib
import subprocess
import sys
import sysconfig

import fmpy
import numpy as np
from fmpy.model_description import read_model_description

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORK = ROOT / "target" / "pythonfmu"
OURS = ROOT / "target" / "fmu" / "TransfemoralKnee.fmu"
INPUTS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2",
          "hip_ax", "hip_ay", "beta2", "F1", "F2"]
OUTPUTS = ["tau1", "tau2"]
PARAMETERS = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]


def build_python_fmu():
    WORK.mkdir(parents=True, exist_ok=True)
    pythonfmu = pathlib.Path(sys.executable).with_name("pythonfmu")
    subprocess.run([str(pythonfmu), "build", "-f", str(ROOT / "benches/pythonfmu/knee_slave.py"),
                    "-d", str(WORK)], check=True, stdout=subprocess.DEVNULL)
    return WORK / "TransfemoralKneePy.fmu"


def vrs(description, names):
    by_name = {v.name: v.valueReference for v in description.modelVariables}
    return [by_name[n] for n in names]


def extract(fmu):
    """The FMU unpacked (once) and its model description."""
    extracted = pathlib.Path(fmpy.extract(str(fmu), unzipdir=str(WORK / (fmu.stem + "-extracted"))))
    return extracted, read_model_description(str(extracted))


def run_host(host, unpacked, steps, resources, parameters="", outputs_csv=None):
    """Runs the C host on an unpacked FMU; returns nanoseconds per step."""
    extracted, description = unpacked
    library = extracted / "binaries" / "linux64" / (description.coSimulation.modelIdentifier + ".so")
    uri = (extracted / "resources").as_uri() if resources else "-"
    args = [str(host), str(library), description.guid, uri, str(steps),
            ",".join(map(str, vrs(description, INPUTS))),
            ",".join(map(str, vrs(description, OUTPUTS)))]
    if outputs_csv:
        args += [parameters or "-", str(outputs_csv)]
    env = dict(os.environ)
    if resources:
        # PythonFMU's library leaves the Python symbols to the host process:
        # preload the interpreter, with this environment's packages on its path.
        env["LD_PRELOAD"] = str(pathlib.Path(sysconfig.get_config_var("LIBDIR"))
                                / sysconfig.get_config_var("LDLIBRARY"))
        env["PYTHONPATH"] = sysconfig.get_path("purelib")
    out = subprocess.run(args, check=True, capture_output=True, text=True, env=env).stdout
    fields = dict(item.split("=") for item in out.split())
    return float(fields["ns_per_step"])


def main():
    if not OURS.exists():
        sys.exit(f"{OURS} is missing: run `cargo run --release -p build-fmu` first")
    ours_fmu, python_fmu = extract(OURS), extract(build_python_fmu())
    description, python_description = ours_fmu[1], python_fmu[1]
    host = WORK / "step_timing"
    headers = pathlib.Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["cc", "-std=c11", "-O2", "-Wall", "-Werror", f"-I{headers}", str(ROOT / "benches/c/step_timing.c"),
                    "-ldl", "-lm", "-o", str(host)], check=True)

    # The same model? Both FMUs with our parameter values on the same inputs.
    start = {v.name: v.start for v in description.modelVariables if v.name in PARAMETERS}
    parameters = ",".join(f"{vr}={start[name]}" for name, vr in
                          zip(PARAMETERS, vrs(python_description, PARAMETERS)))
    ours_csv, python_csv = WORK / "outputs-ours.csv", WORK / "outputs-python.csv"
    run_host(host, ours_fmu, 1024, resources=False, outputs_csv=ours_csv)
    run_host(host, python_fmu, 1024, resources=True, parameters=parameters, outputs_csv=python_csv)
    a, b = np.loadtxt(ours_csv, delimiter=","), np.loadtxt(python_csv, delimiter=",")
    worst = float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))))
    print(f"outputs: {len(a)} steps, max relative difference {worst:.2e}")
    if a.shape != b.shape or worst > 1e-9:
        sys.exit("the two FMUs disagree: the comparison would not be of the same model")

    ours = run_host(host, ours_fmu, 2_000_000, resources=False)
    python = run_host(host, python_fmu, 20_000, resources=True)
    report = {"TransfemoralKnee.fmu ns/step": round(ours, 1),
              "PythonFMU ns/step": round(python, 1),
              "ratio": round(python / ours),
              "python": sysconfig.get_python_version(),
              "outputs max relative difference": worst}
    print(json.dumps(report, indent=2))
    (WORK / "compare.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
