"""Every command the README and docs/ give in a code block is run by a test
as written, or is on docs/reliability.md's list of exceptions with the
reason. A new command in a document that nothing runs fails
`test_every_documented_command_is_run_or_excepted`.

A command is a line of a fenced shell or text block that starts with a
program a user types (`cargo`, `knee SUBCOMMAND`, `python3`, `.venv/bin/python`,
`bash`, `pip`, `python/build-wheel.sh`, `fmutool`, an environment
assignment); continuation lines are joined and trailing comments dropped.
Commands named in prose (inline code such as `knee analyze --loop`) are
references to the ones in blocks, not commands of their own.

Where a command is run by another test, `RUN_ELSEWHERE` names the test and
the words of the command it runs; those words are checked to be in that
test's file. The rest are run here, from the repository's root as the
documents say, with `knee` being target/release/knee (real-data.md says
so)."""

import os
import re
import subprocess
import sys
import time

import pytest

from conftest import ROOT
from test_python_package import wheel, wheels  # noqa: F401 (fixtures)

SUBCOMMANDS = {"inputs", "evaluate", "events", "table2", "steady", "sweep", "optimize", "threshold", "figures",
               "convert", "grf", "analyze", "plant", "swing", "simulate"}
PROGRAM = re.compile(r"^(cargo|\.venv/bin/python|python3|bash|fmutool|pip|python/build-wheel\.sh|[A-Z_]+=\S*|knee)(\s|$)")


def documented_commands():
    """(document, command) for every command of a fenced block."""
    found = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for lang, body in re.findall(r"^```(\w*)\n(.*?)^```", doc.read_text(), re.S | re.M):
            if lang not in ("", "text", "sh", "bash", "console", "shell"):
                continue
            for line in body.replace("\\\n", " ").splitlines():
                command = " ".join(re.sub(r"\s+#.*$", "", line).split())
                start = PROGRAM.match(command)
                if start and (start.group(1) != "knee" or command.split()[1] in SUBCOMMANDS):
                    found.append((doc.relative_to(ROOT).as_posix(), command))
    return found


def exceptions():
    """docs/reliability.md's table of the documented commands no test runs."""
    text = (ROOT / "docs" / "reliability.md").read_text()
    table = text.split("## Every documented command", 1)[1].split("\n## ", 1)[0]
    rows = [line.replace("\\|", "|") for line in table.splitlines() if line.startswith("| `")]
    return {re.match(r"\| `(.*?)` \|", row).group(1): row for row in rows}


# The command, the test that runs it, and the words that test runs it with.
RUN_ELSEWHERE = {
    "cargo run --release -p build-fmu": ("tests/run-all.sh", "cargo run --quiet --release -p build-fmu"),
    **{f"cargo run --release --bin knee -- {words}": (
        "tests/python/test_readme_commands.py::test_every_knee_command_of_the_readme_runs_as_written",
        "README.md") for words in [
        "inputs data/WinterTableA1.txt -o winter.csv",
        "evaluate winter.csv --beta2 0.5 --f1 200 --f2 400 -o out.csv",
        "events data/WinterTableA1.txt",
        "analyze --markers data/opensim-subject01/derived/joint_centres.trc --external-loads "
        "data/opensim-subject01/subject01_walk1_grf.xml --osim data/opensim-subject01/subject01_simbody.osim "
        "--leg right --compare data/opensim-subject01/derived/inverse_dynamics.sto -o target/subject01",
        "table2 [--grf stance] [--json]", "steady --f1 160 --f2 400", "sweep --beta2 0.3,0.5,0.9 -o s.csv",
        "optimize --beta2 0.3 --f1 320", "threshold --f1 0 --f2 0 --tolerance 1", "figures -o docs/figures"]},
    **{f"cargo run --release --bin knee -- {words}": (
        "tests/python/test_readme_commands.py::test_every_knee_command_of_the_reproduction_document_runs_as_written",
        "reproduction.md") for words in [
        "table2", "sweep --f2 400,560,800", "optimize --beta2 0.3 --f1 320", "threshold --f1 0 --f2 0 --tolerance 1",
        "figures -o docs/figures"]},
    "python/build-wheel.sh --all-platforms": ("tests/python/test_python_package.py::wheels", '"build-wheel.sh", "--all-platforms"'),
    ".venv/bin/python -m maturin sdist -m python/Cargo.toml -o target/sdist": (
        "tests/python/test_python_package.py::test_pip_builds_the_sdist_from_source_with_the_wheels_results",
        '"maturin", "sdist", "-m", ROOT / "python" / "Cargo.toml"'),
    "pip install target/sdist/transfemoral_knee-0.1.0.tar.gz": (
        "tests/python/test_python_package.py::test_pip_builds_the_sdist_from_source_with_the_wheels_results",
        "str(sdist)"),
    ".venv/bin/python examples/opensim_joint_centres.py data/opensim-subject01/subject01_Setup_IK.xml "
    "-o target/subject01-ik --inverse-dynamics": (
        "tests/python/test_real_gait.py::opensim_results", '"subject01_Setup_IK.xml", "-o", out,\n                    "--inverse-dynamics"'),
    "python3 examples/python_sweep.py winter.csv --workers 2": (
        "tests/python/test_python_package.py::test_the_dask_sweep_scales_on_two_local_workers_with_identical_results",
        '"python_sweep.py", tmp_path / "winter.csv"'),
}


