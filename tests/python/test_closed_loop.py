"""`knee analyze --loop` closes the loop natively (the library's plant and
controller models, the FMUs' own code, stepped in Rust): on subject01 its
rows equal bit for bit the same loop over GaitPlayback.fmu (playing the
analysis's inputs.csv through its `record` parameter, natural cubic
spline), TransfemoralLeg.fmu and KneeController.fmu in FMPy, exchanged as
the library does (Gauss–Seidel at 1 ms; α1's derivative from the
playback's output derivative to the plant)."""

import json
import subprocess
import time

import numpy as np

from conftest import ROOT, read_csv, run
from fmu_helpers import Opened

SUB = ROOT / "data" / "opensim-subject01"
SIGNALS = ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay", "F1", "F2", "cop_dx", "cop_dy"]
SEGMENTS = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]
STEP = 1e-3


def fmu_loop(folder, summary, start, end, passive=False, controller=None):
    playback, leg, ctl = (Opened(folder / f"{m}.fmu") for m in ["GaitPlayback", "TransfemoralLeg", "KneeController"])
    try:
        playback.fmu.setupExperiment(startTime=start)
        playback.fmu.enterInitializationMode()
        playback.fmu.setString([playback.vr["record"]], [str(summary["record"])])
        playback.fmu.setInteger([playback.vr["interpolation"]], [3])
        playback.fmu.exitInitializationMode()
        theta1, theta2, omega2 = playback.get("theta1", "theta2", "omega2")
        p = summary["parameters"]
        leg.init(start=start, parameters=dict(theta1=theta1, theta2_start=theta1 - max(theta1 - theta2, 0.0),
                                              omega2_start=omega2, beta2=1.5 if passive else 0.0,
                                              **{k: p[k] for k in SEGMENTS}),
                 integers={"grf_point": 2})
        ctl.init(start=start, parameters={"body_mass": summary["body_mass"], **(controller or {})},
                 integers={"mode": 2 if passive else 1})
        rows = []
        for k in range(int(round((end - start) / STEP))):
            now = start + k * STEP
            values = dict(zip(SIGNALS, playback.get(*SIGNALS)))
            leg.set(**{n: values[n] for n in SIGNALS})
            leg.fmu.setRealInputDerivatives([leg.vr["alpha1"]], [1],
                                            playback.fmu.getRealOutputDerivatives([playback.vr["alpha1"]], [1]))
            angle, velocity = leg.get("knee_angle", "knee_velocity")
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=values["F2"],
                    thigh_angle=values["theta1"], thigh_velocity=values["omega1"])
            ctl.fmu.doStep(now, STEP)
            torque = 0.0 if passive else ctl.get("knee_torque")[0]
            leg.set(knee_torque=torque)
            leg.fmu.doStep(now, STEP)
            playback.fmu.doStep(now, STEP)
            rows.append((now + STEP, leg.get("knee_angle")[0], torque, ctl.fmu.getInteger([ctl.vr["phase"]])[0],
                         ctl.get("gait_phase")[0]))
        return np.array(rows)
    finally:
        for unit in (playback, leg, ctl):
            unit.close()


