"""The Python package (python/): its wheel built by python/build-wheel.sh
(abi3, manylinux2014, only PyInit__native exported, glibc 2.17 at most);
the package's own tests (python/tests) in a fresh virtual environment where
that wheel is installed with the pinned numpy, pandas, polars and pyarrow
(no compiler); and its readers against the CLI's (`knee convert`,
`knee grf`) and OpenSim's and ezc3d's, here where those are installed."""

import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from conftest import ROOT, run

REQUIREMENTS = ROOT / "tests" / "python" / "requirements.txt"


@pytest.fixture(scope="session")
def wheel():
    for old in (ROOT / "target" / "wheels").glob("transfemoral_knee-*.whl"):
        old.unlink()
    subprocess.run([ROOT / "python" / "build-wheel.sh"], check=True, capture_output=True)
    (path,) = (ROOT / "target" / "wheels").glob("transfemoral_knee-*.whl")
    return path


@pytest.fixture(scope="session")
def package(wheel, tmp_path_factory):
    """The wheel's files, importable from here (the same bytes pip
    installs)."""
    d = tmp_path_factory.mktemp("wheel")
    with zipfile.ZipFile(wheel) as z:
        z.extractall(d)
    sys.path.insert(0, str(d))
    import transfemoral_knee
    assert transfemoral_knee.__file__.startswith(str(d))
    return transfemoral_knee


def pins(*names):
    text = REQUIREMENTS.read_text()
    return [m.group(0) for n in names for m in [re.search(rf"^{n}==\S+", text, re.M)] if m]


def test_the_wheel_is_abi3_manylinux2014_and_exports_only_its_init(wheel, tmp_path):
    assert re.fullmatch(r"transfemoral_knee-0\.1\.0-cp39-abi3-manylinux2014_x86_64\.manylinux_2_17_x86_64\.whl",
                        wheel.name), wheel.name
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        assert {"transfemoral_knee/__init__.py", "transfemoral_knee/_native.pyi", "transfemoral_knee/py.typed",
                "transfemoral_knee/_native.abi3.so"} <= set(names)
        library = z.extract("transfemoral_knee/_native.abi3.so", tmp_path)
        wheel_tags = z.read("transfemoral_knee-0.1.0.dist-info/WHEEL").decode()
    assert "Tag: cp39-abi3-manylinux_2_17_x86_64" in wheel_tags
    nm = subprocess.run(["nm", "-D", "--defined-only", library], check=True, capture_output=True, text=True).stdout
    assert [line.split()[-1] for line in nm.splitlines() if line.strip()] == ["PyInit__native"]
    versions = subprocess.run(["readelf", "--version-info", "--wide", library], check=True, capture_output=True,
                              text=True).stdout
    glibc = {tuple(map(int, v)) for v in re.findall(r"GLIBC_(\d+)\.(\d+)", versions)}
    assert glibc and max(glibc) <= (2, 17), max(glibc)


def test_the_package_tests_pass_in_a_fresh_venv_with_the_wheel_installed(wheel, knee, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    python = venv / "bin" / "python"
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--only-binary=:all:",
                    wheel, *pins("numpy", "pandas", "polars", "pyarrow", "pytest")], check=True)
    # No compiler: the wheel is installed as it is, nothing is built.
    listed = subprocess.run([python, "-m", "pip", "show", "-f", "transfemoral-knee"], check=True,
                            capture_output=True, text=True).stdout
    assert "_native.abi3.so" in listed
    env = {"TRANSFEMORAL_KNEE_ROOT": str(ROOT), "TRANSFEMORAL_KNEE_CLI": str(knee), "PATH": "/usr/bin:/bin"}
    r = subprocess.run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", ROOT / "python" / "tests"],
                       cwd=tmp_path, env=env, capture_output=True, text=True)
    print(r.stdout[-3000:])
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-3000:]
    assert re.search(r"\d+ passed", r.stdout) and "failed" not in r.stdout


