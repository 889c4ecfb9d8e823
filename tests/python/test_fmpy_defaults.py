"""FMPy's `simulate_fmu` with its defaults, as a new user runs it: Model
Exchange with CVode (which evaluates the model a little past the stop time
and interpolates back), Euler, and Co-Simulation, on Winter's record and on
subject01's trial. No message may reach the log, and the outputs are
`knee evaluate`'s (docs/reliability.md, "Past the stop time").

GaitPlayback declares Co-Simulation only (a recorded trial has no
continuous-time form the master could integrate), so its default run is
Co-Simulation; FMPy refuses to run it as Model Exchange by itself."""

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import ROOT, read_csv, run
from fmu_helpers import OUTPUTS

SUBJECT01 = ROOT / "data" / "opensim-subject01"


@pytest.fixture(scope="module")
def subject01_inputs(knee, tmp_path_factory):
    """The trial's inputs.csv and torques.csv (`knee analyze` on the committed
    joint centres), and the parameters it used."""
    import json

    out = tmp_path_factory.mktemp("subject01")
    run(knee, "analyze", "--markers", SUBJECT01 / "derived" / "joint_centres.trc",
        "--grf", SUBJECT01 / "subject01_walk1_grf.mot",
        "--external-loads", SUBJECT01 / "subject01_walk1_grf.xml",
        "--osim", SUBJECT01 / "subject01_simbody.osim", "--leg", "right", "--no-axes", "-o", out)
    parameters = json.loads((out / "summary.json").read_text())["parameters"]
    start = {k: parameters[k] for k in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]} | {"grf_point": 2}
    return out / "inputs.csv", read_csv(out / "torques.csv"), start


def signals_of(columns):
    names = list(columns)
    signals = np.zeros(len(columns["time"]), dtype=[(n, float) for n in names])
    for n in names:
        signals[n] = columns[n]
    return signals


def winter_case(knee, winter_kinematics, tmp_path):
    path, columns = winter_kinematics
    columns = dict(columns) | {"beta2": np.full(len(columns["time"]), 0.6),
                               "F1": np.full(len(columns["time"]), 150.0),
                               "F2": np.full(len(columns["time"]), 500.0)}
    ref = tmp_path / "winter-ref.csv"
    run(knee, "evaluate", path, "--beta2", 0.6, "--f1", 150.0, "--f2", 500.0, "-o", ref)
    return signals_of(columns), read_csv(ref), {}


def simulate_quietly(capsys, fmu, **options):
    """simulate_fmu with FMPy's own logger, which prints every message the FMU
    logs as '[STATUS] text'; returns the result and asserts nothing was logged."""
    capsys.readouterr()
    result = simulate_fmu(fmu, **options)
    printed = capsys.readouterr().out
    logged = [line for line in printed.splitlines() if line.startswith("[")]
    assert logged == [], "\n".join(logged[:5])
    return result


@pytest.mark.parametrize("trial", ["winter", "subject01"])
@pytest.mark.parametrize("fmi_type,solver", [("ModelExchange", None), ("ModelExchange", "Euler"),
                                             ("CoSimulation", None)])
def test_simulate_fmu_with_its_defaults_runs_quietly_and_gives_knee_evaluate(
        fmu, knee, winter_kinematics, subject01_inputs, tmp_path, capsys, trial, fmi_type, solver):
    if trial == "winter":
        signals, ref, start = winter_case(knee, winter_kinematics, tmp_path)
    else:
        path, ref, start = subject01_inputs
        signals = signals_of(read_csv(path))
    t = signals["time"]
    # The output grid on the record's samples, so that the outputs can be
    # compared with `knee evaluate`'s rows; the solver is FMPy's default
    # (CVode) unless named.
    options = dict(fmi_type=fmi_type, start_time=t[0], stop_time=t[-1], input=signals, output=OUTPUTS,
                   start_values=start, output_interval=t[1] - t[0])
    if solver:
        options |= dict(solver=solver, step_size=t[1] - t[0])
    result = simulate_quietly(capsys, fmu, **options)
    if fmi_type == "CoSimulation":
        # the outputs at t[k+1] are those of the inputs at t[k] (zero-order hold)
        ref = {name: np.concatenate([ref[name][:1], ref[name][:-1]]) for name in OUTPUTS} | {"time": ref["time"]}
    # FMPy's output grid: the times of the record (to rounding), where the
    # interpolated inputs are the record's own.
    keep = np.isin(np.round(result["time"], 9), np.round(ref["time"], 9))
    assert keep.sum() >= len(ref["time"]) - 1
    at = np.searchsorted(np.round(ref["time"], 9), np.round(result["time"][keep], 9))
    for name in OUTPUTS:
        err = np.max(np.abs(result[name][keep] - ref[name][at]))
        assert err <= 1e-10, f"{name}: max error {err} N.m"


def test_gait_playback_with_fmpy_defaults_runs_quietly(playback, capsys):
    result = simulate_quietly(capsys, playback, stop_time=1.0)
    assert len(result) > 10
