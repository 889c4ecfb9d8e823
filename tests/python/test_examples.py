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
