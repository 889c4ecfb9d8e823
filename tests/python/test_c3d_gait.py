"""A C3D gait trial end to end: `knee analyze --markers sample_03_gait-pig.c3d`
against the file's own Plug-in Gait moments, read with ezc3d.

Conversion of Plug-in Gait's moments (POINT:MOMENT_UNITS "Nmm"; the values
are per kg of body mass, as Plug-in Gait writes them without a mass
parameter): A22:RKneeMoment and A22:RHipMoment are in the distal segment's
axes, described by Vicon as external moments ("Plug-in Gait lower body
forces and moments"); their x component is the flexion–extension moment,
positive for an external flexion moment, which is the internal extension
moment of the same size. The model's τ2 is positive in extension (counter-
clockwise on the shank seen from the right, x forward) and τ_hip positive in
flexion (counter-clockwise on the thigh), so τ2 = +Mx·m/1000 and
τ_hip = −Mx·m/1000 (N·m), with m the body mass. The file has no body mass:
`knee analyze` estimates it from the force plates, and this test computes
the same estimate from ezc3d's plate forces and the file's events."""

import json

import ezc3d
import numpy as np
import pytest

from conftest import ROOT, read_csv, run

TRIAL = ROOT / "data" / "c3d-samples" / "sample_03_gait-pig.c3d"


@pytest.fixture(scope="module")
def pig():
    return ezc3d.c3d(str(TRIAL), extract_forceplat_data=True)


def analyzed(knee, tmp_path, leg):
    out = tmp_path / leg
    text = run(knee, "analyze", "--markers", TRIAL, "--leg", leg, "-o", out).stdout
    return text, json.loads((out / "summary.json").read_text()), read_csv(out / "torques.csv")


def file_events(c3d, side):
    p = c3d["parameters"]["EVENT"]
    times = p["TIMES"]["value"]
    return sorted((60 * times[0, i] + times[1, i], label)
                  for i, (label, context) in enumerate(zip(p["LABELS"]["value"], p["CONTEXTS"]["value"]))
                  if context == side)


def test_the_body_mass_from_one_stance_of_each_foot(knee, tmp_path, pig):
    _, summary, _ = analyzed(knee, tmp_path, "right")
    events = [t for t, label in file_events(pig, "Right") if label == "Foot Strike"]
    stride = events[1] - events[0]
    rate = pig["header"]["analogs"]["frame_rate"]
    impulse = sum(plate["force"][2][plate["force"][2] >= 20.0].sum() / rate for plate in pig["data"]["platform"])
    assert summary["body_mass"] == pytest.approx(impulse / (9.81 * stride), rel=1e-3)
    assert 55.0 < summary["body_mass"] < 65.0


