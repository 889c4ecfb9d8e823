"""Every call shape of docs/performance.md through the C host
benches/c/call_shapes.c: each shape in a process of its own, its cost per
step as a multiple of the bare knee equations in C measured in the same
process. Prints the table (markdown) of the doc.

Run: python3 benches/call_shapes.py [--runs N] [--steps N] [--instructions]
(--instructions: instructions per step and per floor evaluation, counted by
valgrind's callgrind, which on a shared machine repeat where times do not)
(it builds the FMU's library with the packaging's cargo invocation, and
needs a C compiler and FMPy's FMI 2.0 headers: the tests' .venv has them).
"""

import argparse
import json
import pathlib
import random
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORK = ROOT / "target" / "call-shapes"
DESCRIPTION = ROOT / "modelDescription" / "modelDescription.xml"
LIBRARY = ROOT / "target" / "fmu-release" / "libtransfemoral_knee_fmu.so"
# The host's input order (host_gait_rows in benches/c/host.h).
INPUTS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2",
          "hip_ax", "hip_ay", "beta2", "F1", "F2", "cop_dx", "cop_dy"]
PARAMETERS = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]
TORQUES = ["tau1", "tau2"]


def variables():
    root = ET.parse(DESCRIPTION).getroot()
    return root.get("guid"), [(v.get("name"), int(v.get("valueReference")), v.get("causality"))
                              for v in root.iter("ScalarVariable")]


def shapes(variables):
    """(label, interface, input names in the order they are set, one|each, output names)."""
    by_reference = [name for name, _, causality in sorted(variables, key=lambda v: v[1])
                    if causality == "input"]
    outputs = [name for name, _, causality in sorted(variables, key=lambda v: v[1])
               if causality == "output"]
    shuffled = list(by_reference)
    random.Random(2026).shuffle(shuffled)
    eleven = [n for n in by_reference if n not in ("cop_dx", "cop_dy")]
    without_beta2 = [n for n in eleven if n != "beta2"]
    kinematic = eleven[:8]
    n = len(by_reference)
    return [
        (f"all {n} inputs in value-reference order, one call", "cs", by_reference, "one", TORQUES),
        ("the 11 inputs without cop_dx, cop_dy, one call", "cs", eleven, "one", TORQUES),
        ("the 10 inputs without beta2 (nor cop_dx, cop_dy), one call", "cs", without_beta2, "one", TORQUES),
        ("the 8 kinematic inputs, one call", "cs", kinematic, "one", TORQUES),
        (f"all {n} inputs in reverse order, one call", "cs", by_reference[::-1], "one", TORQUES),
        (f"all {n} inputs shuffled, one call", "cs", shuffled, "one", TORQUES),
        ("F1 and F2 only, one call", "cs", ["F1", "F2"], "one", TORQUES),
        ("the 11 inputs as 11 calls of one value each", "cs", eleven, "each", TORQUES),
        (f"all {n} inputs as {n} calls of one value each", "cs", by_reference, "each", TORQUES),
        (f"all {n} inputs in one call, fmi2GetReal of all {len(outputs)} outputs", "cs",
         by_reference, "one", outputs),
        (f"Model Exchange: fmi2SetTime, all {n} inputs in one call, tau1 and tau2", "me",
         by_reference, "one", TORQUES),
        ("Model Exchange: fmi2SetTime, the 11 inputs as 11 calls", "me", eleven, "each", TORQUES),
        (f"Model Exchange: all {n} inputs in one call, all {len(outputs)} outputs", "me",
         by_reference, "one", outputs),
    ]


def fmi_headers():
    for python in (ROOT / ".venv" / "bin" / "python", pathlib.Path(sys.executable)):
        if python.exists():
            found = subprocess.run(
                [str(python), "-c", "import fmpy, pathlib; print(pathlib.Path(fmpy.__file__).parent / 'c-code')"],
                capture_output=True, text=True)
            if found.returncode == 0:
                return found.stdout.strip()
    sys.exit("FMPy's FMI 2.0 headers are needed: run the tests once (they make .venv) or pip install fmpy")


def instructions_per_row(command, what):
    """Instructions of one row of a loop: two lengths, so that start-up cancels."""
    counts = []
    for steps in (100_000, 200_000):
        run = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                              *command(steps, what)], check=True, capture_output=True, text=True)
        counts.append(int(re.search(r"Collected : (\d+)", run.stderr).group(1)))
    return round((counts[1] - counts[0]) / 100_000)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2, help="processes per shape (each its own column)")
    parser.add_argument("--steps", type=int, default=1_000_000, help="steps per timed loop")
    parser.add_argument("--instructions", action="store_true",
                        help="count instructions (valgrind) instead of timing")
    parser.add_argument("--json", type=pathlib.Path, help="also write the figures here")
    args = parser.parse_args()

    subprocess.run(["cargo", "rustc", "--quiet", "--profile", "fmu-release", "--lib", "-p", "transfemoral-knee-fmu",
                    "--crate-type", "cdylib"], cwd=ROOT, check=True)
    WORK.mkdir(parents=True, exist_ok=True)
    host = WORK / "call_shapes"
    subprocess.run(["cc", "-std=c11", "-O2", "-Wall", "-Werror", f"-I{fmi_headers()}",
                    str(ROOT / "benches" / "c" / "call_shapes.c"), "-ldl", "-lm", "-o", str(host)], check=True)

    guid, table = variables()
    vr = {name: reference for name, reference, _ in table}
    position = {name: i for i, name in enumerate(INPUTS)}
    vr_list = lambda names: ",".join(str(vr[n]) for n in names)  # noqa: E731
    results = []
    if args.instructions:
        print("| call shape | instructions per step | floor | step / floor |")
        print("|---|---|---|---|")
    else:
        print(f"| call shape | {' | '.join('step / floor' for _ in range(args.runs))} | floor (ns) |")
        print(f"|---|{'---|' * args.runs}---|")
    for label, interface, inputs, calls, outputs in shapes(table):
        command = lambda steps, *what: [  # noqa: E731
            str(host), str(LIBRARY), guid, interface, str(steps), vr_list(INPUTS), vr_list(PARAMETERS),
            ",".join(str(position[n]) for n in inputs) or "-", calls, vr_list(outputs), *what]
        if args.instructions:
            per_row = {what: instructions_per_row(command, what) for what in ("floor", "calls")}
            results.append({"shape": label, "instructions": per_row})
            print(f"| {label} | {per_row['calls']} | {per_row['floor']} | "
                  f"{per_row['calls'] / per_row['floor']:.2f} |", flush=True)
            continue
        ratios, floors = [], []
        for _ in range(args.runs):
            out = subprocess.run(command(args.steps), check=True, capture_output=True, text=True).stdout
            fields = {k: float(v) for k, v in (item.split("=") for item in out.split())}
            ratios.append(fields["ratio"])
            floors.append(fields["floor_ns"])
        results.append({"shape": label, "ratios": ratios, "floor_ns": floors})
        print(f"| {label} | {' | '.join(f'{r:.2f}' for r in ratios)} | "
              f"{' / '.join(f'{f:.1f}' for f in floors)} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
