"""The examples run as documented."""

import subprocess
import sys

from conftest import ROOT


def test_fmpy_example_writes_the_figure(fmu, winter_kinematics, tmp_path):
    path, _ = winter_kinematics
    figure = tmp_path / "tau2.png"
    out = subprocess.run([sys.executable, ROOT / "examples/fmpy_simulate.py", path, "--fmu", fmu,
                          "--f1", "200", "--f2", "400", "-o", figure], check=True, capture_output=True, text=True)
    assert "NRMSE over the record" in out.stdout
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 10_000


def test_readme_fmpy_snippet_runs(fmu, winter_kinematics, tmp_path):
    """The five-line FMPy example of README.md, run as written."""
    readme = (ROOT / "README.md").read_text()
    snippet = readme.split("### FMPy\n\n```python\n", 1)[1].split("```", 1)[0]
    path, _ = winter_kinematics
    (tmp_path / "winter.csv").write_bytes(path.read_bytes())
    (tmp_path / "target").symlink_to(ROOT / "target")
    out = subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, check=True, capture_output=True, text=True)
    low, high = map(float, out.stdout.splitlines()[-1].split())  # FMPy warns about unset inputs first
    assert -25 < low < high < 15  # the knee torque range of Winter's record with beta2 = 0.3


def test_the_co_simulation_timing_example_shows_what_the_readme_says(fmu, winter_kinematics):
    """examples/cosim_timing.py: with zero-order hold the output recorded at
    t[k] is row k - 1's, with input derivatives it is row k's; the README's
    table is this example's output."""
    path, _ = winter_kinematics
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from cosim_timing import rows
    finally:
        sys.path.pop(0)
    table = rows(fmu, path, 27, 3)
    for (_, _, exact, held, moved), (_, _, previous, _, _) in zip(table[1:], table[:-1]):
        assert held == previous  # one row late, exactly
    for _, _, exact, _, moved in table:
        assert abs(moved - exact) <= 1e-9 * max(1.0, abs(exact))
    out = subprocess.run([sys.executable, ROOT / "examples/cosim_timing.py", path, "--fmu", fmu],
                         check=True, capture_output=True, text=True).stdout
    readme = (ROOT / "README.md").read_text()
    assert out.strip() in readme, out


def shank_length(osim, knee, ankle):
    """The distance in the tibia between the knee joint's child frame and the
    ankle joint's parent frame, from the .osim text (lxml: independent of
    OpenSim's API the example uses)."""
    import numpy as np
    from lxml import etree
    tree = etree.parse(str(osim))

    def offset(joint, frame):
        j = tree.find(f".//*[@name='{joint}']")
        socket = j.find(f"socket_{frame}_frame").text.strip()
        f = j.find(f".//PhysicalOffsetFrame[@name='{socket}']")
        return np.array([float(v) for v in f.find("translation").text.split()])
    return float(np.linalg.norm(offset(knee, "child") - offset(ankle, "parent")))


def test_the_joint_centres_example_finds_the_walker_knee(tmp_path):
    """examples/opensim_joint_centres.py on Rajagopal2016 (walker knee, a
    patella on the femur) and gait2354 (subject01): the hip, knee and ankle
    are found by the bodies they connect, and the knee-to-ankle distance of
    every written frame is the tibia's, read from the .osim (to 1e-9 m)."""
    import numpy as np
    import opensim
    cases = [
        (ROOT / "data/opensim-rajagopal2016-walk/IK/ik_setup_walk.xml",
         ROOT / "data/opensim-rajagopal2016-walk/reference/subject_scaled_walk.osim", "walker_knee", "0.5", "0.8"),
        (ROOT / "data/opensim-subject01/subject01_Setup_IK.xml",
         ROOT / "data/opensim-subject01/subject01_simbody.osim", "knee", "0.6", "0.9"),
    ]
    for setup, osim, knee, start, end in cases:
        out = tmp_path / knee
        args = [sys.executable, ROOT / "examples/opensim_joint_centres.py", setup, "-o", out, "--start", start,
                "--end", end] + (["--model", osim] if knee == "walker_knee" else [])
        done = subprocess.run(args, check=True, capture_output=True, text=True)
        assert (f"RIGHT HIP = hip_r, RIGHT KNEE = {knee}_r, RIGHT ANKLE = ankle_r, LEFT HIP = hip_l, "
                f"LEFT KNEE = {knee}_l, LEFT ANKLE = ankle_l") in done.stdout
        table = opensim.TimeSeriesTableVec3(str(out / "joint_centres.trc"))
        assert table.getNumRows() in (19, 31)  # 0.3 s at 60 Hz (subject01), 100 Hz (Rajagopal2016)
        for side in ["RIGHT", "LEFT"]:
            k, a = (table.getDependentColumn(f"{side} {j}") for j in ["KNEE", "ANKLE"])
            lengths = [np.linalg.norm([k[i][c] - a[i][c] for c in range(3)]) for i in range(table.getNumRows())]
            want = shank_length(osim, f"{knee}_{side[0].lower()}", f"ankle_{side[0].lower()}")
            assert np.abs(np.array(lengths) - want).max() <= 1e-9, (side, knee, lengths[:3], want)


def test_the_joint_centres_example_says_what_to_pass_without_a_scaled_model(tmp_path):
    """Rajagopal2016's IK setup names the model Scale writes: without it the
    example says so and names --model (it stopped after 35 s of IK with
    `No object with name knee_r` before)."""
    done = subprocess.run([sys.executable, ROOT / "examples/opensim_joint_centres.py",
                           ROOT / "data/opensim-rajagopal2016-walk/IK/ik_setup_walk.xml", "-o", tmp_path],
                          capture_output=True, text=True)
    assert done.returncode != 0
    assert "subject_scaled_walk.osim does not exist" in done.stderr and "--model" in done.stderr, done.stderr
