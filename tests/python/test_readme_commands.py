"""The README's commands and Python snippets, and docs/reproduction.md's
commands, run as written, in a fresh
folder beside the built tree (its `data` and `target` linked in), as a
new user runs them after the README's build: every `knee` command of its
command-line section (`cargo run --release --bin knee -- …`, run here by
the binary that command builds; an optional `[--flag]` as shown, without
it), and every Python block, after the `knee inputs` command that writes
the `winter.csv` the first one reads. The build and test commands
themselves are not run here: the test command is this run."""

import re
import shlex
import subprocess
import sys

import pytest

from conftest import ROOT

PREFIX = "cargo run --release --bin knee -- "


def blocks(language, document="README.md"):
    """(line, text) of each fenced block of a document in `language`."""
    text = (ROOT / document).read_text()
    found = []
    for match in re.finditer(rf"^```(?:{language})\n(.*?)^```", text, flags=re.S | re.M):
        found.append((text[: match.start()].count("\n") + 1, match.group(1)))
    return found


def knee_commands(document="README.md"):
    commands = []
    for line, text in blocks("text|sh|bash", document):
        joined = text.replace("\\\n", " ")
        for command in joined.splitlines():
            if command.startswith(PREFIX):
                args = command[len(PREFIX):].split("  #")[0].split(" # ")[0]
                commands.append((line, re.sub(r"\[[^\]]*\]", "", args).split()))
    return commands


@pytest.fixture
def folder(tmp_path):
    for name in ["data", "target"]:
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def test_the_readme_shows_knee_commands_and_python_snippets():
    assert len(knee_commands()) >= 10
    assert len(blocks("python")) >= 2


def failures_in_order(knee, folder, document):
    """Runs a document's knee commands in its order, in one folder (a
    command may read what one before it wrote: `evaluate` reads `inputs`'
    winter.csv); the ones that fail, with where and why."""
    failed = []
    for line, args in knee_commands(document):
        run = subprocess.run([str(knee), *args], cwd=folder, capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            failed.append(f"{document}:{line}: knee {shlex.join(args)}\n{run.stderr[-1000:]}")
    return failed


def test_every_knee_command_of_the_readme_runs_as_written(knee, folder):
    assert failures_in_order(knee, folder, "README.md") == []


def test_every_knee_command_of_the_reproduction_document_runs_as_written(knee, folder):
    """Its remarks after `#` are not arguments."""
    assert len(knee_commands("docs/reproduction.md")) >= 5
    assert failures_in_order(knee, folder, "docs/reproduction.md") == []


@pytest.mark.parametrize("line, code", blocks("python"), ids=lambda v: str(v) if isinstance(v, int) else None)
def test_every_python_snippet_of_the_readme_runs_as_written(fmu, knee, folder, line, code):
    subprocess.run([str(knee), "inputs", "data/WinterTableA1.txt", "-o", "winter.csv"], cwd=folder, check=True)
    run = subprocess.run([sys.executable, "-c", code], cwd=folder, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"README.md:{line}\n{run.stderr[-2000:]}"