def test_every_documented_command_is_run_or_excepted():
    listed = {c: row for c, row in exceptions().items() if c not in AS_RUN}
    here = set(RUN_HERE) | set(IN_A_USERS_VENV)
    unrun = [f"{doc}: {command}" for doc, command in documented_commands()
             if command not in RUN_ELSEWHERE and command not in here and command not in listed]
    assert not unrun, "commands no test runs and docs/reliability.md does not except:\n" + "\n".join(unrun)
    documented = {command for _, command in documented_commands()}
    stale = [c for c in [*RUN_ELSEWHERE, *RUN_HERE, *IN_A_USERS_VENV, *listed] if c not in documented]
    assert not stale, f"no document gives these any more: {stale}"


@pytest.mark.parametrize("command", RUN_ELSEWHERE)
def test_the_test_that_runs_a_command_runs_it(command):
    where, words = RUN_ELSEWHERE[command]
    path, _, name = where.partition("::")
    source = (ROOT / path).read_text()
    assert words in source, (command, where, words)
    if name:
        assert re.search(rf"^def {re.escape(name)}\(", source, re.M), where


def knee_path(command):
    """real-data.md's `knee` is the release build's."""
    return str(ROOT / "target" / "release" / "knee") + command[len("knee"):] if command.startswith("knee ") else command


def run_as_written(command, env=None, timeout=1800):
    started = time.monotonic()
    result = subprocess.run(knee_path(command), shell=True, cwd=ROOT, capture_output=True, text=True,
                            env={**os.environ, **(env or {})}, timeout=timeout)
    assert result.returncode == 0, f"{command}\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    print(f"{command}: {time.monotonic() - started:.0f} s")
    return result.stdout


RUN_HERE = [
    "knee analyze --markers data/opensim-subject01/derived/joint_centres.trc --external-loads "
    "data/opensim-subject01/subject01_walk1_grf.xml --osim data/opensim-subject01/subject01_simbody.osim --leg right "
    "--compare data/opensim-subject01/derived/inverse_dynamics.sto -o target/subject01",
    "knee analyze --markers data/opensim-rajagopal2016-walk/derived/joint_centres.trc --grf "
    "data/opensim-rajagopal2016-walk/ExpData/grf_walk.mot --external-loads data/opensim-rajagopal2016-walk/ID/grf_walk.xml "
    "--osim data/opensim-rajagopal2016-walk/reference/subject_scaled_walk.osim --leg right --compare "
    "data/opensim-rajagopal2016-walk/reference/inverse_dynamics.sto -o target/rajagopal",
    "knee analyze --markers data/c3d-samples/sample_03_gait-pig.c3d --leg right -o target/pig",
    "PROPTEST_RNG_SEED=random PROPTEST_CASES=1000000 cargo test --release -p transfemoral-knee-fmu "
    "--test fmi_random_sequences",
    "PROPTEST_RNG_SEED=random PROPTEST_CASES=1000000 cargo test --release -p transfemoral-knee-fmu "
    "--test fmi_state_buffers",
    "cargo bench -p build-fmu --bench knee && python3 benches/report.py",
    "python3 benches/call_shapes.py [--instructions]",
    "bash benches/evaluate/run.sh",
    "bash benches/instructions.sh",
    "bash benches/pythonfmu/run.sh",
    ".venv/bin/python benches/plant.py [--model leg|free-leg] [--instructions] [--libcosim]",
]
# What a command becomes where docs/reliability.md's table of substitutions
# says so: the optional words both left out and all given; a soak whose
# count only scales its time, at a smaller count; criterion's measurement
# windows shortened (the same code measured, for less long).
AS_RUN = {
    "PROPTEST_RNG_SEED=random PROPTEST_CASES=1000000 cargo test --release -p transfemoral-knee-fmu "
    "--test fmi_random_sequences": [
        "PROPTEST_RNG_SEED=random PROPTEST_CASES=50000 cargo test --release -p transfemoral-knee-fmu "
        "--test fmi_random_sequences"],
    "cargo bench -p build-fmu --bench knee && python3 benches/report.py": [
        "cargo bench -p build-fmu --bench knee -- --warm-up-time 0.2 --measurement-time 0.5 && python3 benches/report.py"],
    "python3 benches/call_shapes.py [--instructions]": [
        "python3 benches/call_shapes.py", "python3 benches/call_shapes.py --instructions"],
    ".venv/bin/python benches/plant.py [--model leg|free-leg] [--instructions] [--libcosim]": [
        ".venv/bin/python benches/plant.py", ".venv/bin/python benches/plant.py --model free-leg --instructions --libcosim"],
}
PRINTS = {"knee analyze": "stride 1: heel strike", "PROPTEST": "test result: ok", "cargo bench": "|",
          "python3 benches/call_shapes.py": "|", "bash benches/evaluate": "rows", "bash benches/instructions":
          "one step", "bash benches/pythonfmu": "PythonFMU", ".venv/bin/python benches/plant.py": "|"}


