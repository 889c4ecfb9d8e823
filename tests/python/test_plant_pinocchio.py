"""`knee plant` (the leg's forward dynamics) against an independent
rigid-body engine: Pinocchio's CRBA mass matrix and RNEA bias on the planar
leg of test_rigid_body_engine.py (prismatic hip x, y with the hip's
acceleration prescribed; revolute hip and knee), on 2000 random states with
hip accelerations, damping, a spring and the ground reaction force, in both
configurations (the thigh prescribed, both segments free)."""

import numpy as np
import pinocchio as pin
import pytest

from conftest import read_csv, run
from test_rigid_body_engine import planar_leg

STATES = 2000


def accelerations(p, s, thigh, beta2, stiffness, rest):
    """(α1, α2) of one state: the revolute rows of M a + b = τ + Jᵀf solved
    with the hip's acceleration given (and, prescribed, the thigh's)."""
    model, hip, knee = planar_leg(p)
    data = model.createData()
    q = np.array([0.1, -0.2, s["theta1"], s["theta2"] - s["theta1"]])
    v = np.array([0.3, 0.5, s["omega1"], s["omega2"] - s["omega1"]])
    pin.forwardKinematics(model, data, q)
    at = data.oMi[knee].act(np.array([0.0, -p["L2"], 0.0]))
    force = np.array([s["F1"], s["F2"], 0.0])
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[knee] = data.oMi[knee].actInv(pin.Force(force, np.cross(at, force)))
    # The torques the motion needs with the revolute joints unaccelerated:
    # the hip's acceleration, Coriolis, gravity, the force.
    bias = pin.rnea(model, data, q, v, np.array([s["hip_ax"], s["hip_ay"], 0.0, 0.0]), fext)
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    flexion = s["theta1"] - s["theta2"]
    knee_joint = s["knee_torque"] + stiffness * (flexion - rest) - beta2 * s["omega2"]
    hip_joint = s["hip_torque"] - p["beta1"] * s["omega1"] - beta2 * s["omega2"]
    if thigh == "prescribed":
        a_knee = (knee_joint - bias[3] - mass[3, 2] * s["alpha1"]) / mass[3, 3]
        return s["alpha1"], s["alpha1"] + a_knee
    a = np.linalg.solve(mass[2:, 2:], np.array([hip_joint, knee_joint]) - bias[2:])
    return a[0], a[0] + a[1]


@pytest.mark.parametrize("thigh", ["prescribed", "free"])
def test_knee_plant_matches_pinocchio(knee, tmp_path, thigh):
    rng = np.random.default_rng(7 if thigh == "free" else 8)
    L1, L2 = rng.uniform(0.25, 0.5), rng.uniform(0.3, 0.55)
    p = {
        "m1": rng.uniform(4, 12), "r1": rng.uniform(0.3, 0.6) * L1, "I1": rng.uniform(0.03, 0.2), "L1": L1,
        "m2": rng.uniform(2, 6), "r2": rng.uniform(0.3, 0.7) * L2, "I2": rng.uniform(0.03, 0.2), "L2": L2,
        "g": 9.81, "beta1": rng.uniform(0, 1),
    }
    beta2, stiffness, rest = 0.7, 35.0, 0.15
    n = STATES
    cols = {
        "theta1": rng.uniform(-1.5, 1.5, n), "theta2": rng.uniform(-1.5, 1.5, n),
        "omega1": rng.uniform(-8, 8, n), "omega2": rng.uniform(-8, 8, n),
        "alpha1": rng.uniform(-60, 60, n),
        "hip_ax": rng.uniform(-5, 5, n), "hip_ay": rng.uniform(-5, 5, n),
        "F1": rng.uniform(-300, 300, n), "F2": rng.uniform(0, 900, n),
        "knee_torque": rng.uniform(-60, 60, n), "hip_torque": rng.uniform(-120, 120, n),
    }
    states = tmp_path / "states.csv"
    with open(states, "w") as f:
        f.write(",".join(cols) + "\n")
        for i in range(n):
            f.write(",".join(repr(float(c[i])) for c in cols.values()) + "\n")
    out = tmp_path / "alpha.csv"
    flags = [f"--{k}={v!r}" for k, v in p.items()]
    run(knee, "plant", states, "-o", out, "--thigh", thigh, "--beta2", beta2,
        "--stiffness", stiffness, "--rest-flexion", rest, *flags)
    got = read_csv(out)
    worst = 0.0
    for i in range(n):
        s = {k: c[i] for k, c in cols.items()}
        a1, a2 = accelerations(p, s, thigh, beta2, stiffness, rest)
        worst = max(worst, abs(got["alpha1"][i] - a1), abs(got["alpha2"][i] - a2))
    assert worst <= 1e-9, f"largest difference {worst:.3e} rad/s²"


