"""Rajagopal2016's walking trial, the second OpenSim subject, end to end:
OpenSim 4.6's Scale (both of the pipeline's stages), IK (through
examples/opensim_joint_centres.py, which writes the joint centres, the
joints' flexion axes and the knee's slide) and ID on the IK result, run
afresh; `knee analyze` against that ID within the bounds of
docs/real-data.md; the fresh run against the committed files within what
an optimizer's last digits can move on another CPU; the document's table
against the committed files (a deterministic path); and the flexion-axis
term against its restatement in numpy from the marker file and the force
record."""

import importlib.util
import json
import shutil
import subprocess
import sys

import numpy as np
import opensim
import pytest

from conftest import ROOT, read_csv, run

DATA = ROOT / "data" / "opensim-rajagopal2016-walk"
EXAMPLE = ROOT / "examples" / "opensim_joint_centres.py"
JOINT_CENTRE_M = 5e-4  # a fresh IK's joint centres against the committed ones
RMSE_NM = 0.05  # a fresh chain's errors against the committed files'


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """Scale, IK and ID made here, in a copy of the data (the setups write
    beside themselves)."""
    root = tmp_path_factory.mktemp("rajagopal") / "walk"
    shutil.copytree(DATA, root)
    for path in root.rglob("*"):
        path.chmod(0o755 if path.is_dir() else 0o644)
    script = ("import opensim, sys\nopensim.Logger.setLevelString('error')\n"
              "for setup in sys.argv[1:]:\n    assert opensim.ScaleTool(setup).run(), setup\n")
    subprocess.run([sys.executable, "-c", script, "scale_setup_walk_scaleOnly.xml", "scale_setup_walk.xml"],
                   cwd=root / "Scale", check=True, capture_output=True)
    out = root / "out"
    subprocess.run([sys.executable, EXAMPLE, root / "IK" / "ik_setup_walk.xml", "--model",
                    root / "Scale" / "subject_scaled_walk.osim", "-o", out, "--inverse-dynamics",
                    root / "ID" / "id_setup_walk.xml", "--id-lowpass", "6"], check=True, capture_output=True)
    return root, out


def analyze(knee, markers, osim, reference, out, *extra):
    run(knee, "analyze", "--markers", markers, "--grf", DATA / "ExpData" / "grf_walk.mot",
        "--external-loads", DATA / "ID" / "grf_walk.xml", "--osim", osim, "--leg", "right",
        "--compare", reference, "-o", out, *extra)
    return json.loads((out / "summary.json").read_text())


def committed(knee, tmp_path, *extra):
    return analyze(knee, DATA / "derived" / "joint_centres.trc", DATA / "reference" / "subject_scaled_walk.osim",
                   DATA / "reference" / "inverse_dynamics.sto", tmp_path / ("committed" + "".join(extra)), *extra)


def vec3(path):
    table = opensim.TimeSeriesTableVec3(str(path))
    return {label: np.array([[table.getDependentColumn(label)[i][k] for k in range(3)]
                             for i in range(table.getNumRows())]) for label in table.getColumnLabels()}


def test_the_fresh_chain_agrees_with_the_committed_files(knee, fresh, tmp_path):
    root, out = fresh
    ours, kept = vec3(out / "joint_centres.trc"), vec3(DATA / "derived" / "joint_centres.trc")
    assert list(ours) == list(kept)
    for label in ours:
        distance = np.linalg.norm(ours[label] - kept[label], axis=1)
        # The slide marker is the centre plus m per radian: a derivative, looser.
        bound = 5e-3 if label.endswith("SLIDE") else JOINT_CENTRE_M
        assert distance.max() <= bound, f"{label}: {distance.max() * 1000:.3f} mm"
    again = analyze(knee, out / "joint_centres.trc", root / "Scale" / "subject_scaled_walk.osim",
                    out / "inverse_dynamics.sto", tmp_path / "fresh")
    kept_summary = committed(knee, tmp_path)
    for joint in ["knee", "hip"]:
        for phase in ["stride", "stance", "swing"]:
            a, b = again[f"{joint}_rmse"][phase], kept_summary[f"{joint}_rmse"][phase]
            assert abs(a - b) <= RMSE_NM, (joint, phase, a, b)


