"""The package's tests, run by tests/python/test_python_package.py in a fresh
virtual environment where the built wheel is installed (no compiler): the
repository (TRANSFEMORAL_KNEE_ROOT) for its data and the `knee` command
(TRANSFEMORAL_KNEE_CLI) for the outputs the package must equal."""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(os.environ["TRANSFEMORAL_KNEE_ROOT"])
KNEE = os.environ["TRANSFEMORAL_KNEE_CLI"]
WINTER = ROOT / "data" / "WinterTableA1.txt"
SUBJECT01 = ROOT / "data" / "opensim-subject01"


def run(*args):
    return subprocess.run([KNEE, *map(str, args)], check=True, capture_output=True, text=True)


def read_csv(path):
    """A CSV's columns, each value parsed by float() (the CLI writes the
    shortest text that reads back to the same double)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


@pytest.fixture(scope="session")
def winter(tmp_path_factory):
    """Winter's kinematics (`knee inputs`) and `knee evaluate`'s results."""
    d = tmp_path_factory.mktemp("winter")
    run("inputs", WINTER, "-o", d / "kinematics.csv")
    run("evaluate", d / "kinematics.csv", "-o", d / "evaluated.csv")
    return d / "kinematics.csv", read_csv(d / "kinematics.csv"), read_csv(d / "evaluated.csv")


@pytest.fixture(scope="session")
def subject01(tmp_path_factory):
    """subject01's right leg through `knee analyze` (the planar model,
    --no-axes): its inputs.csv, summary and torques.csv."""
    import json
    d = tmp_path_factory.mktemp("subject01")
    run("analyze", "--markers", SUBJECT01 / "derived" / "joint_centres.trc",
        "--grf", SUBJECT01 / "subject01_walk1_grf.mot", "--external-loads", SUBJECT01 / "subject01_walk1_grf.xml",
        "--osim", SUBJECT01 / "subject01_simbody.osim", "--no-axes", "-o", d)
    return read_csv(d / "inputs.csv"), json.loads((d / "summary.json").read_text()), read_csv(d / "torques.csv")
