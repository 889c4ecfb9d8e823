"""A gait lab's trial through `knee analyze`, against OpenSim 4.6's inverse
dynamics (the pinned `opensim` package) on subject01_walk1. OpenSim's IK and
ID are run with the trial's own setups over the whole trial by
examples/opensim_joint_centres.py (which places OpenSim's model in each IK
frame for the joint centres); its outputs are committed in
data/opensim-subject01/derived/. The knee model gets those joint centres,
the right foot's measured force at its centre of pressure and the scaled
model's segments. The gait events, the stride windows and the RMSE are
computed here with numpy from the files, not taken from `knee analyze`.

Two paths, so that the tests hold on any CPU: the figures (and
docs/real-data.md's table) come from the committed files, a deterministic
path through this project's code; a fresh OpenSim run here is compared with
the committed files within tolerances that mean something physically (an
optimizer's last digits depend on the CPU and its math kernels: OpenSim 4.6
on two x86_64 machines differed by 0.035 deg in pelvis_tilt).

OpenSim's knee_angle_r_moment is the torque on the tibia about the knee's
+z axis (lateral for the right leg; the lab's z points right), positive in
extension, which is the model's τ2 (counter-clockwise seen from the right,
x forward, y up); hip_flexion_r_moment is the torque on the femur about +z,
the model's τ_hip = τ1 + τ2. Both are compared without conversion."""

import csv
import json
import subprocess
import sys

import numpy as np
import opensim
import pytest

from conftest import ROOT, read_csv, run

TRIAL = ROOT / "data" / "opensim-subject01"
DERIVED = TRIAL / "derived"  # the example's outputs, committed
EXAMPLE = ROOT / "examples" / "opensim_joint_centres.py"
THRESHOLD = 20.0  # N, the vertical force of heel strike and toe-off


# A fresh OpenSim run against the committed one: IK angles within 0.1 deg
# and translations within 0.1 mm (the marker noise is millimetres), joint
# centres within 0.5 mm, and the torque errors of `knee analyze` within
# 0.05 N.m of the committed run's.
ANGLE_DEG = 0.1
TRANSLATION_M = 1e-4
JOINT_CENTRE_M = 5e-4
RMSE_NM = 0.05


@pytest.fixture(scope="module")
def opensim_results(tmp_path_factory):
    """OpenSim's IK, joint centres and ID over the whole trial, made here."""
    out = tmp_path_factory.mktemp("opensim")
    subprocess.run([sys.executable, EXAMPLE, TRIAL / "subject01_Setup_IK.xml", "-o", out,
                    "--inverse-dynamics"], check=True, capture_output=True)
    return out


def storage(path):
    table = opensim.TimeSeriesTable(str(path))
    columns = {label: np.array([table.getDependentColumn(label)[i] for i in range(table.getNumRows())])
               for label in table.getColumnLabels()}
    columns["time"] = np.array(table.getIndependentColumn())
    return columns


def analyze(knee, markers, out, *extra):
    args = [knee, "analyze", "--markers", markers,
            "--grf", TRIAL / "subject01_walk1_grf.mot",
            "--external-loads", TRIAL / "subject01_walk1_grf.xml",
            *([] if "--mass" in extra else ["--osim", TRIAL / "subject01_simbody.osim"]),
            "-o", out, *extra]
    return run(*args).stdout


def events(leg):
    """Heel strikes and toe-offs of a foot: where its vertical force crosses 20 N."""
    grf = storage(TRIAL / "subject01_walk1_grf.mot")
    fy = grf["ground_force_vy" if leg == "right" else "1_ground_force_vy"]
    t = grf["time"]
    strikes, offs = [], []
    for i in range(1, len(t)):
        a, b = fy[i - 1], fy[i]
        if (a < THRESHOLD) != (b < THRESHOLD):
            crossing = t[i - 1] + (THRESHOLD - a) / (b - a) * (t[i] - t[i - 1])
            (strikes if b >= THRESHOLD else offs).append(crossing)
    return strikes, offs


def stride_windows(leg, frames):
    strikes, offs = events(leg)
    inside = [s for s in strikes if frames[0] <= s <= frames[-1]]
    hs, hs2 = inside[0], inside[1]
    to = next(o for o in offs if hs < o < hs2)
    return hs, to, hs2


def rmse(time, model, ref_time, ref, start, end):
    keep = (time >= start) & (time <= end) & (time >= ref_time[0]) & (time <= ref_time[-1])
    reference = np.interp(time[keep], ref_time, ref)
    return float(np.sqrt(np.mean((model[keep] - reference) ** 2)))