def test_knee_plant_names_a_missing_column_and_a_bad_value(knee, tmp_path):
    import subprocess
    bad = tmp_path / "bad.csv"
    bad.write_text("theta1,theta2,omega1\n0,0,0\n")
    r = subprocess.run([str(knee), "plant", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and "no column omega2" in r.stderr and "theta1, theta2, omega1" in r.stderr
    bad.write_text("theta1,theta2,omega1,omega2\n0,0,x,0\n")
    r = subprocess.run([str(knee), "plant", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and "row 2, column omega1" in r.stderr and "not a finite number" in r.stderr


@pytest.mark.parametrize("unit, thigh", [("TransfemoralLeg", "prescribed"), ("TransfemoralFreeLeg", "free")])
def test_the_leg_fmus_derivatives_match_pinocchio(fmu, unit, thigh):
    """fmi2GetDerivatives (Model Exchange, the knee free) of TransfemoralLeg
    (the thigh prescribed) and TransfemoralFreeLeg (both segments free,
    the hip torque in) on 2000 random states with hip accelerations, the
    damper, a spring, the force at the foot point and the torques, against
    Pinocchio's CRBA and RNEA."""
    from ctypes import POINTER, c_double
    from fmu_helpers import Opened
    rng = np.random.default_rng(9 if thigh == "prescribed" else 10)
    L1, L2 = rng.uniform(0.25, 0.5), rng.uniform(0.3, 0.55)
    p = {
        "m1": rng.uniform(4, 12), "r1": rng.uniform(0.3, 0.6) * L1, "I1": rng.uniform(0.03, 0.2), "L1": L1,
        "m2": rng.uniform(2, 6), "r2": rng.uniform(0.3, 0.7) * L2, "I2": rng.uniform(0.03, 0.2), "L2": L2,
        "g": 9.81, "beta1": rng.uniform(0, 1),
    }
    beta2, stiffness, rest = 0.7, 35.0, 0.15
    prescribed = thigh == "prescribed"
    leg = Opened(fmu.parent / f"{unit}.fmu", kind="ModelExchange")
    start = {"theta1": 0.5} if prescribed else {"theta1_start": 0.5}
    inputs = ["hip_ax", "hip_ay", "F1", "F2", "knee_torque"]
    inputs += ["theta1", "omega1", "alpha1"] if prescribed else ["hip_torque"]
    n = 2 if prescribed else 4
    try:
        leg.init(parameters=dict(p, beta2=beta2, stiffness=stiffness, rest_flexion=rest, **start))
        leg.fmu.enterContinuousTimeMode()
        worst = 0.0
        for _ in range(STATES):
            s = {"theta1": rng.uniform(-1.5, 1.5), "theta2": rng.uniform(-1.5, 1.5), "omega1": rng.uniform(-8, 8),
                 "omega2": rng.uniform(-8, 8), "alpha1": rng.uniform(-60, 60), "hip_ax": rng.uniform(-5, 5),
                 "hip_ay": rng.uniform(-5, 5), "F1": rng.uniform(-300, 300), "F2": rng.uniform(0, 900),
                 "knee_torque": rng.uniform(-60, 60), "hip_torque": rng.uniform(-120, 120)}
            leg.set(**{k: s[k] for k in inputs})
            names = ["theta2", "omega2"] if prescribed else ["theta1", "theta2", "omega1", "omega2"]
            x, derivatives = np.array([s[k] for k in names]), np.zeros(n)
            leg.fmu.setContinuousStates(x.ctypes.data_as(POINTER(c_double)), n)
            leg.fmu.getDerivatives(derivatives.ctypes.data_as(POINTER(c_double)), n)
            alpha1, alpha2 = accelerations(p, s, thigh, beta2, stiffness, rest)
            expected = [s["omega2"], alpha2] if prescribed else [s["omega1"], s["omega2"], alpha1, alpha2]
            worst = max(worst, np.abs(derivatives - expected).max())
        assert worst <= 1e-9, f"largest difference {worst:.3e} rad/s²"
    finally:
        leg.close()
