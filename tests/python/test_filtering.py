"""docs/real-data.md's tables of `knee analyze --filter`: the joint
centres against the segment angles (OpenSim's ID's way) on the project's
walking trials (the committed files: the deterministic path) and on
Rajagopal2016's walk played two and three times faster
(examples/opensim_fast_motion.py, OpenSim's ID run afresh; within what
another CPU's last digits can move). On the fast motion the segment
filter is the better one by a wide margin; on walking the two are within
0.15 N·m."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT, run

DOC = (ROOT / "docs" / "real-data.md").read_text()
RAJAGOPAL = ROOT / "data" / "opensim-rajagopal2016-walk"
SUBJECT01 = ROOT / "data" / "opensim-subject01"
PHASES = [("knee", "stance"), ("knee", "swing"), ("hip", "stance"), ("hip", "swing")]


def analyze(knee, out, filtering, *args):
    run(knee, "analyze", *args, "--leg", "right", "--filter", filtering, "-o", out)
    summary = json.loads((out / "summary.json").read_text())
    return [summary[f"{joint}_rmse"][phase] for joint, phase in PHASES]


TRIALS = {
    "subject01": ["--markers", SUBJECT01 / "derived" / "joint_centres.trc",
                  "--external-loads", SUBJECT01 / "subject01_walk1_grf.xml",
                  "--osim", SUBJECT01 / "subject01_simbody.osim",
                  "--compare", SUBJECT01 / "derived" / "inverse_dynamics.sto"],
    "Rajagopal2016": ["--markers", RAJAGOPAL / "derived" / "joint_centres.trc",
                      "--grf", RAJAGOPAL / "ExpData" / "grf_walk.mot",
                      "--external-loads", RAJAGOPAL / "ID" / "grf_walk.xml",
                      "--osim", RAJAGOPAL / "reference" / "subject_scaled_walk.osim",
                      "--compare", RAJAGOPAL / "reference" / "inverse_dynamics.sto"],
}
TRIALS["Rajagopal2016, against ID with the foot locked"] = TRIALS["Rajagopal2016"][:-1] + [
    RAJAGOPAL / "derived" / "inverse_dynamics_foot_locked.sto"]


@pytest.mark.parametrize("trial", TRIALS)
def test_the_walking_table_is_the_trials_own_run(knee, tmp_path, trial):
    centres = analyze(knee, tmp_path / "centres", "centres", *TRIALS[trial])
    segments = analyze(knee, tmp_path / "segments", "segments", *TRIALS[trial])
    row = "| {} | {} |".format(trial, " | ".join(f"{a:.2f} → {b:.2f}" for a, b in zip(centres, segments)))
    assert row in DOC, f"docs/real-data.md is stale: {row}"
    assert max(abs(a - b) for a, b in zip(centres, segments)) <= 0.15


def test_on_a_faster_motion_the_segment_filter_is_far_closer_to_opensim(knee, tmp_path):
    out = subprocess.run([sys.executable, ROOT / "examples" / "opensim_fast_motion.py", "2", "3", "-o", tmp_path,
                          "--knee", knee], capture_output=True, text=True, check=True).stdout
    measured = {}
    for line in out.splitlines():
        if not (line.startswith("x") and " --filter " in line):
            continue  # OpenSim's own prints
        speed, rest = line.split(" --filter ")
        filtering, joint, numbers = rest.split(": ")[0], rest.split(": ")[1].split(" ")[0], rest.split(": ")[2]
        words = numbers.replace(",", "").split()
        measured.setdefault((speed[1:], filtering), {})[joint] = (float(words[5]), float(words[8]))  # stance, swing
    for (speed, filtering), joints in measured.items():
        shown = [f"{v:.2f}" for joint in ["knee", "hip"] for v in joints[joint]]
        prefix = f"| {speed} | {filtering} | "
        line = next(l for l in DOC.splitlines() if l.startswith(prefix))
        documented = [float(v) for v in line[len(prefix):].strip(" |").split(" | ")]
        for got, doc in zip([float(v) for v in shown], documented):
            assert abs(got - doc) <= 0.05, (speed, filtering, shown, documented)
    for speed in ["2", "3"]:
        centres, segments = measured[(speed, "centres")], measured[(speed, "segments")]
        assert segments["knee"][1] < centres["knee"][1] - 2.0  # the knee's swing
        assert segments["knee"][0] < centres["knee"][0]  # its stance
