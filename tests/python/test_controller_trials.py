"""KneeController walks every walking trial the project has, closed around
TransfemoralLeg.fmu as a new user would close it: Winter's stride at 0.8,
1 and 1.2 times its cadence, OpenSim's subject01 and Rajagopal2016 walk,
the C3D sample 03 (and sample 06, a crouched knee, measured and not
held), each from its first heel strike to its next (the one
complete stride), the thigh as cubic splines of the trial's record (`knee
inputs` or `knee analyze`), its hip accelerations and, where it has one,
its force at the centre of pressure (grf_point = 2); the plant is the
subject's (`knee analyze`'s segments), the controller's defaults with only
`body_mass` set. Scored against the trial's own knee:

- each trial's normal-gait floor: Winter's normal knee curve, stride-
  normalised and shifted by at most ±10 % of the stride to fit best (no
  controller that tracks a normal curve without knowing the patient comes
  closer);
- the phase-based mode (the default) within 5° of that floor, below the
  passive knee's RMSE in the same loop (β2 = 1.5 on the plant, no torque),
  largest difference ≤ 25°, the phases once in gait order; the same with
  IMU noise on the thigh (σ 0.01 rad, 0.1 rad/s);
- the finite-state mode (the hand-calibrated baseline) measured beside it.

docs/controller.md has the table these runs print."""

import json

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from conftest import ROOT, WINTER, read_csv, run
from fmu_helpers import Opened

DATA = ROOT / "data"
WINTER_STRIDE = (24, 93)  # rows of heel strike and the next (frames 25, 94)
NOISE = (0.01, 0.1)  # σ of θ1 (rad) and ω1 (rad/s)
SEGMENTS = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]


def at_cadence(w, c):
    """Winter's record at c times its cadence: time over c, rates times c,
    accelerations times c²."""
    out = dict(w)
    out["time"] = w["time"] / c
    for k in ["omega1", "omega2"]:
        out[k] = w[k] * c
    for k in ["alpha1", "alpha2", "hip_ax", "hip_ay"]:
        out[k] = w[k] * c * c
    return out


class Trial:
    def __init__(self, name, record, start, end, segments=None, mass=None, held=True):
        self.name, self.record, self.start, self.end = name, record, start, end
        self.segments, self.mass, self.held = segments, mass, held


@pytest.fixture(scope="module")
def winter(winter_kinematics):
    return winter_kinematics[1]


@pytest.fixture(scope="module")
def trials(knee, winter, tmp_path_factory):
    out = tmp_path_factory.mktemp("trials")
    found = []
    for c in [0.8, 1.0, 1.2]:
        w = at_cadence(winter, c)
        found.append(Trial(f"Winter x{c}", w, w["time"][WINTER_STRIDE[0]], w["time"][WINTER_STRIDE[1]]))
    sub, raj = DATA / "opensim-subject01", DATA / "opensim-rajagopal2016-walk"
    analyses = {
        "subject01": ["--markers", sub / "derived" / "joint_centres.trc", "--grf", sub / "subject01_walk1_grf.mot",
                      "--external-loads", sub / "subject01_walk1_grf.xml", "--osim", sub / "subject01_simbody.osim"],
        "Rajagopal2016": ["--markers", raj / "derived" / "joint_centres.trc", "--grf", raj / "ExpData" / "grf_walk.mot",
                          "--external-loads", raj / "ID" / "grf_walk.xml",
                          "--osim", raj / "reference" / "subject_scaled_walk.osim", "--leg", "right"],
        "C3D sample 03": ["--markers", DATA / "c3d-samples" / "sample_03_gait-pig.c3d"],
        # Helen Hayes markers (the hip from the pelvis), its stride closed by
        # the motion; a knee flexed 27–58° throughout, 22° from Winter's
        # curve: measured, not held to the bounds of a near-normal gait.
        "C3D sample 06": ["--markers", DATA / "c3d-samples" / "sample_06_newwalk.c3d"],
    }
    for name, args in analyses.items():
        folder = out / name.replace(" ", "_")
        run(knee, "analyze", *args, "-o", folder)
        summary = json.loads((folder / "summary.json").read_text())
        strikes = [t for kind, t in summary["events"] if kind == "heel strike"]
        found.append(Trial(name, read_csv(folder / "inputs.csv"), strikes[0], strikes[1],
                           summary["parameters"], summary["body_mass"], held=name != "C3D sample 06"))
    return found


def floor(trial, winter):
    """The normal-gait floor (rad): Winter's stride-normalised knee against
    the trial's over its stride, at the best shift within ±10 %."""
    r, (hs, hs2) = trial.record, (trial.start, trial.end)
    keep = (r["time"] >= hs) & (r["time"] <= hs2)
    knee = (r["theta1"] - r["theta2"])[keep]
    stride = (r["time"][keep] - hs) / (hs2 - hs)
    a, b = WINTER_STRIDE
    normal = (winter["theta1"] - winter["theta2"])[a:b + 1]
    u = np.linspace(0.0, 1.0, normal.size)
    return min(np.sqrt(np.mean((np.interp((stride + shift) % 1.0, u, normal) - knee) ** 2))
               for shift in np.linspace(-0.1, 0.1, 81))


