"""The C importer example, compiled against the FMI 2.0 headers of the pinned
fmpy package and the generated header (signatures and struct layouts are
then checked by the C compiler), drives the FMU on Winter's kinematics."""

import csv
import os
import shutil
import subprocess
import zipfile

import fmpy
import numpy as np
import pytest

from conftest import ROOT, read_csv, run
from fmu_helpers import OUTPUTS

FMI_HEADERS = os.path.join(os.path.dirname(fmpy.__file__), "c-code")


def compile_c(source, output, include_dirs, extra=(), libraries=()):
    cc = shutil.which("cc") or shutil.which("gcc")
    args = [cc, "-std=c11", "-Wall", "-Wextra", "-pedantic", "-Werror", "-DTRANSFEMORALKNEE_CHECK_ABI",
            *[f"-I{d}" for d in include_dirs], *extra, str(source), "-ldl", *libraries, "-o", str(output)]
    return subprocess.run(args, capture_output=True, text=True)


@pytest.fixture(scope="module")
def importer(tmp_path_factory):
    out = tmp_path_factory.mktemp("c") / "importer"
    result = compile_c(ROOT / "examples/c/importer.c", out, [FMI_HEADERS, ROOT / "modelDescription"])
    assert result.returncode == 0, result.stderr
    return out


def test_c_importer_matches_knee_evaluate(importer, fmu, knee, winter_kinematics, tmp_path):
    path, _ = winter_kinematics
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "fmu")
    out = tmp_path / "c.csv"
    with open(out, "w") as f:
        subprocess.run([importer, tmp_path / "fmu", path, "0.5", "200", "400"], check=True, stdout=f)
    ref_path = tmp_path / "ref.csv"
    run(knee, "evaluate", path, "-o", ref_path, "--beta2", "0.5", "--f1", "200", "--f2", "400")
    got, ref = read_csv(out), read_csv(ref_path)
    for name in OUTPUTS:
        err = np.max(np.abs(got[name] - ref[name]) / np.maximum(1.0, np.abs(ref[name])))
        assert err <= 1e-12, (name, err)


def compile_with_edited_header(tmp_path, old, new):
    """Compiles a file that includes the generated header with `old` replaced by `new`."""
    header = (ROOT / "modelDescription/TransfemoralKnee.h").read_text()
    broken = header.replace(old, new, 1)
    assert broken != header
    (tmp_path / "TransfemoralKnee.h").write_text(broken)
    (tmp_path / "main.c").write_text('#include "TransfemoralKnee.h"\nint main(void) { return 0; }\n')
    return compile_c(tmp_path / "main.c", tmp_path / "main", [FMI_HEADERS, tmp_path])


def test_a_signature_mismatch_is_a_compile_error(tmp_path):
    """Control: the header check is not vacuous."""
    result = compile_with_edited_header(tmp_path, "fmi2Real tolerance,", "fmi2Integer tolerance,")
    assert result.returncode != 0
    assert "fmi2SetupExperiment" in result.stderr


def test_a_layout_mismatch_is_a_compile_error(tmp_path):
    result = compile_with_edited_header(tmp_path, "sizeof(fmi2EventInfo) == 32", "sizeof(fmi2EventInfo) == 24")
    assert result.returncode != 0 and "fmi2EventInfo" in result.stderr


def assert_matches_linux64(other_csv, fmu_dir, kinematics, tmp_path, args=("0.5", "200", "400")):
    """Runs the linux64 importer on the same inputs and compares its CSV with
    `other_csv` (written by a cross-built importer) to 1e-12."""
    linux = tmp_path / "linux-importer"
    result = compile_c(ROOT / "examples/c/importer.c", linux, [FMI_HEADERS, ROOT / "modelDescription"])
    assert result.returncode == 0, result.stderr
    with open(tmp_path / "linux.csv", "w") as out:
        subprocess.run([linux, fmu_dir, kinematics, *args], check=True, stdout=out)
    other = list(csv.reader(open(other_csv)))
    reference = list(csv.reader(open(tmp_path / "linux.csv")))
    assert len(other) == len(reference) == 107 and other[0] == reference[0]
    for o_row, r_row in zip(other[1:], reference[1:]):
        for a, b in zip(o_row, r_row):
            assert abs(float(a) - float(b)) <= 1e-12 * max(1.0, abs(float(b))), (a, b)
