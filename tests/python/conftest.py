"""Shared fixtures: the repository, the built `knee` binary, Winter's data."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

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
