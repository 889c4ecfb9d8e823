"""`analyze` equals `knee analyze`'s files: inputs.csv, torques.csv and
stride.csv bit for bit, summary.json value for value, on an OpenSim trial
(.trc, .mot, ExternalLoads, a scaled model, OpenSim's ID), Rajagopal2016's
(its knee slides), a C3D (its plates, events and estimated body mass) and
Winter's markers; its errors name the keyword that changes them, never a
flag of the CLI."""

import json
import os

import numpy as np
import pytest

import transfemoral_knee as tk
from conftest import ROOT, SUBJECT01, WINTER, read_csv, run

RAJAGOPAL = ROOT / "data" / "opensim-rajagopal2016-walk"
PIG = ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d"

# (name, CLI flags, analyze's keywords): the same analysis both ways.
CASES = [
    ("subject01", ["--markers", SUBJECT01 / "derived" / "joint_centres.trc",
                   "--grf", SUBJECT01 / "subject01_walk1_grf.mot",
                   "--external-loads", SUBJECT01 / "subject01_walk1_grf.xml",
                   "--osim", SUBJECT01 / "subject01_simbody.osim",
                   "--compare", SUBJECT01 / "reference" / "inverse_dynamics_0.4-1.6s.sto", "--per-kg"],
     dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", grf=SUBJECT01 / "subject01_walk1_grf.mot",
          external_loads=SUBJECT01 / "subject01_walk1_grf.xml", osim=SUBJECT01 / "subject01_simbody.osim",
          compare=SUBJECT01 / "reference" / "inverse_dynamics_0.4-1.6s.sto", per_kg=True)),
    ("rajagopal2016", ["--markers", RAJAGOPAL / "derived" / "joint_centres.trc",
                       "--grf", RAJAGOPAL / "ExpData" / "grf_walk.mot",
                       "--external-loads", RAJAGOPAL / "ID" / "grf_walk.xml",
                       "--osim", RAJAGOPAL / "reference" / "subject_scaled_walk.osim",
                       "--compare", RAJAGOPAL / "reference" / "inverse_dynamics.sto"],
     dict(markers=RAJAGOPAL / "derived" / "joint_centres.trc", grf=RAJAGOPAL / "ExpData" / "grf_walk.mot",
          external_loads=RAJAGOPAL / "ID" / "grf_walk.xml", osim=RAJAGOPAL / "reference" / "subject_scaled_walk.osim",
          compare=RAJAGOPAL / "reference" / "inverse_dynamics.sto")),
    ("subject01-planar-left", ["--markers", SUBJECT01 / "derived" / "joint_centres.trc",
                               "--grf", SUBJECT01 / "subject01_walk1_grf.mot",
                               "--grf-force", "1_ground_force_v", "--leg", "left", "--no-axes",
                               "--beta2", 0.4, "--m1", 8.5, "--friction-model", "relative", "--no-filter"],
     dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", grf=SUBJECT01 / "subject01_walk1_grf.mot",
          grf_force="1_ground_force_v", leg="left", axes=False, beta2=0.4,
          overrides={"m1": 8.5, "friction_model": "relative"}, filter=False)),
    ("rajagopal2016-segments", ["--markers", RAJAGOPAL / "derived" / "joint_centres.trc",
                                "--grf", RAJAGOPAL / "ExpData" / "grf_walk.mot",
                                "--external-loads", RAJAGOPAL / "ID" / "grf_walk.xml",
                                "--osim", RAJAGOPAL / "reference" / "subject_scaled_walk.osim", "--filter", "segments"],
     dict(markers=RAJAGOPAL / "derived" / "joint_centres.trc", grf=RAJAGOPAL / "ExpData" / "grf_walk.mot",
          external_loads=RAJAGOPAL / "ID" / "grf_walk.xml", osim=RAJAGOPAL / "reference" / "subject_scaled_walk.osim",
          filter="segments")),
    ("pig", ["--markers", PIG], dict(markers=PIG)),
    ("pig-mass", ["--markers", PIG, "--mass", 60, "--events-from-force", "--grf-lowpass", 30, "--per-kg"],
     dict(markers=PIG, mass=60.0, events_from_force=True, grf_lowpass=30.0, per_kg=True)),
    ("winter", ["--markers", WINTER, "--no-force", "--start", 0.1, "--end", 1.5],
     dict(markers=WINTER, no_force=True, start=0.1, end=1.5)),
]


def bits(values):
    return np.ascontiguousarray(values, dtype=np.float64).tobytes()


def assert_same_columns(ours, file):
    assert list(ours) == list(file), (list(ours), list(file))
    for name, values in file.items():
        assert bits(ours[name]) == bits(values), name


def assert_notes_differ_only_in_the_hint(ours, cli):
    """The same sentences; where a note says what to change, the CLI names
    a flag and the package a keyword."""
    assert len(ours) == len(cli), (ours, cli)
    for a, b in zip(ours, cli):
        if a == b:
            continue
        shared = len(os.path.commonprefix([a, b]))
        assert "--" in b[shared:] and "--" not in a, (a, b)
        assert "=" in a[shared:], (a, b)