def walk(leg, controller, trial, mode=1, passive=False, noise=None, h=1e-3):
    """The loop (Gauss–Seidel at h): the plant's knee and the thigh (with
    `noise`) to the controller, its torque to the plant's step. Returns
    rows of (time, knee angle, phase)."""
    r = trial.record
    signals = ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay"]
    force = trial.segments is not None
    if force:
        signals += ["F1", "F2", "cop_dx", "cop_dy"]
    splines = {c: CubicSpline(r["time"], r[c]) for c in signals}
    hs = trial.start
    plant, ctl = Opened(leg), Opened(controller)
    rng = np.random.default_rng(1)
    try:
        theta1 = float(splines["theta1"](hs))
        # The prosthesis cannot hyperextend: a recorded knee below 0 starts on its stop.
        knee0 = max(float(np.interp(hs, r["time"], r["theta1"] - r["theta2"])), 0.0)
        parameters = dict(theta1=theta1, theta2_start=theta1 - knee0,
                          omega2_start=float(np.interp(hs, r["time"], r["omega2"])),
                          beta2=1.5 if passive else 0.0, **{k: trial.segments[k] for k in SEGMENTS} if force else {})
        plant.init(start=hs, parameters=parameters, integers={"grf_point": 2} if force else {})
        ctl.init(start=hs, parameters={"body_mass": trial.mass} if trial.mass else {}, integers={"mode": mode})
        rows = []
        for j in range(int(round((trial.end - hs) / h))):
            now = hs + j * h
            values = {c: float(s(now)) for c, s in splines.items()}
            plant.set(**values)
            plant.fmu.setRealInputDerivatives([plant.vr["alpha1"]], [1], [float(splines["alpha1"](now, 1))])
            angle, velocity = plant.get("knee_angle", "knee_velocity")
            thigh, thigh_velocity = values["theta1"], values["omega1"]
            if noise:
                thigh += rng.normal() * noise[0]
                thigh_velocity += rng.normal() * noise[1]
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=values.get("F2", 0.0),
                    thigh_angle=thigh, thigh_velocity=thigh_velocity)
            ctl.fmu.doStep(now, h)
            plant.set(knee_torque=0.0 if passive else ctl.get("knee_torque")[0])
            plant.fmu.doStep(now, h)
            rows.append((now + h, plant.get("knee_angle")[0], ctl.fmu.getInteger([ctl.vr["phase"]])[0]))
        return np.array(rows)
    finally:
        plant.close()
        ctl.close()


def scored(trial, rows):
    """RMSE and largest difference (°) against the trial's knee, where the
    largest is (as a fraction of the stride), and the phases in order."""
    r = trial.record
    recorded = np.interp(rows[:, 0], r["time"], r["theta1"] - r["theta2"])
    error = np.degrees(rows[:, 1] - recorded)
    worst = int(np.argmax(np.abs(error)))
    phases = rows[:, 2].astype(int)
    order = [int(p) for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
    return (float(np.sqrt(np.mean(error ** 2))), float(abs(error[worst])),
            float((rows[worst, 0] - trial.start) / (trial.end - trial.start)), order)


def test_the_phase_based_defaults_walk_every_trial(fmu, trials, winter):
    leg, controller = fmu.parent / "TransfemoralLeg.fmu", fmu.parent / "KneeController.fmu"
    lines, failures = [], []
    for trial in trials:
        normal = np.degrees(floor(trial, winter))
        phase = scored(trial, walk(leg, controller, trial))
        noisy = scored(trial, walk(leg, controller, trial, noise=NOISE))
        passive = scored(trial, walk(leg, controller, trial, mode=2, passive=True))
        finite = scored(trial, walk(leg, controller, trial, mode=2))
        lines.append(f"| {trial.name} | {normal:.2f} | {phase[0]:.2f} | {phase[1]:.1f} at {100 * phase[2]:.0f} % | "
                     f"{noisy[0]:.2f} | {finite[0]:.2f} ({finite[1]:.1f}, {len(finite[3])} phases) | {passive[0]:.2f} |")
        for label, (rmse, largest, _, order) in [("defaults", phase), ("with IMU noise", noisy)]:
            # Once through the phases in gait order; the next heel strike may close the stride.
            in_order = order[:4] == [1, 2, 3, 4] and order[4:] in ([], [1])
            if trial.held and not (rmse <= normal + 5.0 and rmse < passive[0] and largest <= 25.0 and in_order):
                failures.append(f"{trial.name} {label}: RMSE {rmse:.2f}° (floor {normal:.2f}°, passive "
                                f"{passive[0]:.2f}°), largest {largest:.1f}°, phases {order}")
    print("\n".join(lines))
    assert not failures, "\n".join(failures + lines)
    # docs/controller.md's table is these runs (FMPy stepping the project's
    # own FMUs with a seeded noise: a deterministic path), row by row.
    doc = (ROOT / "docs" / "controller.md").read_text().splitlines()
    start = next(i for i, line in enumerate(doc) if line.startswith("| trial | floor (°)"))
    shown = [line.split(" | ", 1)[1] for line in doc[start + 2:start + 2 + len(lines)]]
    assert shown == [line.split(" | ", 1)[1] for line in lines], "docs/controller.md is stale:\n" + "\n".join(lines)
