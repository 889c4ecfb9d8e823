"""`knee analyze --loop --loop-package`: a trial as a ready closed loop.
The package holds the trial's record (time 0 at its first heel strike),
GaitPlayback.fmu with it embedded, the plant and the controller as built,
and TransfemoralLegLoop.ssp with the trial's parameter sets bound; its
report is the same loop run natively on that record. Masters run the
package as shipped: libcosim applies the bindings itself and exchanges in
initialization, so it walks the native loop's stride; FMPy's SSP runner
(given the bindings, which it does not read) leaves every connector at 0
for the first step, a transient the test measures."""

import csv
import json
import subprocess
import zipfile

import numpy as np
import pytest
from lxml import etree

from conftest import ROOT, read_csv, run
from test_ssp import schema

SUB = ROOT / "data" / "opensim-subject01"
SUBJECT01 = ["--markers", SUB / "derived" / "joint_centres.trc", "--grf", SUB / "subject01_walk1_grf.mot",
             "--external-loads", SUB / "subject01_walk1_grf.xml", "--osim", SUB / "subject01_simbody.osim"]
C3D03 = ["--markers", ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d"]
SETS = {"playback": "playback", "leg": "leg", "controller": "controller"}


@pytest.fixture(scope="module", params=["subject01", "c3d03"])
def package(request, knee, fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param)
    args = SUBJECT01 if request.param == "subject01" else C3D03
    text = run(knee, "analyze", *args, "-o", out, "--loop", "--loop-package", "--fmus", fmu.parent).stdout
    directory = out / "loop-package"
    extracted = out / "extracted"
    with zipfile.ZipFile(directory / "TransfemoralLegLoop.ssp") as z:
        z.extractall(extracted)
    return out, directory, extracted, text


def scored_rmse(knee, recorded, time, report):
    """The knee angle's RMSE against the record over the report's scored
    strides, degrees."""
    (a, _), (_, b) = report["scored"][0], report["scored"][-1]
    window = (time >= a) & (time <= b)
    return np.degrees(np.sqrt(np.mean((knee - recorded)[window] ** 2)))


def test_the_package_holds_the_trial_its_fmus_and_valid_ssp(package, fmu):
    from fmpy.validation import validate_fmu
    out, directory, extracted, text = package
    assert "wrote " + str(directory / "TransfemoralLegLoop.ssp") in text, text
    names = set(zipfile.ZipFile(directory / "TransfemoralLegLoop.ssp").namelist())
    assert {"SystemStructure.ssd", "PassiveKnee.ssd", "resources/GaitPlayback.fmu", "resources/TransfemoralLeg.fmu",
            "resources/KneeController.fmu", "resources/playback.ssv", "resources/leg.ssv",
            "resources/controller.ssv", "resources/leg-passive.ssv", "resources/controller-passive.ssv"} == names
    for ssd in ["SystemStructure.ssd", "PassiveKnee.ssd"]:
        schema("SystemStructureDescription.xsd").assertValid(etree.parse(str(extracted / ssd)))
    for ssv in (extracted / "resources").glob("*.ssv"):
        schema("SystemStructureParameterValues.xsd").assertValid(etree.parse(str(ssv)))
    # The plant and the controller are the built FMUs, byte for byte; the
    # playback embeds the record, which starts the loop at 0.
    for name in ["TransfemoralLeg", "KneeController"]:
        assert (directory / f"{name}.fmu").read_bytes() == (fmu.parent / f"{name}.fmu").read_bytes()
        assert (extracted / "resources" / f"{name}.fmu").read_bytes() == (fmu.parent / f"{name}.fmu").read_bytes()
    record = (directory / "loop-record.csv").read_text()
    with zipfile.ZipFile(directory / "GaitPlayback.fmu") as z:
        assert z.read("resources/trial.csv").decode() == record
    assert validate_fmu(str(directory / "GaitPlayback.fmu")) == []
    report = json.loads((directory / "loop.json").read_text())
    assert report["strides"][0][0] == 0.0
    original = json.loads((out / "loop.json").read_text())
    heel_strike = original["strides"][0][0]
    inputs = read_csv(out / "inputs.csv")
    shifted = read_csv(directory / "loop-record.csv")
    np.testing.assert_allclose(shifted["time"], inputs["time"] - heel_strike, rtol=0, atol=1e-12)
    assert np.array_equal(shifted["theta1"], inputs["theta1"])
    # The native report on the shifted record is the trial's own loop.
    for mine, theirs in zip(report["runs"], original["runs"]):
        assert abs(mine["rmse_deg"] - theirs["rmse_deg"]) < 0.01, (mine, theirs)
    with open(directory / "loop-record.csv") as f:
        assert next(csv.reader(f))[0] == "time"


def test_the_bindings_are_the_trials(package):
    from fmpy.ssp.ssd import read_ssv
    out, directory, extracted, _ = package
    summary = json.loads((out / "summary.json").read_text())
    leg = {p.name: p.value for p in read_ssv(str(extracted / "resources" / "leg.ssv")).parameters}
    for segment in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]:
        assert float(leg[segment]) == summary["parameters"][segment]
    assert int(leg["grf_point"]) == 2 and float(leg["beta2"]) == 0.0
    record = read_csv(directory / "loop-record.csv")
    at = int(np.argmin(np.abs(record["time"])))
    assert abs(float(leg["theta1"]) - record["theta1"][at]) < 0.02
    controller = {p.name: float(p.value) for p in read_ssv(str(extracted / "resources" / "controller.ssv")).parameters}
    assert controller == {"body_mass": summary["body_mass"]}
    playback = {p.name: int(p.value) for p in read_ssv(str(extracted / "resources" / "playback.ssv")).parameters}
    assert playback == {"interpolation": 3}