def test_the_model_is_within_the_documented_bounds_of_opensims_id(knee, fresh, tmp_path):
    """Right stride against the fresh ID: knee stance ≤ 4 N·m (measured
    2.78), swing ≤ 3 (2.80; the issue's 2.5 is not reached: the foot turns
    about the ankle the model locks, measured by the last test), hip stance
    ≤ 4.5 (4.39; the issue's 4 is not reached, the same cause); about the lab's
    axis (`--no-axes`) the knee's stance is 8.2."""
    root, out = fresh
    args = (out / "joint_centres.trc", root / "Scale" / "subject_scaled_walk.osim", out / "inverse_dynamics.sto")
    summary = analyze(knee, *args, tmp_path / "axes")
    lab = analyze(knee, *args, tmp_path / "lab", "--no-axes")
    print(summary["knee_rmse"], summary["hip_rmse"], lab["knee_rmse"], lab["hip_rmse"])
    assert summary["knee_rmse"]["stance"] <= 4.0
    assert summary["knee_rmse"]["swing"] <= 3.0
    assert summary["hip_rmse"]["stance"] <= 4.5
    assert lab["knee_rmse"]["stance"] >= 7.0
    assert summary["knee_rmse"]["stance"] < lab["knee_rmse"]["stance"] / 2


def test_the_documents_table_is_the_committed_files(knee, tmp_path):
    doc = (ROOT / "docs" / "real-data.md").read_text()
    effects = {}
    for extra, suffix in [((), ""), (("--no-axes",), ", `--no-axes`")]:
        summary = committed(knee, tmp_path, *extra)
        for joint in ["knee", "hip"]:
            r = summary[f"{joint}_rmse"]
            row = "| Rajagopal2016 {}{} | {:.2f} | {:.2f} | {:.2f} |".format(
                joint, suffix, r["stride"], r["stance"], r["swing"])
            assert row in doc, f"docs/real-data.md is stale: {row}"
            effects.setdefault(suffix, []).append(f"{r['stance']:.2f} / {r['swing']:.2f}")
    # The table of the two effects repeats these stance / swing pairs, and
    # subject01's from its own table (tests/python/test_real_gait.py).
    def subject01(label):
        cells = next(l for l in doc.splitlines() if l.startswith(f"| {label} | ")).split(" | ")
        return f"{cells[2]} / {cells[3].rstrip(' |')}"
    for suffix, label, axes in [(", `--no-axes`", "about the lab's axis", "about the lab's medio-lateral axis (`--no-axes`)"),
                                ("", "about the flexion axes", "GRF at the centre of pressure (`--osim`)")]:
        pairs = effects[suffix] + [subject01(f"knee, {axes}"), subject01(f"hip, {axes}")]
        row = next(l for l in doc.splitlines() if l.startswith(f"| {label}"))
        assert row.endswith(" | " + " | ".join(pairs) + " |"), f"docs/real-data.md is stale: {row} ({pairs})"


def test_the_flexion_axis_term_is_the_forces_moment_about_the_axis(knee, tmp_path):
    """What the axes add to the knee torque, (τ2 with axes) − (τ2 about the
    lab's axis), restated in numpy: the force record's moment about the
    knee centre (lever to the centre of pressure × force + free torque, the
    record interpolated at the frames) dotted with n + z, n the knee's
    flexion axis from the AXIS marker turned to flexion (−z side): within
    1e-6 N·m."""
    with_axes = tmp_path / "a"
    committed(knee, tmp_path)
    analyze(knee, DATA / "derived" / "joint_centres.trc", DATA / "reference" / "subject_scaled_walk.osim",
            DATA / "reference" / "inverse_dynamics.sto", with_axes)
    analyze(knee, DATA / "derived" / "joint_centres.trc", DATA / "reference" / "subject_scaled_walk.osim",
            DATA / "reference" / "inverse_dynamics.sto", tmp_path / "b", "--no-axes")
    a, b = read_csv(with_axes / "torques.csv"), read_csv(tmp_path / "b" / "torques.csv")
    term = a["tau2"] - b["tau2"]
    markers = vec3(DATA / "derived" / "joint_centres.trc")
    trc_time = np.arange(len(markers["RIGHT KNEE"])) / 100.0
    rows = [int(np.argmin(np.abs(trc_time - t))) for t in a["time"]]
    knee_centre = markers["RIGHT KNEE"][rows]
    n = markers["RIGHT KNEE AXIS"][rows] - knee_centre
    n /= np.linalg.norm(n, axis=1)[:, None]
    n *= np.where(n[:, 2] < 0, 1.0, -1.0)[:, None]
    grf = opensim.TimeSeriesTable(str(DATA / "ExpData" / "grf_walk.mot"))
    gt = np.array(grf.getIndependentColumn())
    col = lambda name: np.interp(a["time"], gt, np.array(grf.getDependentColumn(name).to_numpy()))  # noqa: E731
    force = np.stack([col(f"ground_force_r_v{c}") for c in "xyz"], 1)
    point = np.stack([col(f"ground_force_r_p{c}") for c in "xyz"], 1)
    torque = np.stack([col(f"ground_torque_r_{c}") for c in "xyz"], 1)
    moment = np.cross(point - knee_centre, force) + torque
    want = np.sum(moment * (n + np.array([0.0, 0.0, 1.0])), axis=1)
    np.testing.assert_allclose(term, want, rtol=0, atol=1e-6)
    # Large in stance (up to several N·m), nothing in swing.
    assert np.abs(want).max() > 5.0


