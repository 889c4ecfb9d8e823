"""examples/cross_check.py writes every FMU and the results of FMPy (FMI
2.0 and 3.0) and libcosim (FMI 2.0 Co-Simulation) in the FMI cross-check
layout; FMPy's validator of vendor repositories finds no problem in the
FMI 2.0 part, nor its per-directory checks in the FMI 3.0 part. Each
Co-Simulation result equals its reference (the exporter's own path:
`knee evaluate`, the record, `knee simulate`) to 1e-9; each Model
Exchange result of a leg, CVode at the options' tolerance, comes within
the tolerance its ReadMe states of the native run at a hundredth of the
step. A result moved off its reference is caught: the validator is not
vacuous here."""

import os
import subprocess
import sys

import numpy as np
from fmpy.cross_check.validate_vendor_repo import (read_csv, validate_cross_check_result, validate_repo,
                                                   validate_test_fmu)

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples"))
from cross_check import ME_TOLERANCE  # noqa: E402

MODELS = {"cs": ["GaitPlayback", "KneeController", "TransfemoralFreeLeg", "TransfemoralKnee", "TransfemoralLeg"],
          "me": ["TransfemoralFreeLeg", "TransfemoralKnee", "TransfemoralLeg"]}


def at_reference_times(result, reference):
    """The result's last row at each of the reference's times (a Model
    Exchange result adds rows at its events)."""
    time = result["time"]
    return result[[np.where(np.abs(time - t) <= 1e-9 * max(1.0, abs(t)))[0][-1] for t in reference["time"]]]


def test_the_cross_check_tree_validates_and_matches_its_references(fmu, knee, tmp_path):
    out = tmp_path / "fmi-cross-check"
    subprocess.run([sys.executable, ROOT / "examples" / "cross_check.py", out, "--fmus", fmu.parent,
                    "--knee", knee], check=True, capture_output=True)
    _, _, problems = validate_repo(str(out))
    assert problems == []
    results = sorted(d for d, _, files in os.walk(out / "results") if "passed" in files)
    exported = sorted(d for d, _, files in os.walk(out / "fmus") if any(f.endswith(".fmu") for f in files))
    expected = sorted(os.path.join(out, "fmus", v, k, p, "transfemoral-knee", "0.1.0", m)
                      for v, p in [("2.0", "linux64"), ("3.0", "x86_64-linux")] for k in MODELS for m in MODELS[k])
    assert exported == expected
    importers = sorted({(d.split(os.sep)[-8], d.split(os.sep)[-7], d.split(os.sep)[-5]) for d in results})
    assert importers == [("2.0", "cs", "FMPy"), ("2.0", "cs", "libcosim"), ("2.0", "me", "FMPy"),
                         ("3.0", "cs", "FMPy"), ("3.0", "me", "FMPy")]
    assert len(results) == 16 + 5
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
        result = at_reference_times(read_csv(os.path.join(directory, f"{model}_out.csv")), reference)
        for name in reference.dtype.names[1:]:
            if kind == "me" and model != "TransfemoralKnee":
                if name == "knee_mode":
                    continue  # a lock located a little earlier or later
                atol = ME_TOLERANCE[1] if "omega" in name or "velocity" in name else ME_TOLERANCE[0]
            else:
                atol = 1e-9
            np.testing.assert_allclose(result[name], reference[name], rtol=0, atol=atol, err_msg=directory)
    # One result moved by half its range fails the validator (its band is
    # a tenth of the range wide and 21 of 1000 samples long).
    knee_me = next(d for d in results if "/2.0/me/" in d and d.endswith("TransfemoralKnee"))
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
