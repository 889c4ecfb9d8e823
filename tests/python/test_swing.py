"""`knee swing`, the passive swing study, against an independent reference:
docs/model.md's τ2 row solved for the shank's acceleration in numpy (the knee
damper β2 (ω2 − ω1), a spring, the hip's accelerations), the thigh moving
as Winter's record between its samples (its acceleration, the hip's and
the torque linear from one sample to the next, the angle and velocity
following from each sample), integrated by SciPy's DOP853 from toe-off
with the knee reaching full extension as an event; and the record itself
for the round trip."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import run

# The paper's segments (docs/model.md, Table 1), as `knee swing` uses by default.
P = dict(m2=3.46, r2=0.2576, I2=0.108, L1=0.314, g=9.81)
# Winter's right toe-off (frame 70) and next heel strike (frame 97), 0-based.
TOE_OFF, HEEL_STRIKE = 69, 96
SUBSTEPS = 10  # the study's output points per record interval


def read_table(path):
    """A CSV's columns by their exact header names (knee names carry "=" and
    "·"): numbers as float arrays (empty: NaN), the `knee` column as text."""
    import csv
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {name: [r[name] for r in rows] if name == "knee" else
            np.array([float(r[name]) if r[name] else np.nan for r in rows]) for name in rows[0]}


def inputs_at(w, k, tau):
    """The thigh and hip at `tau` after sample k (docs/model.md's record, the
    study's interpolation), and the slope of the torque's hold."""
    h = w["time"][k + 1] - w["time"][k]
    jerk = (w["alpha1"][k + 1] - w["alpha1"][k]) / h
    theta1 = w["theta1"][k] + tau * (w["omega1"][k] + tau * (w["alpha1"][k] / 2 + tau * jerk / 6))
    omega1 = w["omega1"][k] + tau * (w["alpha1"][k] + tau * jerk / 2)
    lin = lambda c: w[c][k] + (w[c][k + 1] - w[c][k]) / h * tau  # noqa: E731
    return theta1, omega1, lin("alpha1"), lin("hip_ax"), lin("hip_ay")


def shank_acceleration(theta1, omega1, alpha1, ax, ay, theta2, omega2, beta2, stiffness, P=P):
    d = theta1 - theta2
    tau2 = stiffness * d
    rhs = (tau2 - P["m2"] * P["L1"] * P["r2"] * np.cos(d) * alpha1 + P["m2"] * P["L1"] * P["r2"] * np.sin(d) * omega1**2
           - P["m2"] * P["r2"] * (ax * np.cos(theta2) + ay * np.sin(theta2)) - P["m2"] * P["g"] * P["r2"] * np.sin(theta2)
           - beta2 * (omega2 - omega1))
    return rhs / (P["I2"] + P["m2"] * P["r2"] ** 2)


def reference_swing(w, beta2, stiffness, P=P, swing=(TOE_OFF, HEEL_STRIKE)):
    """The knee flexion on the study's output grid up to the first time the
    knee reaches full extension, and that time (None: not in the swing)."""
    toe_off, heel_strike = swing
    t0 = w["time"][toe_off]
    x = [w["theta2"][toe_off], w["omega2"][toe_off]]
    grid, flexion = [0.0], [w["theta1"][toe_off] - x[0]]
    for k in range(toe_off, heel_strike):
        h = w["time"][k + 1] - w["time"][k]

        def f(tau, s):
            th1, om1, al1, ax, ay = inputs_at(w, k, tau)
            return [s[1], shank_acceleration(th1, om1, al1, ax, ay, s[0], s[1], beta2, stiffness, P)]

        def extended(tau, s):
            return inputs_at(w, k, tau)[0] - s[0]
        extended.terminal, extended.direction = True, -1
        taus = h * np.arange(1, SUBSTEPS + 1) / SUBSTEPS
        sol = solve_ivp(f, (0.0, h), x, method="DOP853", rtol=1e-12, atol=1e-13, events=extended, dense_output=True)
        for tau in taus:
            if tau > sol.t[-1]:
                return np.array(grid), np.array(flexion), w["time"][k] - t0 + sol.t_events[0][0]
            grid.append(w["time"][k] - t0 + tau)
            flexion.append(inputs_at(w, k, tau)[0] - sol.sol(tau)[0])
        # At the next sample the thigh is the record's again (the plant's
        # inputs are set anew there), the shank's state carries on.
        x = sol.y[:, -1]
    return np.array(grid), np.array(flexion), None


@pytest.fixture(scope="module")
def swing(knee, tmp_path_factory):
    out = tmp_path_factory.mktemp("swing")
    table, trajectories = out / "swing.csv", out / "trajectories.csv"
    run(knee, "swing", "--beta2", "0,1.5", "--stiffness", "0,10", "-o", table, "--trajectories", trajectories,
        "--figure", out / "swing.svg")
    return read_table(table), read_table(trajectories), out


def test_the_passive_swings_equal_the_scipy_reference(swing, winter_kinematics):
    """Each knee's flexion on the output grid within 1e-9 rad of DOP853
    (RK4 on 0.48 ms substeps), up to the time the knee reaches full
    extension, which agrees within 1e-9 s."""
    rows, trajectories, _ = swing
    _, w = winter_kinematics
    names = [n for n in trajectories if n not in ("time_after_toe_off", "round trip")]
    assert names == ["beta2 = 0", "beta2 = 1.5", "beta2 = 0, stiffness = 10 N·m/rad about 0 rad",
                     "beta2 = 1.5, stiffness = 10 N·m/rad about 0 rad"]
    knees = [(0.0, 0.0), (1.5, 0.0), (0.0, 10.0), (1.5, 10.0)]
    extension_times = rows["full_extension_time_s"][1:5]
    for name, (beta2, stiffness), extended_at in zip(names, knees, extension_times):
        grid, flexion, locked = reference_swing(w, beta2, stiffness)
        n = len(grid)
        assert np.abs(trajectories["time_after_toe_off"][:n] - grid).max() <= 1e-12
        error = np.abs(trajectories[name][:n] - flexion).max()
        assert error <= 1e-9, (name, error)
        if locked is None:
            assert np.isnan(extended_at), name
        else:
            assert abs(extended_at - locked) <= 1e-9, (name, extended_at, locked)
    # The springless knees do not reach full extension before heel strike.
    assert np.isnan(extension_times[:2]).all()
    assert not np.isnan(extension_times[2:]).any()


def test_the_figures_are_those_of_the_trajectories_and_the_record(swing, winter_kinematics):
    """Peak flexion and its time, the angle at heel strike and the errors
    against the record, recomputed from the trajectories and the record."""
    rows, trajectories, _ = swing
    _, w = winter_kinematics
    recorded = w["theta1"][TOE_OFF:HEEL_STRIKE + 1] - w["theta2"][TOE_OFF:HEEL_STRIKE + 1]
    assert rows["knee"][0] == "recorded"
    # The record's peak: the vertex of the parabola through its three highest samples.
    i = int(np.argmax(recorded))
    times = w["time"][TOE_OFF:HEEL_STRIKE + 1] - w["time"][TOE_OFF]
    a, b, c = np.polyfit(times[i - 1:i + 2], recorded[i - 1:i + 2], 2)
    assert rows["peak_time_s"][0] == pytest.approx(-b / (2 * a), abs=1e-9)
    assert rows["peak_flexion_deg"][0] == pytest.approx(np.degrees(c - b * b / (4 * a)), abs=1e-9)
    assert rows["flexion_at_heel_strike_deg"][0] == pytest.approx(np.degrees(recorded[-1]), abs=1e-12)
    for i, name in enumerate(["beta2 = 0", "beta2 = 1.5"], start=1):
        phi = trajectories[name]
        at_samples = phi[::SUBSTEPS]
        assert rows["peak_flexion_deg"][i] == pytest.approx(np.degrees(phi.max()), abs=0.01)
        assert rows["peak_flexion_deg"][i] >= np.degrees(phi.max()) - 1e-9
        assert rows["flexion_at_heel_strike_deg"][i] == pytest.approx(np.degrees(phi[-1]), abs=1e-12)
        rmse = np.degrees(np.sqrt(np.mean((at_samples - recorded) ** 2)))
        assert rows["rmse_deg"][i] == pytest.approx(rmse, rel=1e-12)
    # What the passive knee does against Winter's swing (docs/forward-dynamics.md):
    # undamped it over-flexes by 5°, damped to the record's peak it ends the
    # swing 8.7° short of extension.
    assert rows["peak_flexion_deg"][1] - rows["peak_flexion_deg"][0] == pytest.approx(5.3, abs=0.1)
    assert rows["peak_flexion_deg"][2] == pytest.approx(rows["peak_flexion_deg"][0], abs=0.2)
    assert rows["flexion_at_heel_strike_deg"][2] == pytest.approx(8.7, abs=0.1)


def test_the_round_trip_gives_the_record_back(swing, winter_kinematics):
    """The record's own inverse torque (β2 = 0.3) drives the plant back
    along the recorded knee angle: within 0.25° over the swing (measured
    0.19°; what is left is the record's finite differences, which are
    second order in its 14.3 ms step, not the plant)."""
    rows, trajectories, _ = swing
    _, w = winter_kinematics
    recorded = w["theta1"][TOE_OFF:HEEL_STRIKE + 1] - w["theta2"][TOE_OFF:HEEL_STRIKE + 1]
    error = np.degrees(np.abs(trajectories["round trip"][::SUBSTEPS] - recorded))
    assert rows["knee"][-1] == "round trip"
    assert rows["max_error_deg"][-1] == pytest.approx(error.max(), rel=1e-12)
    assert error.max() <= 0.25, error.max()


def test_the_figure_is_written(swing):
    _, _, out = swing
    svg = (out / "swing.svg").read_text()
    assert "passive swing from toe-off" in svg and "recorded" in svg


def test_a_knee_analyze_output_gives_its_swing_and_its_segments(knee, tmp_path):
    """On subject01 (`knee analyze`): the swing between the samples nearest
    to the summary's first toe-off and next heel strike, the segment values
    of the summary, against the same reference."""
    import json
    from conftest import ROOT, read_csv
    s = ROOT / "data" / "opensim-subject01"
    out = tmp_path / "subject01"
    run(knee, "analyze", "--markers", s / "derived" / "joint_centres.trc", "--grf", s / "subject01_walk1_grf.mot",
        "--external-loads", s / "subject01_walk1_grf.xml", "--osim", s / "subject01_simbody.osim", "--leg", "right",
        "-o", out)
    summary = json.loads((out / "summary.json").read_text())
    w = read_csv(out / "inputs.csv")
    stride = summary["strides"][0]
    swing = tuple(int(np.argmin(np.abs(w["time"] - stride[e]))) for e in ["toe_off", "next_heel_strike"])
    run(knee, "swing", "--analyzed", out, "--beta2", "0.5", "-o", tmp_path / "t.csv", "--trajectories", tmp_path / "x.csv")
    rows, trajectories = read_table(tmp_path / "t.csv"), read_table(tmp_path / "x.csv")
    recorded = w["theta1"][swing[0]:swing[1] + 1] - w["theta2"][swing[0]:swing[1] + 1]
    assert rows["flexion_at_heel_strike_deg"][0] == pytest.approx(np.degrees(recorded[-1]), abs=1e-12)
    p = {k: summary["parameters"][k] for k in ["m2", "r2", "I2", "L1"]} | {"g": summary["parameters"]["g"]}
    grid, flexion, locked = reference_swing(w, 0.5, 0.0, p, swing)
    # This knee reaches full extension (and, the stop not holding it,
    # flexes again) before heel strike.
    assert locked is not None
    assert rows["full_extension_time_s"][1] == pytest.approx(locked, abs=1e-9)
    error = np.abs(trajectories["beta2 = 0.5"][:len(grid)] - flexion).max()
    assert error <= 1e-9, error


@pytest.mark.parametrize("args, words", [
    (["--beta2", "-1"], ["beta2 = -1.0", "not negative"]),
    (["--beta2", "0,-0.5"], ["beta2 = -0.5"]),
    (["--beta2", "nan"], ["beta2 = NaN"]),
    (["--stiffness", "inf"], ["stiffness = inf"]),
    (["--analyzed", "/nonexistent/run"], ["/nonexistent/run/summary.json", "knee analyze -o"]),
])
def test_bad_settings_are_refused_with_what_to_pass(knee, args, words):
    import subprocess
    result = subprocess.run([str(knee), "swing", *args], capture_output=True, text=True)
    assert result.returncode == 1, result
    for word in words:
        assert word in result.stderr, (word, result.stderr)


@pytest.mark.parametrize("args, figure", [
    ([], "swing_dampers.svg"),
    (["--beta2", "0.5,1,1.5", "--stiffness", "3"], "swing_spring.svg"),
])
def test_the_document_quotes_the_study_and_its_figures_are_current(knee, tmp_path, args, figure):
    """docs/forward-dynamics.md's tables are what `knee swing` prints today
    and its figures what it draws (the project's own deterministic path)."""
    from conftest import ROOT
    doc = (ROOT / "docs" / "forward-dynamics.md").read_text()
    printed = run(knee, "swing", *args, "--figure", tmp_path / figure).stdout.splitlines()
    # The header and the rows; the spring's table leaves out the round trip.
    for line in printed[1:-2] if not args else printed[1:-3]:
        assert line.rstrip() in doc, line
    committed = ROOT / "docs" / "figures" / figure
    assert committed.read_bytes() == (tmp_path / figure).read_bytes(), \
        f"{committed} is stale: run `knee swing {' '.join(args)} --figure docs/figures/{figure}`"