@pytest.mark.parametrize("name,flags,keywords", CASES, ids=[c[0] for c in CASES])
def test_analyze_equals_knee_analyze(tmp_path, name, flags, keywords):
    run("analyze", *flags, "-o", tmp_path)
    analysis = tk.analyze(**keywords)
    assert_same_columns(analysis.inputs, read_csv(tmp_path / "inputs.csv"))
    assert_same_columns(analysis.torques, read_csv(tmp_path / "torques.csv"))
    if (tmp_path / "stride.csv").exists():
        assert_same_columns(analysis.stride, read_csv(tmp_path / "stride.csv"))
    else:
        assert analysis.stride is None
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert_notes_differ_only_in_the_hint(analysis.summary.pop("notes"), summary.pop("notes"))
    assert analysis.summary == summary
    parameters = summary["parameters"]
    for symbol in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]:
        assert getattr(analysis.params, symbol) == parameters[symbol], symbol
    assert analysis.params.grf_point == parameters["grf_point"].replace("-", "_")


def test_the_analysis_object():
    """What the object gives besides the files: the reference at the frames,
    the events and strides, the RMSEs, a DataFrame."""
    a = tk.analyze(**CASES[0][2])
    time = a.torques["time"]
    assert a.reference["file"].endswith("inverse_dynamics_0.4-1.6s.sto")
    covered = tk.read_storage(a.reference["file"]).columns["time"]
    inside = (time >= covered[0]) & (time <= covered[-1])
    assert abs(covered[0] - 0.4) < 1e-6 and abs(covered[-1] - 1.6) < 1e-6 and inside.sum() > 50
    assert np.isfinite(a.reference["knee"][inside]).all() and np.isnan(a.reference["knee"][~inside]).all()
    stride = a.strides[0]
    assert [kind for kind, t in a.events if stride["heel_strike"] <= t <= stride["next_heel_strike"]] == \
        ["heel strike", "toe-off", "heel strike"]
    assert 1.0 < a.knee_rmse["stride"] < 2.0
    assert a.body_mass == 72.6
    frame = a.to_pandas("stride")
    assert list(frame.columns[:3]) == ["percent", "knee_torque_per_kg", "hip_torque_per_kg"]
    assert len(frame) == 101
    with pytest.raises(tk.KneeError, match="table 'frames'"):
        a.to_pandas("frames")


def test_a_note_names_the_keyword_that_changes_it():
    notes = tk.analyze(markers=PIG).notes
    assert any("events_from_force=True" in n for n in notes), notes
    assert any("pass mass=KG or osim=FILE" in n for n in notes), notes
    assert any("pass vertical= to choose" in n for n in notes), notes
    assert not any("--" in n for n in notes), notes


@pytest.mark.parametrize("keywords,words", [
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc"),
     ["joint_centres.trc: no ground reaction force for the right foot", "grf=FILE", "no_force=True"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", grf=SUBJECT01 / "subject01_walk1_grf.mot"),
     ["which force set is the right foot's", "external_loads=FILE.xml or grf_force=PREFIX"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", grf=SUBJECT01 / "subject01_walk1_grf.mot",
          external_loads=SUBJECT01 / "subject01_walk1_grf.xml", stride=3),
     ["stride 3: the trial has 1 complete stride of the right foot; pass stride=1"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", grf=SUBJECT01 / "subject01_walk1_grf.mot",
          external_loads=SUBJECT01 / "subject01_walk1_grf.xml", per_kg=True),
     ["torques per kg need the body mass", "pass mass=KG or osim=FILE"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, marker_unit="mm"),
     ["the thigh is 0.0005 m long", "pass marker_unit=\"m\""]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True,
          osim=SUBJECT01 / "subject01_walk1_grf.xml"),
     ["cannot take the right leg's segments", "pass mass=KG", "overrides with m1"]),
    (dict(markers=ROOT / "data" / "c3d-samples" / "sample_26_Walking_Hybrid_1_1.c3d"),
     ["no joint centres of the right leg by the usual names", "nor the pelvis and lateral markers",
      "name the joint centres with hip=, knee=, ankle="]),
    (dict(markers=RAJAGOPAL / "derived" / "joint_centres.trc", grf=RAJAGOPAL / "ExpData" / "grf_walk.mot",
          external_loads=RAJAGOPAL / "ID" / "grf_walk.xml", compare=RAJAGOPAL / "reference" / "inverse_dynamics.sto"),
     ["knee_angle_r_moment runs against the model's knee torque", "as osim="]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, mass=5.0),
     ["body mass 5: a body mass in kg between 10 and 300"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, leg="middle"),
     ["leg=\"middle\": expected \"right\" or \"left\""]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, forward="w"),
     ["forward=\"w\""]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, overrides={"m3": 1.0}),
     ["overrides: no parameter m3; the parameters are m1"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, overrides={"m1": -1.0}),
     ["m1"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, mass=60.0,
          osim=SUBJECT01 / "subject01_simbody.osim"),
     ["osim= and mass= both give the segments"]),
    (dict(markers=SUBJECT01 / "derived" / "joint_centres.trc", no_force=True, hip_axis="RIGHT HIP AXIS"),
     ["pass both hip_axis= and knee_axis="]),
    (dict(markers=ROOT / "data" / "no-such-trial.trc"), ["no-such-trial.trc"]),
], ids=lambda v: None if isinstance(v, dict) else v[0][:40])
def test_an_error_names_the_keyword_never_a_flag(keywords, words):
    with pytest.raises(tk.KneeError) as raised:
        tk.analyze(**keywords)
    message = str(raised.value)
    for w in words:
        assert w in message, message
    assert "--" not in message, message
    # Nothing is left broken: the next analysis runs.
    assert len(tk.analyze(markers=WINTER, no_force=True).torques["time"]) > 0
