"""The C importer under valgrind memcheck: a full simulation and 100 000
instantiate/initialize/free cycles, with zero errors and zero leaks."""

import subprocess
import zipfile

import pytest

from test_c_importer import importer  # noqa: F401 (the compiled importer fixture)

VALGRIND = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=all",
            "--show-leak-kinds=all"]


@pytest.fixture(scope="module")
def fmu_dir(fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu-mem")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(out)
    return out


def memcheck(args):
    result = subprocess.run(VALGRIND + [str(a) for a in args], capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in result.stderr
    assert "All heap blocks were freed -- no leaks are possible" in result.stderr
    return result


def test_full_simulation_is_clean(importer, fmu_dir, winter_kinematics):  # noqa: F811
    path, _ = winter_kinematics
    out = memcheck([importer, fmu_dir, path, "0.5", "200", "400"])
    assert len(out.stdout.splitlines()) == 107


def test_100000_instance_cycles_are_clean(importer, fmu_dir):  # noqa: F811
    out = memcheck([importer, fmu_dir, "--cycles", "100000"])
    assert out.stdout.strip() == "100000 cycles"
