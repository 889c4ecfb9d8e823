"""Shared fixtures: the repository, the built `knee` binary, Winter's data."""

import atexit
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

# FMPy's `extract` without a folder unzips into a new temporary folder that
# nobody removes (a full run left some 130 of them, 330 MB, in /tmp): every
# such extraction goes into one folder of this run, removed when it ends.
# Patched here, before the test modules import `extract` from fmpy.
_EXTRACTS = tempfile.mkdtemp(prefix="knee-tests-fmpy-")
atexit.register(shutil.rmtree, _EXTRACTS, True)
_extract = fmpy.extract


def _extract_into_the_runs_folder(filename, unzipdir=None, *args, **kwargs):
    if unzipdir is None:
        unzipdir = tempfile.mkdtemp(dir=_EXTRACTS)
    return _extract(filename, unzipdir, *args, **kwargs)


fmpy.extract = _extract_into_the_runs_folder

ROOT = Path(__file__).resolve().parents[2]
WINTER = ROOT / "data" / "WinterTableA1.txt"


@pytest.fixture(scope="session")
def knee():
    """Path of the release `knee` binary (built on first use)."""
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "knee"], cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "knee"


def run(*args, **kwargs):
    return subprocess.run([str(a) for a in args], check=True, capture_output=True, text=True, **kwargs)


def read_csv(path):
    """A CSV with a header as a dict of numpy columns."""
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


FMU = ROOT / "target" / "fmu" / "TransfemoralKnee.fmu"
# Every FMU build-fmu packages beside TransfemoralKnee.fmu, by model identifier.
MODELS = ["TransfemoralKnee", "GaitPlayback", "TransfemoralLeg", "TransfemoralFreeLeg", "KneeController"]


@pytest.fixture(scope="session")
def fmu():
    """Path of TransfemoralKnee.fmu, packaged by build-fmu (built on first use)."""
    subprocess.run(["cargo", "run", "--release", "--quiet", "-p", "build-fmu", "--", "--no-demo"],
                   cwd=ROOT, check=True, capture_output=True)
    return FMU


@pytest.fixture(scope="session")
def winter_kinematics(knee, tmp_path_factory):
    """Winter's kinematics CSV written by `knee inputs`, and its columns."""
    path = tmp_path_factory.mktemp("kinematics") / "winter.csv"
    run(knee, "inputs", WINTER, "-o", path)
    return path, read_csv(path)


@pytest.fixture(scope="session")
def playback(fmu):
    """Path of GaitPlayback.fmu, packaged by build-fmu beside the knee."""
    return fmu.parent / "GaitPlayback.fmu"