def test_every_substitution_is_listed():
    listed = exceptions()
    for command in AS_RUN:
        assert command in listed, command


@pytest.mark.parametrize("command", RUN_HERE)
def test_a_command_runs_as_written(fmu, knee, command):
    expected = next(words for start, words in PRINTS.items() if command.startswith(start))
    for concrete in AS_RUN.get(command, [command]):
        out = run_as_written(concrete)
        assert expected in out, (concrete, out[-3000:])


# docs/python.md as a user follows it: a fresh virtual environment whose
# `pip` and `python3` come first on PATH, in a folder that holds the built
# tree (data, examples, target), the commands in the document's order.
# `cargo run --release --bin knee --` is the release build it runs, and the
# scheduler's address is a local cluster's, started here.
IN_A_USERS_VENV = [
    "python/build-wheel.sh",
    "pip install target/wheels/transfemoral_knee-0.1.0-cp39-abi3-manylinux2014_x86_64.manylinux_2_17_x86_64.whl",
    "pip install target/wheels/transfemoral_knee-*-manylinux2014_x86_64*.whl matplotlib",
    "python3 examples/python_stride_plot.py --markers data/opensim-subject01/derived/joint_centres.trc --grf "
    "data/opensim-subject01/subject01_walk1_grf.mot --external-loads data/opensim-subject01/subject01_walk1_grf.xml "
    "--osim data/opensim-subject01/subject01_simbody.osim --compare data/opensim-subject01/derived/inverse_dynamics.sto "
    "-o subject01.png",
    'pip install target/wheels/transfemoral_knee-*-manylinux2014_x86_64*.whl "dask[distributed]"',
    "cargo run --release --bin knee -- inputs data/WinterTableA1.txt -o winter.csv",
    "python3 examples/python_sweep.py winter.csv --workers 2",
    "python3 examples/python_sweep.py winter.csv --scheduler tcp://scheduler:8786",
]
SCHEDULER = """
import sys
from distributed import LocalCluster
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
print(cluster.scheduler_address, flush=True)
sys.stdin.read()
"""


def test_the_python_document_runs_as_written_in_a_users_environment(wheel, tmp_path):
    in_order = [c for doc, c in documented_commands() if doc == "docs/python.md" and c in IN_A_USERS_VENV]
    assert in_order == IN_A_USERS_VENV, in_order
    folder = tmp_path / "work"
    folder.mkdir()
    for name in ["data", "examples", "target", "python"]:
        (folder / name).symlink_to(ROOT / name)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    env = {**os.environ, "PATH": f"{venv / 'bin'}:{os.environ['PATH']}", "VIRTUAL_ENV": str(venv),
           "PIP_DISABLE_PIP_VERSION_CHECK": "1", "MPLBACKEND": "Agg"}
    env.pop("PYTHONPATH", None)
    scheduler = None
    try:
        for command in IN_A_USERS_VENV:
            if command == "python/build-wheel.sh":
                assert wheel.exists()  # the wheels fixture ran it (with --all-platforms)
                continue
            if "--scheduler" in command:
                scheduler = subprocess.Popen([venv / "bin" / "python3", "-c", SCHEDULER], stdin=subprocess.PIPE,
                                             stdout=subprocess.PIPE, text=True, env=env, cwd=folder)
                command = command.replace("tcp://scheduler:8786", scheduler.stdout.readline().strip())
            command = command.replace("cargo run --release --bin knee --", str(ROOT / "target" / "release" / "knee"))
            result = subprocess.run(command, shell=True, cwd=folder, env=env, capture_output=True, text=True,
                                    timeout=900)
            assert result.returncode == 0, f"{command}\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    finally:
        if scheduler:
            scheduler.stdin.close()
            scheduler.wait(timeout=60)
    assert (folder / "subject01.png").read_bytes()[:4] == b"\x89PNG"