def test_the_native_loop_is_the_fmu_loop_bit_for_bit(knee, fmu, tmp_path):
    out = tmp_path / "subject01"
    began = time.perf_counter()
    text = run(knee, "analyze", "--markers", SUB / "derived" / "joint_centres.trc", "--grf",
               SUB / "subject01_walk1_grf.mot", "--external-loads", SUB / "subject01_walk1_grf.xml",
               "--osim", SUB / "subject01_simbody.osim", "-o", out, "--loop").stdout
    native_seconds = time.perf_counter() - began
    assert "loop, phase-based knee: RMSE" in text, text
    report = json.loads((out / "loop.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    summary["record"] = out / "inputs.csv"
    (start, end), = report["strides"]
    native = read_csv(out / "loop.csv")
    began = time.perf_counter()
    rows = fmu_loop(fmu.parent, summary, start, end)
    fmpy_seconds = time.perf_counter() - began
    assert len(rows) == len(native["time"])
    for i, column in enumerate(["time", "knee_phase_based", "torque_phase_based", "phase", "gait_phase"]):
        assert np.array_equal(rows[:, i], native[column]), column
    passive = fmu_loop(fmu.parent, summary, start, end, passive=True)
    assert np.array_equal(passive[:, 1], native["knee_passive"])
    # The report's figures are those of its own rows.
    runs = {r["knee"]: r for r in report["runs"]}
    recorded = native["recorded_knee"]
    rmse = np.degrees(np.sqrt(np.mean((native["knee_phase_based"] - recorded) ** 2)))
    assert abs(runs["phase-based"]["rmse_deg"] - rmse) < 1e-9
    assert runs["phase-based"]["phases_per_stride"] == [[1, 2, 3, 4, 1]]
    assert runs["phase-based"]["rmse_deg"] < runs["finite-state"]["rmse_deg"] < runs["passive"]["rmse_deg"]
    # Reported, not asserted (the machines are noisy): the whole analysis
    # with its three native loops against one loop through FMPy.
    print(f"knee analyze --loop {native_seconds:.3f} s, one FMPy loop {fmpy_seconds:.2f} s: "
          f"ratio {fmpy_seconds / native_seconds:.0f}")


def test_a_trial_without_a_complete_stride_says_what_to_pass(knee, tmp_path):
    result = subprocess.run([knee, "analyze", "--markers", SUB / "derived" / "joint_centres.trc", "--grf",
                             SUB / "subject01_walk1_grf.mot", "--external-loads", SUB / "subject01_walk1_grf.xml",
                             "--osim", SUB / "subject01_simbody.osim", "-o", tmp_path, "--end", "1.2", "--loop"],
                            capture_output=True, text=True)
    assert result.returncode != 0
    assert "--loop needs a complete stride (heel strike to the next) and the trial from 0.000 to 1.200 s has none" \
        in result.stderr, result.stderr
    assert "--start, --end" in result.stderr


def test_tuning_fits_the_phase_based_mode_and_writes_a_parameter_set(knee, fmu, tmp_path):
    """--tune fits stiffness, damping and the reference's scale and shift
    on the trial (subject01 has one complete stride: the error is the
    fit's own, said so); the parameter set it writes is valid SSP, and
    KneeController.fmu given it in FMPy's loop walks the stride with the
    RMSE the report states."""
    from fmpy.ssp.ssd import read_ssv
    from lxml import etree
    from test_ssp import schema
    out = tmp_path / "tuned"
    text = run(knee, "analyze", "--markers", SUB / "derived" / "joint_centres.trc", "--grf",
               SUB / "subject01_walk1_grf.mot", "--external-loads", SUB / "subject01_walk1_grf.xml",
               "--osim", SUB / "subject01_simbody.osim", "-o", out, "--loop", "--tune").stdout
    assert "tuned on 1 stride(s)" in text and "the same stride: the trial has one" in text, text
    report = json.loads((out / "loop.json").read_text())
    tuned = report["tuned"]
    defaults = {r["knee"]: r for r in report["runs"]}["phase-based"]
    assert tuned["rmse_fitted_deg"] < defaults["rmse_deg"] - 2.0, (tuned, defaults)
    assert tuned["fit"]["rmse"] <= tuned["fit"]["start_rmse"]
    assert tuned["judged"] == tuned["fitted"] == report["strides"]
    ssv = out / "controller-tuned.ssv"
    schema("SystemStructureParameterValues.xsd").assertValid(etree.parse(str(ssv)))
    values = {p.name: float(p.value) for p in read_ssv(str(ssv)).parameters}
    assert values == {**dict(tuned["fit"]["parameters"]), "body_mass": report["body_mass"]}
    summary = json.loads((out / "summary.json").read_text())
    summary["record"] = out / "inputs.csv"
    (start, end), = report["strides"]
    rows = fmu_loop(fmu.parent, summary, start, end, controller=values)
    recorded = read_csv(out / "loop.csv")["recorded_knee"]
    rmse = np.degrees(np.sqrt(np.mean((rows[:, 1] - recorded) ** 2)))
    assert abs(rmse - tuned["rmse_fitted_deg"]) < 1e-9, (rmse, tuned["rmse_fitted_deg"])


RAJ = ROOT / "data" / "opensim-rajagopal2016-walk"
FIGURES = {
    "loop_subject01.svg": ["--markers", SUB / "derived" / "joint_centres.trc", "--grf", SUB / "subject01_walk1_grf.mot",
                           "--external-loads", SUB / "subject01_walk1_grf.xml", "--osim", SUB / "subject01_simbody.osim"],
    "loop_rajagopal2016.svg": ["--markers", RAJ / "derived" / "joint_centres.trc", "--grf",
                               RAJ / "ExpData" / "grf_walk.mot", "--external-loads", RAJ / "ID" / "grf_walk.xml",
                               "--osim", RAJ / "reference" / "subject_scaled_walk.osim", "--leg", "right"],
    "loop_c3d_sample03.svg": ["--markers", ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d"],
}


def test_the_documents_loop_figures_are_current(knee, tmp_path):
    """docs/controller.md's figures are what `knee analyze --loop --tune`
    draws today (the native loop: the project's own deterministic path),
    the tuned knee among them."""
    for figure, args in FIGURES.items():
        out = tmp_path / figure
        run(knee, "analyze", *args, "-o", out, "--loop", "--tune")
        assert "phase-based, tuned (RMSE " in (out / "loop.svg").read_text()
        committed = ROOT / "docs" / "figures" / figure
        assert committed.read_bytes() == (out / "loop.svg").read_bytes(), \
            f"{committed} is stale: run knee analyze … --loop --tune and copy its loop.svg there"
