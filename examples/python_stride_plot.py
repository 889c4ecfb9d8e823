"""The knee and hip torques of subject01's right leg from the Python
package, beside OpenSim's inverse dynamics, as a figure (docs/python.md).

The model's inputs come from `knee analyze` (its inputs.csv: the joint
centres' angles, velocities, accelerations and the measured force at the
centre of pressure, per frame); the package evaluates them with the
subject's segments read from the .osim, and reads OpenSim's ID storage.
OpenSim's `knee_angle_r` grows in extension in gait2354, so its moment is
τ2 with the same sign; the hip's `hip_flexion_r_moment` is τ_hip. The
planar model alone (`knee analyze --no-axes`), as the FMU computes it.

Run: python3 examples/python_stride_plot.py INPUTS.csv MODEL.osim ID.sto
-o FIGURE.svg
"""

import argparse
import json

import numpy as np

import transfemoral_knee as tk


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("inputs", help="knee analyze's inputs.csv")
    parser.add_argument("osim", help="the subject's scaled model (.osim)")
    parser.add_argument("id", help="OpenSim's inverse dynamics (.sto)")
    parser.add_argument("--lengths", type=float, nargs=2, metavar=("L1", "L2"),
                        help="thigh and shank lengths, m (default: the model's)")
    parser.add_argument("-o", "--output", required=True, help="the figure (.svg or .png)")
    args = parser.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas

    inputs = pandas.read_csv(args.inputs)
    params = tk.Params.from_osim(args.osim, leg="right")
    if args.lengths:
        params = params.replace(L1=args.lengths[0], L2=args.lengths[1])
    torques = tk.evaluate(inputs, params, grf_point="inputs")
    opensim = tk.read_storage(args.id).columns
    t = torques["time"].to_numpy()
    figures = {}
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for ax, (ours, theirs, label) in zip(axes, [("tau2", "knee_angle_r_moment", "knee"),
                                               ("tau_hip", "hip_flexion_r_moment", "hip")]):
        reference = np.interp(t, opensim["time"], opensim[theirs])
        inside = (t >= opensim["time"][0]) & (t <= opensim["time"][-1])
        error = torques[ours].to_numpy()[inside] - reference[inside]
        figures[label] = float(np.sqrt(np.mean(error * error)))
        ax.plot(t, torques[ours], label=f"this model ({ours})", color="tab:blue")
        ax.plot(opensim["time"], opensim[theirs], label=f"OpenSim ID ({theirs})", color="tab:orange",
                linestyle="--")
        loaded = inputs["F2"].to_numpy() > 20.0
        ax.fill_between(t, 0, 1, where=loaded, transform=ax.get_xaxis_transform(), color="0.9",
                        label="right foot loaded (F2 > 20 N)")
        ax.set_ylabel(f"{label} torque, N·m")
        ax.set_title(f"subject01, right {label}: RMSE {figures[label]:.2f} N·m over the ID's frames")
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time, s")
    fig.tight_layout()
    fig.savefig(args.output, metadata={"Date": None} if args.output.endswith(".svg") else None)
    print(json.dumps({"rmse": figures, "frames": int(len(t))}))


if __name__ == "__main__":
    main()