def test_libcosim_walks_the_package_as_the_native_loop(package):
    """libcosim applies the SSD's bindings and exchanges in initialization:
    its knee stays within 1 degree of the native loop's at every step, and
    its RMSE within 0.1 degree of the report's."""
    from test_leg_loop_ssp import libcosim_run
    _, directory, extracted, _ = package
    report = json.loads((directory / "loop.json").read_text())
    native = read_csv(directory / "loop.csv")
    knee = libcosim_run(extracted, "leg", ["knee_angle"], len(native["time"]))[:, 0]
    difference = np.degrees(np.abs(knee - native["knee_phase_based"]))
    rmse = scored_rmse(knee, native["recorded_knee"], native["time"], report)
    phase_based = report["runs"][0]
    print(f"libcosim: RMSE {rmse:.2f} deg (native {phase_based['rmse_deg']:.2f}), "
          f"largest difference from the native loop {difference.max():.2f} deg")
    assert difference.max() < 1.0
    assert abs(rmse - phase_based["rmse_deg"]) < 0.1


def test_fmpy_walks_the_package_after_its_first_step_transient(package):
    """FMPy's SSP runner takes the bindings as a parameter set (named
    element.variable) and holds every connector at 0 until after the first
    step: the plant's first step sees a thigh at 0 and the controller a
    knee at 0. After 0.2 s the knee is back on the native loop's (within
    1 degree); its RMSE stays within 1 degree of the report's."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    _, directory, extracted, _ = package
    report = json.loads((directory / "loop.json").read_text())
    native = read_csv(directory / "loop.csv")
    parameter_set = read_ssv(str(extracted / "resources" / "leg.ssv"))
    parameter_set.parameters = []
    for element, file in SETS.items():
        for p in read_ssv(str(extracted / "resources" / f"{file}.ssv")).parameters:
            p.name = f"{element}.{p.name}"
            parameter_set.parameters.append(p)
    stop = report["strides"][-1][1]
    result = simulate_ssp(str(directory / "TransfemoralLegLoop.ssp"), stop_time=stop, step_size=1e-3,
                          parameter_set=parameter_set)
    # FMPy's row at t holds the values after the step from t.
    knee = np.interp(native["time"], result["time"] + 1e-3, result["leg.knee_angle"])
    difference = np.degrees(np.abs(knee - native["knee_phase_based"]))
    rmse = scored_rmse(knee, native["recorded_knee"], native["time"], report)
    phase_based = report["runs"][0]
    print(f"FMPy: RMSE {rmse:.2f} deg (native {phase_based['rmse_deg']:.2f}), largest difference from the "
          f"native loop {difference.max():.2f} deg, after 0.2 s {difference[native['time'] > 0.2].max():.2f} deg")
    assert difference[native["time"] > 0.2].max() < 1.0
    assert abs(rmse - phase_based["rmse_deg"]) < 1.0


def test_without_the_fmus_the_package_says_how_to_build_them(knee, tmp_path):
    result = subprocess.run([str(a) for a in [knee, "analyze", *SUBJECT01, "-o", tmp_path, "--loop",
                                              "--loop-package", "--fmus", tmp_path / "nowhere"]],
                            capture_output=True, text=True)
    assert result.returncode != 0
    assert "nowhere/GaitPlayback.fmu does not exist: build the FMUs with `cargo run --release -p build-fmu`" \
        in result.stderr, result.stderr
    assert "--fmus" in result.stderr