def errors(knee, results, tmp_path, leg, *extra):
    """`knee analyze` on the joint centres in `results` (a folder the
    example wrote) against its OpenSim ID, per joint and phase."""
    out = tmp_path / f"{results.name}-{leg}{'-'.join(extra)}"
    analyze(knee, results / "joint_centres.trc", out, "--leg", leg,
            "--compare", results / "inverse_dynamics.sto", *extra)
    torques = read_csv(out / "torques.csv")
    ident = storage(results / "inverse_dynamics.sto")
    summary = json.loads((out / "summary.json").read_text())
    side = leg[0]
    hs, to, hs2 = stride_windows(leg, torques["time"])
    time = torques["time"]
    knee_reference = np.interp(time, ident["time"], ident[f"knee_angle_{side}_moment"])
    if "--no-axes" not in extra:
        knee_reference = knee_reference + slide_work(results, out, leg, summary["parameters"])
    table = {}
    for joint, model, reference in [("knee", torques["tau2"], knee_reference),
                                    ("hip", torques["tau_hip"], ident[f"hip_flexion_{side}_moment"])]:
        reference_time = time if joint == "knee" else ident["time"]
        table[joint] = {phase: rmse(time, model, reference_time, reference, a, b)
                        for phase, (a, b) in {"stride": (hs, hs2), "stance": (hs, to),
                                              "swing": (to, hs2)}.items()}
    return table, summary, out, (hs, to, hs2)


