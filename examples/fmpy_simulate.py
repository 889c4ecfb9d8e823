"""Simulate TransfemoralKnee.fmu as Co-Simulation with FMPy on Winter's gait
kinematics and plot the knee torque against the desired trajectory (the same
model with beta2 = F1 = F2 = 0, as in the paper).

    cargo run --release -p build-fmu            # builds target/fmu/TransfemoralKnee.fmu
    target/release/knee inputs data/WinterTableA1.txt -o target/winter.csv
    .venv/bin/python examples/fmpy_simulate.py target/winter.csv --beta2 0.3 --f1 200 --f2 400

FMPy holds each input constant over a communication step, so the output
sampled at t[k+1] belongs to the inputs at t[k]; both curves share that lag.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
KINEMATICS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay"]


def simulate(fmu, kinematics, beta2, f1, f2):
    n = len(kinematics)
    signals = np.zeros(n, dtype=[(name, float) for name in ["time", *KINEMATICS, "beta2", "F1", "F2"]])
    for name in ["time", *KINEMATICS]:
        signals[name] = kinematics[name]
    signals["beta2"], signals["F1"], signals["F2"] = beta2, f1, f2
    dt = kinematics["time"][1] - kinematics["time"][0]
    return simulate_fmu(fmu, fmi_type="CoSimulation", start_time=kinematics["time"][0],
                        stop_time=kinematics["time"][-1], step_size=dt, output_interval=dt,
                        input=signals, output=["tau2", "knee_angle"])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kinematics", help="CSV from `knee inputs`")
    parser.add_argument("--fmu", default=ROOT / "target/fmu/TransfemoralKnee.fmu")
    parser.add_argument("--beta2", type=float, default=0.3, help="knee friction, N.m.s/rad")
    parser.add_argument("--f1", type=float, default=0.0, help="horizontal ground reaction force, N")
    parser.add_argument("--f2", type=float, default=0.0, help="vertical ground reaction force, N")
    parser.add_argument("-o", "--output", default=ROOT / "target/fmpy_tau2.png", help="figure (PNG)")
    args = parser.parse_args()

    kinematics = np.genfromtxt(args.kinematics, delimiter=",", names=True)
    actual = simulate(str(args.fmu), kinematics, args.beta2, args.f1, args.f2)
    desired = simulate(str(args.fmu), kinematics, 0.0, 0.0, 0.0)
    error = actual["tau2"] - desired["tau2"]
    span = desired["tau2"].max() - desired["tau2"].min()
    nrmse = 100.0 * np.sqrt(np.mean(error**2)) / span
    print(f"NRMSE over the record: {nrmse:.4f} % (beta2 = {args.beta2}, F1 = {args.f1} N, F2 = {args.f2} N)")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(desired["time"], desired["tau2"], label="desired (beta2 = F1 = F2 = 0)")
    ax.plot(actual["time"], actual["tau2"], label=f"beta2 = {args.beta2}, F1 = {args.f1} N, F2 = {args.f2} N")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("knee torque tau2 (N.m)")
    ax.set_title(f"TransfemoralKnee.fmu in FMPy (Co-Simulation), NRMSE {nrmse:.2f} %")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=9)
    fig.tight_layout()
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.output, dpi=120)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