FOOT = ["ankle_angle_r", "subtalar_angle_r", "mtp_angle_r"]


def foot_locked_inverse_dynamics(out):
    """OpenSim's ID on the committed IK motion with the foot locked to the
    shank: ankle, subtalar and mtp held at 0 (the trial's subtalar and mtp
    are at 0 already; its ankle moves)."""
    spec = importlib.util.spec_from_file_location("opensim_joint_centres", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    opensim.Logger.setLevelString("error")
    table = opensim.TimeSeriesTable(str(DATA / "reference" / "ik_walk.mot"))
    assert table.getTableMetaDataAsString("inDegrees") == "yes"
    assert np.abs(table.getDependentColumn("ankle_angle_r").to_numpy()).max() > 5.0  # degrees
    for label in FOOT:
        column = table.updDependentColumn(label)
        for i in range(column.size()):
            column[i] = 0.0
    out.mkdir()
    locked = out / "foot_locked.mot"
    opensim.STOFileAdapter.write(table, str(locked))
    return example.run_inverse_dynamics(DATA / "ID" / "id_setup_walk.xml", locked, out,
                                        DATA / "reference" / "subject_scaled_walk.osim", 6)


def test_what_is_left_is_the_foot_turning_about_the_ankle(knee, tmp_path):
    """The planar model's shank carries the foot rigidly, at the pose of
    `--osim`'s segment values (ankle, subtalar and mtp at 0). OpenSim's ID
    on the committed IK motion with those three coordinates held at 0 (the
    same leg with the foot locked to the shank, everything else as
    recorded), run afresh: the model's errors against it fall to knee
    stance 2.25, swing 1.47 and hip stance 2.55 N·m (from 2.78, 2.80 and
    4.39 against the recorded motion's ID), within the issue's 4, 2.5 and
    4. What is left above the targets is the foot's own turning about the
    ankle, which a two-segment model cannot carry. The fresh run agrees
    with the committed one (derived/inverse_dynamics_foot_locked.sto)
    within what another CPU's last digits can move; docs/real-data.md's
    rows are the committed file's (the deterministic path)."""
    sto = foot_locked_inverse_dynamics(tmp_path / "id")
    args = (DATA / "derived" / "joint_centres.trc", DATA / "reference" / "subject_scaled_walk.osim")
    against_locked = analyze(knee, *args, sto, tmp_path / "locked")
    kept = analyze(knee, *args, DATA / "derived" / "inverse_dynamics_foot_locked.sto", tmp_path / "kept")
    recorded = committed(knee, tmp_path)
    knee_rmse, hip_rmse = against_locked["knee_rmse"], against_locked["hip_rmse"]
    assert knee_rmse["stance"] <= 4.0 and knee_rmse["swing"] <= 2.0 and hip_rmse["stance"] <= 3.2
    assert recorded["knee_rmse"]["swing"] - knee_rmse["swing"] >= 1.0
    assert recorded["hip_rmse"]["stance"] - hip_rmse["stance"] >= 1.5
    doc = (ROOT / "docs" / "real-data.md").read_text()
    for joint in ["knee", "hip"]:
        r = kept[f"{joint}_rmse"]
        for phase in ["stride", "stance", "swing"]:
            assert abs(against_locked[f"{joint}_rmse"][phase] - r[phase]) <= RMSE_NM, (joint, phase)
        row = "| Rajagopal2016 {}, against ID with the foot locked | {:.2f} | {:.2f} | {:.2f} |".format(
            joint, r["stride"], r["stance"], r["swing"])
        assert row in doc, f"docs/real-data.md is stale: {row}"
