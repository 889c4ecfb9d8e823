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