def slide_work(results, out, leg, p):
    """gait2354's knee centre slides with flexion (a coupled knee), so ID's
    knee_angle moment is a generalized force: the joint's moment about the
    flexion axis plus the knee force's work along the slide. Its moment part
    (in the model's sense) is the ID value plus F · ∂p/∂φ, restated here:
    F the force of the thigh on the shank from docs/model.md's positions
    differentiated twice (the shank's Newton equation), the slide from the
    example's KNEE SLIDE marker (the knee centre moved by its displacement
    per radian of flexion), both in the sagittal plane (x forward, y up)."""
    x = read_csv(out / "inputs.csv")
    trc_time, columns = vec3_columns(results / "joint_centres.trc")
    name = leg.upper()
    rows = [int(np.argmin(np.abs(np.array(trc_time) - t))) for t in x["time"]]
    slide = (columns[f"{name} KNEE SLIDE"] - columns[f"{name} KNEE"])[rows]
    th1, th2, w1, w2, a1, a2 = (x[c] for c in ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2"])
    ax = x["hip_ax"] + p["L1"] * (a1 * np.cos(th1) - w1**2 * np.sin(th1)) + p["r2"] * (a2 * np.cos(th2) - w2**2 * np.sin(th2))
    ay = x["hip_ay"] + p["L1"] * (a1 * np.sin(th1) + w1**2 * np.cos(th1)) + p["r2"] * (a2 * np.sin(th2) + w2**2 * np.cos(th2))
    fx, fy = p["m2"] * ax - x["F1"], p["m2"] * ay - x["F2"] + p["m2"] * p["g"]
    return fx * slide[:, 0] + fy * slide[:, 1]


def vec3_columns(path):
    table = opensim.TimeSeriesTableVec3(str(path))
    columns = {}
    for label in table.getColumnLabels():
        column = table.getDependentColumn(label)
        columns[label] = np.array([[column[i][k] for k in range(3)] for i in range(table.getNumRows())])
    return list(table.getIndependentColumn()), columns


def test_a_fresh_opensim_run_agrees_with_the_committed_files(opensim_results):
    # data/opensim-subject01/derived/ is what the example writes, to within
    # what an optimizer's last digits can move on another CPU.
    fresh, kept = storage(opensim_results / "ik.mot"), storage(DERIVED / "ik.mot")
    assert fresh.keys() == kept.keys()
    np.testing.assert_array_equal(fresh["time"], kept["time"])
    for label in fresh:
        if label == "time":
            continue
        tolerance = TRANSLATION_M if label.endswith(("_tx", "_ty", "_tz")) else ANGLE_DEG
        np.testing.assert_allclose(fresh[label], kept[label], rtol=0, atol=tolerance, err_msg=label)
    fresh_time, fresh_centres = vec3_columns(opensim_results / "joint_centres.trc")
    kept_time, kept_centres = vec3_columns(DERIVED / "joint_centres.trc")
    np.testing.assert_array_equal(fresh_time, kept_time)
    assert list(fresh_centres) == list(kept_centres)
    for label, centres in fresh_centres.items():
        distance = np.linalg.norm(centres - kept_centres[label], axis=1)
        assert distance.max() <= JOINT_CENTRE_M, f"{label}: {distance.max() * 1000:.3f} mm"
    assert storage(opensim_results / "inverse_dynamics.sto").keys() == storage(
        DERIVED / "inverse_dynamics.sto").keys()


@pytest.mark.parametrize("leg", ["right", "left"])
def test_a_fresh_opensim_run_gives_the_committed_errors(knee, opensim_results, tmp_path, leg):
    fresh, _, _, _ = errors(knee, opensim_results, tmp_path, leg)
    kept, _, _, _ = errors(knee, DERIVED, tmp_path, leg)
    for joint in ["knee", "hip"]:
        for phase in ["stride", "stance", "swing"]:
            assert abs(fresh[joint][phase] - kept[joint][phase]) <= RMSE_NM, (
                joint, phase, fresh[joint][phase], kept[joint][phase])


@pytest.mark.parametrize("leg", ["right", "left"])
def test_knee_and_hip_torques_match_opensim_inverse_dynamics(knee, tmp_path, leg):
    table, summary, _, (hs, to, hs2) = errors(knee, DERIVED, tmp_path, leg)
    print(leg, {j: {p: round(v, 2) for p, v in phases.items()} for j, phases in table.items()})
    # The bounds, in N·m (right stride: knee 2.43 stance, 1.62 swing;
    # hip 2.19 stance, with OpenSim 4.6 on this machine).
    assert table["knee"]["stance"] <= 3.0
    assert table["knee"]["swing"] <= 2.0
    assert table["hip"]["stance"] <= 3.0
    # knee analyze finds the same events and reports the same errors.
    stride = summary["strides"][0]
    assert stride["heel_strike"] == pytest.approx(hs, abs=1e-9)
    assert stride["toe_off"] == pytest.approx(to, abs=1e-9)
    assert stride["next_heel_strike"] == pytest.approx(hs2, abs=1e-9)
    for joint in ["knee", "hip"]:
        for phase in ["stride", "stance", "swing"]:
            assert summary[f"{joint}_rmse"][phase] == pytest.approx(table[joint][phase], rel=1e-9)


# docs/real-data.md's table of subject01's stride: every row, with what
# `knee analyze` is given for it (the committed files: a deterministic path).
SUBJECT01_ROWS = [
    ("knee, GRF at the centre of pressure (`--osim`)", "knee", "right", []),
    ("hip, GRF at the centre of pressure (`--osim`)", "hip", "right", []),
    ("knee, about the lab's medio-lateral axis (`--no-axes`)", "knee", "right", ["--no-axes"]),
    ("hip, about the lab's medio-lateral axis (`--no-axes`)", "hip", "right", ["--no-axes"]),
    ("knee, `--mass 72.6` (Winter's fractions)", "knee", "right", ["--mass", "72.6"]),
    ("hip, `--mass 72.6`", "hip", "right", ["--mass", "72.6"]),
    ("knee, left stride (`--leg left`)", "knee", "left", []),
    ("hip, left stride", "hip", "left", []),
    ("knee, the paper's foot point (`--grf-point foot-point`)", "knee", "right", ["--grf-point", "foot-point"]),
    ("hip, the paper's foot point", "hip", "right", ["--grf-point", "foot-point"]),
    ("knee, joint centres unfiltered (`--no-filter`)", "knee", "right", ["--no-filter"]),
    ("knee, tibia alone as segment 2 (`--m2 3.581 --r2 0.1846 --I2 0.0494`)", "knee", "right",
     ["--m2", "3.581", "--r2", "0.1846", "--I2", "0.0494"]),
]


def test_the_subject01_table_names_every_row_it_measures():
    doc = (ROOT / "docs" / "real-data.md").read_text()
    table = [line for line in doc.splitlines() if line.startswith(("| knee, ", "| hip, "))]
    assert [line.split(" | ")[0][2:] for line in table] == [row[0] for row in SUBJECT01_ROWS]


@pytest.mark.parametrize("label,joint,leg,extra", SUBJECT01_ROWS, ids=[r[0] for r in SUBJECT01_ROWS])
def test_the_subject01_table_is_this_runs(knee, tmp_path, label, joint, leg, extra):
    table, _, _, _ = errors(knee, DERIVED, tmp_path, leg, *extra)
    row = "| {} | {:.2f} | {:.2f} | {:.2f} |".format(
        label, *(table[joint][p] for p in ["stride", "stance", "swing"]))
    assert row in (ROOT / "docs" / "real-data.md").read_text(), f"docs/real-data.md is stale: {row}"


def test_the_papers_foot_point_misses_stance_by_tens_of_newton_metres(knee, tmp_path):
    # The GRF at L2 along the shank (the ankle) loses its moment about the
    # ankle: about 77 N·m in stance, while swing, without force, agrees.
    table, _, _, _ = errors(knee, DERIVED, tmp_path, "right", "--grf-point", "foot-point")
    print({j: {p: round(v, 2) for p, v in phases.items()} for j, phases in table.items()})
    assert 70.0 <= table["knee"]["stance"] <= 85.0
    assert table["knee"]["swing"] <= 2.0


def test_the_stride_table_is_the_frames_at_101_points(knee, tmp_path):
    _, summary, out, (hs, to, hs2) = errors(knee, DERIVED, tmp_path, "right")
    torques = read_csv(out / "torques.csv")
    with open(out / "stride.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["percent"]) for r in rows] == list(range(101))
    times = hs + np.arange(101) / 100 * (hs2 - hs)
    np.testing.assert_allclose([float(r["knee_torque"]) for r in rows],
                               np.interp(times, torques["time"], torques["tau2"]), rtol=1e-12, atol=1e-12)
    ident = storage(DERIVED / "inverse_dynamics.sto")
    # OpenSim's moment at the frames, then at the stride's points, both linear.
    at_frames = np.interp(torques["time"], ident["time"], ident["knee_angle_r_moment"])
    # As the moment it holds about the knee's flexion axis (the knee centre slides).
    at_frames = at_frames + slide_work(DERIVED, out, "right", summary["parameters"])
    np.testing.assert_allclose([float(r["opensim_knee_moment"]) for r in rows],
                               np.interp(times, torques["time"], at_frames), rtol=1e-12, atol=1e-12)
    assert summary["strides"][0]["stance_percent"] == pytest.approx(100 * (to - hs) / (hs2 - hs))
    assert (out / "knee_stride.svg").read_text().startswith("<svg")


def test_inputs_csv_through_knee_evaluate_gives_the_same_torques(knee, tmp_path):
    # The planar model alone (--no-axes): inputs.csv carries no flexion axes.
    _, _, out, _ = errors(knee, DERIVED, tmp_path, "right", "--no-axes")
    summary = json.loads((out / "summary.json").read_text())
    p = summary["parameters"]
    flags = ["--m1", p["m1"], "--r1", p["r1"], "--I1", p["I1"], "--L1", p["L1"],
             "--m2", p["m2"], "--r2", p["r2"], "--I2", p["I2"], "--L2", p["L2"]]
    run(knee, "evaluate", out / "inputs.csv", "--grf-point", "inputs", *flags, "-o", tmp_path / "e.csv")
    assert (tmp_path / "e.csv").read_text() == (out / "torques.csv").read_text()


def test_body_mass_per_kg_and_winter_fractions(knee, tmp_path):
    table, summary, out, _ = errors(knee, DERIVED, tmp_path, "right", "--mass", "72.6", "--per-kg")
    print({j: {p: round(v, 2) for p, v in phases.items()} for j, phases in table.items()})
    assert summary["parameters"]["m2"] == pytest.approx(0.061 * 72.6)
    assert summary["parameters"]["r2"] == pytest.approx(0.606 * summary["measured_shank_length"])
    with open(out / "stride.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    torques = read_csv(out / "torques.csv")
    hs = summary["strides"][0]["heel_strike"]
    assert float(rows[0]["knee_torque_per_kg"]) == pytest.approx(
        np.interp(hs, torques["time"], torques["tau2"]) / 72.6, rel=1e-12)


def test_bad_trials_are_refused_with_file_column_and_what_to_pass(knee, tmp_path):
    raw = TRIAL / "subject01_walk1.trc"
    result = subprocess.run([knee, "analyze", "--markers", raw, "-o", tmp_path], capture_output=True, text=True)
    assert result.returncode != 0
    assert "subject01_walk1.trc: RIGHT HIP: no such marker" in result.stderr
    result = subprocess.run([knee, "analyze", "--markers", TRIAL / "derived" / "joint_centres.trc",
                             "--grf", TRIAL / "subject01_walk1_grf.mot", "-o", tmp_path],
                            capture_output=True, text=True)
    assert result.returncode != 0
    assert "which force set is the right foot's" in result.stderr
    assert "--external-loads" in result.stderr and "1_ground_force_v" in result.stderr
    # The joint centres in m labelled mm.
    text = (TRIAL / "derived" / "joint_centres.trc").read_text().split("\n")
    text[2] = text[2].replace("\tm\t", "\tmm\t")
    bad = tmp_path / "mm.trc"
    bad.write_text("\n".join(text))
    result = subprocess.run([knee, "analyze", "--markers", bad, "-o", tmp_path], capture_output=True, text=True)
    assert "mm.trc: RIGHT HIP → RIGHT KNEE" in result.stderr and "--marker-unit m" in result.stderr
    ok = subprocess.run([knee, "analyze", "--markers", bad, "--marker-unit", "m", "--no-force", "-o", tmp_path / "ok"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr


def test_the_fmu_gives_the_same_torques_on_the_trial(fmu, knee, tmp_path):
    """TransfemoralKnee.fmu (FMPy, Model Exchange) fed the trial's inputs.csv
    with grf_point = 2 and the subject's segments equals `knee analyze`."""
    from fmpy import simulate_fmu

    # The planar model alone (--no-axes): the FMU's inputs carry no flexion axes.
    _, summary, out, _ = errors(knee, DERIVED, tmp_path, "right", "--no-axes")
    columns = read_csv(out / "inputs.csv")
    names = [n for n in columns if n != "time"]
    signals = np.zeros(len(columns["time"]), dtype=[("time", float)] + [(n, float) for n in names])
    for n in ["time", *names]:
        signals[n] = columns[n]
    p = summary["parameters"]
    start = {k: p[k] for k in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2"]} | {"grf_point": 2}
    dt = columns["time"][1] - columns["time"][0]
    result = simulate_fmu(fmu, fmi_type="ModelExchange", solver="Euler", start_time=columns["time"][0],
                          stop_time=columns["time"][-1], step_size=dt, output_interval=dt,
                          input=signals, output=["tau2", "tau_hip"], start_values=start)
    torques = read_csv(out / "torques.csv")
    assert len(result) == len(torques["time"])
    np.testing.assert_allclose(result["tau2"], torques["tau2"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["tau_hip"], torques["tau_hip"], rtol=0, atol=1e-9)


def test_a_reference_of_the_other_sign_is_refused_not_compared(knee, tmp_path):
    """A knee moment whose coordinate grows in flexion (Rajagopal2016's
    walker knee; here subject01's own ID with knee_angle_r_moment negated)
    runs against the model's knee torque: `--compare` refuses it and says to
    pass the model with --osim, with or without a model that says nothing
    to the contrary."""
    lines = (DERIVED / "inverse_dynamics.sto").read_text().splitlines()
    end = lines.index("endheader")
    header = lines[end + 1].split("\t")
    k = header.index("knee_angle_r_moment")
    flipped = lines[:end + 2]
    for line in lines[end + 2:]:
        cells = line.split("\t")
        cells[k] = repr(-float(cells[k]))
        flipped.append("\t".join(cells))
    path = tmp_path / "flipped.sto"
    path.write_text("\n".join(flipped) + "\n")
    for extra in (["--mass", "72.6"], ["--osim", TRIAL / "subject01_simbody.osim"]):
        result = subprocess.run([knee, "analyze", "--markers", DERIVED / "joint_centres.trc",
                                 "--grf", TRIAL / "subject01_walk1_grf.mot",
                                 "--external-loads", TRIAL / "subject01_walk1_grf.xml",
                                 "--compare", path, *extra, "-o", tmp_path / "out"],
                                capture_output=True, text=True)
        assert result.returncode == 1, result.stdout
        assert "flipped.sto: knee_angle_r_moment runs against the model's knee torque" in result.stderr
        assert "--osim" in result.stderr and "backtrace" not in result.stderr.lower()


@pytest.mark.parametrize("figures,extra", [
    ({"knee_stride.svg": "subject01_knee_stride.svg", "hip_stride.svg": "subject01_hip_stride.svg"}, []),
    ({"knee_stride.svg": "subject01_knee_stride_foot_point.svg"}, ["--grf-point", "foot-point"]),
])
def test_the_documents_stride_figures_are_current(knee, tmp_path, figures, extra):
    """docs/real-data.md's figures are what its `knee analyze` run draws
    today (the committed files: a deterministic path)."""
    out = tmp_path / "out"
    run(knee, "analyze", "--markers", DERIVED / "joint_centres.trc",
        "--external-loads", TRIAL / "subject01_walk1_grf.xml", "--osim", TRIAL / "subject01_simbody.osim",
        "--leg", "right", "--compare", DERIVED / "inverse_dynamics.sto", "-o", out, *extra)
    for drawn, shown in figures.items():
        committed = ROOT / "docs" / "figures" / shown
        assert committed.read_bytes() == (out / drawn).read_bytes(), (
            f"{committed} is stale: run docs/real-data.md's knee analyze {' '.join(map(str, extra))} "
            f"and copy its {drawn} there")
