"""examples/cross_check.py writes the FMUs and FMPy's results in the FMI
cross-check layout; FMPy's validator of vendor repositories finds no
problem in the FMI 2.0 part, nor its per-directory checks in the FMI 3.0
part, and each result equals its reference (the exporter's own path,
`knee evaluate`) to 1e-9. A result moved off its reference is caught:
the validator is not vacuous here."""

import os
import subprocess
import sys

import numpy as np
from fmpy.cross_check.validate_vendor_repo import (read_csv, validate_cross_check_result, validate_repo,
                                                   validate_test_fmu)

from conftest import ROOT


def test_the_cross_check_tree_validates_and_matches_its_references(fmu, knee, tmp_path):
    out = tmp_path / "fmi-cross-check"
    subprocess.run([sys.executable, ROOT / "examples" / "cross_check.py", out, "--fmus", fmu.parent,
                    "--knee", knee], check=True, capture_output=True)
    _, _, problems = validate_repo(str(out))
    assert problems == []
    results = sorted(d for d, _, files in os.walk(out / "results") if "passed" in files)
    exported = sorted(d for d, _, files in os.walk(out / "fmus") if any(f.endswith(".fmu") for f in files))
    assert len(results) == len(exported) == 6  # knee CS and ME, playback CS; FMI 2.0 and 3.0
    for directory in results + exported:
        if "/3.0/" in directory:
            check = validate_cross_check_result if directory in results else validate_test_fmu
            assert check(directory) == [], directory
    for directory in results:
        model = os.path.basename(directory)
        parts = directory.split(os.sep)
        version, kind = parts[-8], parts[-7]
        reference = read_csv(os.path.join(out, "fmus", version, kind, parts[-6], "transfemoral-knee", "0.1.0", model,
                                          f"{model}_ref.csv"))
        result = read_csv(os.path.join(directory, f"{model}_out.csv"))
        for name in reference.dtype.names[1:]:
            np.testing.assert_allclose(result[name], reference[name], rtol=0, atol=1e-9, err_msg=directory)
    # One result moved by half its range fails the validator (its band is
    # a tenth of the range wide and 21 of 1000 samples long).
    knee_me = next(d for d in results if "/2.0/me/" in d)
    path = os.path.join(knee_me, "TransfemoralKnee_out.csv")
    lines = open(path).read().splitlines()
    header = lines[0].split(",")
    column = header.index("tau2")
    values = np.array([float(line.split(",")[column]) for line in lines[1:]])
    shift = 0.5 * (values.max() - values.min())
    moved = [lines[0]] + [",".join(repr(float(v) + float(shift)) if i == column else v
                                   for i, v in enumerate(line.split(","))) for line in lines[1:]]
    open(path, "w").write("\n".join(moved) + "\n")
    assert validate_cross_check_result(knee_me) != []
