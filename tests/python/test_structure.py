"""The code stays readable: no Rust source file over 700 lines and no
function over 120 (without the unit tests at a file's end, and outside the
test folders), the models speak no FMI version (the layer words every
refusal: a model names neither a function of the state machine nor an FMI
2.0 state), no import loop between modules, and ARCHITECTURE.md names what
is there."""

import re

from conftest import ROOT

MAX_FILE_LINES = 700
MAX_FUNCTION_LINES = 120
SOURCE_FOLDERS = ["src", "crates", "fmu", "cli/src", "build-fmu/src", "benches", "python/src"]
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


def model_crates():
    """Every crate of crates/ over the FMI layer (it depends on fmi-layer):
    the models, found rather than listed, so that a new one is checked from
    its first commit."""
    import tomllib

    found = []
    for manifest in sorted((ROOT / "crates").glob("*/Cargo.toml")):
        if "fmi-layer" in tomllib.loads(manifest.read_text()).get("dependencies", {}):
            found.append(manifest.parent)
    return found


def test_the_models_speak_no_fmi_version():
    """Every model (knee, playback, both legs, controller) reaches the FMI
    layer through the version-neutral trait: no state-machine function, no
    FMI 2.0 state."""
    models = model_crates()
    names = {m.name for m in models}
    assert {"knee-fmu", "gait-playback", "leg-fmu", "controller-fmu"} <= names, names
    found = []
    for crate in models:
        for path in sorted((crate / "src").rglob("*.rs")):
            for n, line in enumerate(path.read_text().split("\n"), 1):
                code = line.split("//")[0]
                if re.search(r"\bFunction::|\bModelState\b", code):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


def module_of(path, src):
    """The module path of a source file of the crate rooted at `src`."""
    parts = list(path.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def code_of(text):
    """The text without comments and string literals (paths in them are not imports)."""
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    return re.sub(r"//[^\n]*", "", text)


PATH = re.compile(r"\b(crate|super|self)((?:::\w+)*)(::\{([^}]*)\})?")


def references(module, code):
    """Every module path a file names: in `use` lines and inline alike
    (an inline `crate::a::b::C` is an import a `use`-line reader misses)."""
    for m in PATH.finditer(code):
        head, rest, braces = m.group(1), m.group(2), m.group(4)
        base = {"crate": (), "self": module, "super": module[:-1]}[head]
        segments = base + tuple(s for s in rest.split("::") if s)
        yield segments
        for item in (braces or "").split(","):
            first = item.strip().split("::")[0].strip()
            if re.fullmatch(r"\w+", first) and first != "self":
                yield segments + (first,)


def import_graph(src):
    files = {module_of(p, src): p for p in sorted(src.rglob("*.rs"))}
    graph = {m: set() for m in files}
    for module, path in files.items():
        for named in references(module, code_of(path.read_text())):
            target = next((named[:k] for k in range(len(named), -1, -1) if named[:k] in files), None)
            if target is None or target == module:
                continue
            # A folder and the files inside it are one room.
            if target[:len(module)] == module or module[:len(target)] == target:
                continue
            graph[module].add(target)
    return graph


def cycles(graph):
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted("::".join(c) or "crate" for c in component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_import_loop_between_modules():
    """Read from every path a file names, `use` lines and inline paths
    alike; a folder and its own files are one room, sibling files are not."""
    roots = [ROOT / "src", ROOT / "cli/src", ROOT / "build-fmu/src", ROOT / "python/src"]
    for src in roots + sorted((ROOT / "crates").glob("*/src")):
        loops = cycles(import_graph(src))
        assert not loops, f"{src.relative_to(ROOT)}: {loops}"


def test_the_loop_check_sees_an_inline_path(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "lib.rs").write_text("mod a;\n")
    (tmp_path / "a/mod.rs").write_text("mod x;\nmod y;\n")
    (tmp_path / "a/x.rs").write_text("use super::y::thing;\n")
    (tmp_path / "a/y.rs").write_text("fn f() { let _ = &crate::a::x::OTHER; } // crate::a::z\n")
    assert cycles(import_graph(tmp_path)) == [["a::x", "a::y"]]


def test_the_architecture_page_names_what_is_there():
    """ARCHITECTURE.md: every Rust file it names exists; every module of
    the library, every file of the layer and the model, and every crate of
    the workspace is named in it."""
    import subprocess
    import tomllib

    page = (ROOT / "ARCHITECTURE.md").read_text()
    files = subprocess.run(["git", "ls-files", "*.rs"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    named = set(re.findall(r"[\w/.-]*\w\.rs\b", page))
    missing = sorted(n for n in named if not any(f == n or f.endswith("/" + n) for f in files))
    assert not missing, f"ARCHITECTURE.md names files that are not there: {missing}"
    words = set(re.findall(r"[\w.-]+", page))
    src = ROOT / "src"
    modules = sorted({p.relative_to(src).parts[0].removesuffix(".rs") for p in src.iterdir()} - {"lib", "main"})
    unnamed = [m for m in modules if m not in words and f"{m}.rs" not in words]
    for folder in ["crates/fmi-layer/src", "crates/fmi-layer/src/instance", "crates/knee-model/src",
                   "crates/leg-fmu/src", "crates/knee-fmu/src", "src/lab", "src/trial"]:
        unnamed += [f"{folder}/{p.name}" for p in sorted((ROOT / folder).glob("*.rs")) if p.name not in words]
    members = tomllib.loads((ROOT / "Cargo.toml").read_text())["workspace"]["members"]
    crates = [str(p.parent.relative_to(ROOT)) for m in members if m != "." for p in ROOT.glob(f"{m}/Cargo.toml")]
    assert len(crates) >= 15, crates
    unnamed += [c for c in crates if c.split("/")[-1] not in words]
    assert not unnamed, f"ARCHITECTURE.md does not name {unnamed}"


def normal_dependencies(package):
    """(name, version, local) of every crate in `package`'s normal
    dependency tree, itself aside."""
    import subprocess

    out = subprocess.run(["cargo", "tree", "-q", "-e", "normal", "-p", package, "--prefix", "none"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    found = set()
    for line in out.splitlines()[1:]:
        parts = line.replace(" (*)", "").split()
        if parts:
            found.add((parts[0], parts[1], "(/" in line))
    return found


FMU_CRATES = ["transfemoral-knee-fmu", "gait-playback-fmu", "transfemoral-leg-fmu",
              "transfemoral-free-leg-fmu", "knee-controller-fmu"]
LAB = {"quick-xml", "serde_derive", "sci-rs", "transfemoral-knee"}


def test_an_fmu_library_links_only_the_fmu_wing():
    """The layering the compiler keeps: no FMU crate reaches the lab wing
    (no quick-xml, serde derive or sci-rs, not the facade crate), each has
    one nalgebra, and csv only where a record is read (GaitPlayback)."""
    for package in FMU_CRATES:
        deps = normal_dependencies(package)
        names = {name for name, _, _ in deps}
        assert not names & LAB, (package, names & LAB)
        assert len([d for d in deps if d[0] == "nalgebra"]) <= 1, package
        assert ("csv" in names) == (package == "gait-playback-fmu"), package
        external = {(n, v) for n, v, local in deps if not local}
        assert len(external) <= 32, (package, len(external))
    # The check sees the lab where it is: the CLI links it.
    assert {"quick-xml", "sci-rs"} <= {n for n, _, _ in normal_dependencies("knee-cli")}