def csv_columns(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    values = np.atleast_2d(np.genfromtxt(path, delimiter=",", skip_header=1))
    return header, values


TRIAL = ROOT / "data" / "opensim-subject01"
RAJAGOPAL_TRC = ROOT / "data" / "opensim-rajagopal2016-walk" / "ExpData" / "motion_capture_walk.trc"
SAMPLES = ROOT / "data" / "c3d-samples"


@pytest.mark.parametrize("path", [TRIAL / "subject01_walk1.trc", RAJAGOPAL_TRC], ids=["subject01", "rajagopal2016"])
def test_read_trc_equals_knee_convert_and_opensims_adapter(package, knee, tmp_path, path):
    import opensim
    trc = package.read_trc(path)
    run(knee, "convert", path, "-o", tmp_path / "m.csv")
    header, values = csv_columns(tmp_path / "m.csv")
    assert np.array_equal(trc.time, values[:, 0])
    table = opensim.TimeSeriesTableVec3(str(path))
    assert list(trc.markers) == list(table.getColumnLabels()) and trc.unit == "mm"
    for m, (label, xyz) in enumerate(trc.markers.items()):
        assert np.array_equal(xyz, values[:, 1 + 3 * m:4 + 3 * m], equal_nan=True), label
        column = table.getDependentColumn(label)
        theirs = np.array([[column[i][k] for k in range(3)] for i in range(table.getNumRows())]) * 1e-3
        assert np.array_equal(xyz, theirs, equal_nan=True), label


@pytest.mark.parametrize("name", ["subject01_walk1_grf.mot", "subject01_walk1_ik.mot"])
def test_read_storage_equals_opensims_adapter(package, name):
    import opensim
    storage = package.read_storage(TRIAL / name)
    table = opensim.TimeSeriesTable(str(TRIAL / name))
    assert list(storage.columns) == ["time", *table.getColumnLabels()]
    assert np.array_equal(storage.columns["time"], np.array(table.getIndependentColumn()))
    for label in table.getColumnLabels():
        column = table.getDependentColumn(label)
        assert np.array_equal(storage.columns[label], [column[i] for i in range(table.getNumRows())]), label
    assert storage.in_degrees == (table.getTableMetaDataAsString("inDegrees") == "yes")


@pytest.mark.parametrize("name", ["sample_03_gait-pig.c3d", "sample_26_Walking_Hybrid_1_1.c3d",
                                  "sample_06_newwalk.c3d"])
def test_read_c3d_equals_knee_convert_knee_grf_and_ezc3d(package, knee, tmp_path, name):
    import ezc3d
    c3d = package.read_c3d(SAMPLES / name)
    run(knee, "convert", SAMPLES / name, "-o", tmp_path / "points.csv")
    _, points = csv_columns(tmp_path / "points.csv")
    assert np.array_equal(c3d.points.reshape(len(c3d.points), -1), points[:, 1:], equal_nan=True)
    theirs = ezc3d.c3d(str(SAMPLES / name))
    assert c3d.point_labels == theirs["parameters"]["POINT"]["LABELS"]["value"]
    assert c3d.analog_labels == theirs["parameters"]["ANALOG"]["LABELS"]["value"]
    assert np.array_equal(c3d.analog, theirs["data"]["analogs"][0])
    assert np.array_equal(c3d.point(c3d.point_labels[0]), c3d.points[:, 0], equal_nan=True)
    if c3d.plates:
        run(knee, "grf", SAMPLES / name, "-o", tmp_path / "grf.csv")
        _, grf = csv_columns(tmp_path / "grf.csv")
        for k, plate in enumerate(c3d.plates):
            assert np.array_equal(plate["force"], grf[:, 1 + 7 * k:4 + 7 * k])
            assert np.array_equal(plate["cop"], grf[:, 4 + 7 * k:7 + 7 * k], equal_nan=True)
            assert np.array_equal(plate["free_moment"], grf[:, 7 + 7 * k], equal_nan=True)
