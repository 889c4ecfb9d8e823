"""The code stays readable: no Rust source file over 700 lines and no
function over 120 (without the unit tests at a file's end, and outside the
test folders), and the models speak no FMI version (the layer words every
refusal: a model names neither a function of the state machine nor an FMI
2.0 state)."""

import re

from conftest import ROOT

MAX_FILE_LINES = 700
MAX_FUNCTION_LINES = 120
SOURCE_FOLDERS = ["src", "fmu", "cli/src", "build-fmu/src", "benches", "python/src"]
FUNCTION = re.compile(r'^(\s*)(pub(\([a-z]+\))? )?(const )?(unsafe )?(extern "C" )?fn (\w+)')


def sources():
    for folder in SOURCE_FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.rs")):
            if "tests" not in path.relative_to(ROOT).parts:
                yield path


def without_unit_tests(lines):
    """The file's lines up to its `#[cfg(test)] mod tests` block."""
    for i, line in enumerate(lines[:-1]):
        if line.startswith("#[cfg(test)]") and lines[i + 1].startswith("mod tests"):
            return lines[:i]
    return lines


def functions(lines):
    """(name, first line, length) of each function: from its signature to
    the closing brace at its indentation."""
    for i, line in enumerate(lines):
        m = FUNCTION.match(line)
        if not m:
            continue
        for j in range(i + 1, len(lines)):
            if lines[j] == m.group(1) + "}":
                yield m.group(7), i + 1, j - i + 1
                break


def test_no_source_file_or_function_is_too_long():
    too_long = []
    for path in sources():
        lines = without_unit_tests(path.read_text().split("\n"))
        rel = path.relative_to(ROOT)
        if len(lines) > MAX_FILE_LINES:
            too_long.append(f"{rel}: {len(lines)} lines")
        too_long += [f"{rel}:{line} {name}: {n} lines" for name, line, n in functions(lines)
                     if n > MAX_FUNCTION_LINES]
    assert not too_long, "split these (at most %d lines a file, %d a function):\n%s" % (
        MAX_FILE_LINES, MAX_FUNCTION_LINES, "\n".join(too_long))


def test_the_checker_finds_a_long_function():
    """The size check above can fail: a synthetic function of 130 lines."""
    lines = ["fn long() {"] + ["    let x = 1;"] * 128 + ["}"]
    assert list(functions(lines)) == [("long", 1, 130)]
    assert len(without_unit_tests(["fn a() {}", "#[cfg(test)]", "mod tests {", "}"])) == 1


def test_the_models_speak_no_fmi_version():
    """Every model (knee, playback, leg, controller) reaches the FMI layer through the
    version-neutral trait: no state-machine function, no FMI 2.0 state."""
    found = []
    for folder in ["src/knee_fmu", "src/playback", "src/leg_fmu", "src/controller_fmu"]:
        for path in sorted((ROOT / folder).rglob("*.rs")):
            for n, line in enumerate(path.read_text().split("\n"), 1):
                code = line.split("//")[0]
                if re.search(r"\bFunction::|\bModelState\b", code):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)