@pytest.mark.parametrize("leg", ["right", "left"])
def test_knee_and_hip_torques_beside_plug_in_gait(knee, tmp_path, pig, leg):
    text, summary, torques = analyzed(knee, tmp_path, leg)
    side = leg.capitalize()
    s = side[0]
    assert f"joint centres: {s}FEP, {s}FEO, {s}TIO" in text
    # The plate under this foot: its centre of pressure beside this ankle.
    assert f"force plate {1 if leg == 'left' else 2}: centre of pressure" in text
    assert "under this foot" in text
    # The stride of the file's events.
    strikes = [t for t, label in file_events(pig, side) if label == "Foot Strike"]
    offs = [t for t, label in file_events(pig, side) if label == "Foot Off"]
    stride = summary["strides"][0]
    assert stride["heel_strike"] == pytest.approx(strikes[0], abs=1e-6)
    assert stride["next_heel_strike"] == pytest.approx(strikes[1], abs=1e-6)
    assert stride["toe_off"] == pytest.approx(next(o for o in offs if strikes[0] < o < strikes[1]), abs=1e-6)

    labels = pig["parameters"]["POINT"]["LABELS"]["value"]
    points = pig["data"]["points"]
    frames = np.round(torques["time"] * pig["header"]["points"]["frame_rate"]).astype(int)
    mass = summary["body_mass"]
    knee_pig = points[0, labels.index(f"A22:{s}KneeMoment"), frames] * mass / 1000
    hip_pig = -points[0, labels.index(f"A22:{s}HipMoment"), frames] * mass / 1000
    t = torques["time"]
    phases = {"stance": (stride["heel_strike"], stride["toe_off"]),
              "swing": (stride["toe_off"], stride["next_heel_strike"])}
    errors = {}
    for joint, ours, theirs in [("knee", torques["tau2"], knee_pig), ("hip", torques["tau_hip"], hip_pig)]:
        w = (t >= stride["heel_strike"]) & (t <= stride["next_heel_strike"]) & np.isfinite(theirs)
        assert np.corrcoef(ours[w], theirs[w])[0, 1] > 0.95, joint
        for phase, (a, b) in phases.items():
            m = (t >= a) & (t <= b) & np.isfinite(theirs)
            errors[(joint, phase)] = float(np.sqrt(np.mean((ours[m] - theirs[m]) ** 2)))
    print(leg, {k: round(v, 2) for k, v in errors.items()})
    # Measured here (docs/real-data.md): right knee 5.1 N·m in stance and
    # 3.1 in swing, left 2.1 and 2.4; hip 4.2 / 4.3 right, 2.9 / 3.5 left.
    assert errors[("knee", "stance")] <= 6.0
    assert errors[("knee", "swing")] <= 4.0
    assert errors[("hip", "stance")] <= 5.0
    doc = (ROOT / "docs" / "real-data.md").read_text()
    row = "| {} ({} stride) | {:.2f} | {:.2f} | {:.2f} | {:.2f} |".format(
        "sample_03_gait-pig", leg, errors[("knee", "stance")], errors[("knee", "swing")],
        errors[("hip", "stance")], errors[("hip", "swing")])
    assert row in doc, f"docs/real-data.md is stale: {row}"


RAW = ROOT / "data" / "c3d-samples" / "sample_03_gait-raw.c3d"


def test_the_raw_markers_give_their_own_joint_centres_near_plug_in_gaits(knee, tmp_path):
    """sample_03_gait-raw.c3d is the same trial as the Plug-in Gait file
    before its model ran: markers only. `knee analyze` takes the hip centre
    from RASI, LASI and SACR (Harrington et al. 2007) and the knee and
    ankle at the lateral markers; beside the run on Plug-in Gait's own
    centres, frame by frame, the knee torque is within 5 N·m RMSE and the
    hip's within 8 (their ranges 61 and 113 N·m: measured 3.6 and 5.7; the
    lateral markers sit off the joint axes, turning θ1 by about 3° and θ2
    by about 5°)."""
    raw = run(knee, "analyze", "--markers", RAW, "-o", tmp_path / "raw").stdout
    assert "the hip from RASI, LASI and SACR by Harrington et al. (2007)" in raw, raw
    assert "the knee and ankle at the lateral markers RKNE and RANK" in raw
    run(knee, "analyze", "--markers", TRIAL, "-o", tmp_path / "pig")
    ours, theirs = read_csv(tmp_path / "raw" / "torques.csv"), read_csv(tmp_path / "pig" / "torques.csv")
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for column, bound in [("tau2", 5.0), ("tau_hip", 8.0)]:
        rmse = float(np.sqrt(np.mean((ours[column] - theirs[column]) ** 2)))
        print(column, round(rmse, 2))
        assert rmse <= bound, (column, rmse)


def test_a_helen_hayes_trial_gets_its_joint_centres_from_its_markers(knee, tmp_path):
    """sample_06_newwalk.c3d carries the Helen Hayes markers (RASI, LASI,
    VSAC, lateral RKNE and RANK, thigh and shank wands) and no joint
    centre: it is analysed with the hip from the pelvis, and says so."""
    text = run(knee, "analyze", "--markers", ROOT / "data" / "c3d-samples" / "sample_06_newwalk.c3d",
               "-o", tmp_path / "06").stdout
    assert "the hip from RASI, LASI and VSAC by Harrington et al. (2007) (pelvis width 0.239 m" in text, text
    summary = json.loads((tmp_path / "06" / "summary.json").read_text())
    assert 0.3 < summary["measured_thigh_length"] < 0.5 and 0.3 < summary["measured_shank_length"] < 0.5
