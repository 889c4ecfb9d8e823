"""The packaged FMU: FMPy's validation, the archive's contents, the exported
symbols, the shared library's dependencies and reproducible packaging."""

import os
import re
import subprocess
import zipfile

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import MODELS, ROOT

# The FMI 2.0 functions (common, Model Exchange, Co-Simulation), from the standard.
FMI2_FUNCTIONS = sorted("""
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode fmi2CompletedIntegratorStep
fmi2SetTime fmi2SetContinuousStates fmi2GetEventIndicators fmi2GetContinuousStates
fmi2GetDerivatives fmi2GetNominalsOfContinuousStates
fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus
""".split())


def _fmi3_functions():
    """The FMI 3.0 functions, from the official header the pinned fmpy ships
    (each `#define fmi3X fmi3FullName(fmi3X)`)."""
    import fmpy
    header = os.path.join(os.path.dirname(fmpy.__file__), "c-code", "fmi3Functions.h")
    with open(header) as f:
        return sorted(re.findall(r"#define\s+(fmi3\w+)\s+fmi3FullName\(", f.read()))


FMI3_FUNCTIONS = _fmi3_functions()
# Every shipped library exports both versions' functions: an FMU's
# modelDescription.xml says which version an importer reads.
FMI_FUNCTIONS = sorted(FMI2_FUNCTIONS + FMI3_FUNCTIONS)


def test_validate_fmu_reports_no_problems(fmu):
    assert validate_fmu(str(fmu)) == []


def test_archive_contents(fmu):
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
    assert names == ["modelDescription.xml", "documentation/index.html", "binaries/linux64/TransfemoralKnee.so",
                     "binaries/win64/TransfemoralKnee.dll", "binaries/aarch64-linux/TransfemoralKnee.so",
                     "binaries/darwin64/TransfemoralKnee.dylib"]


def extracted_library(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as z:
        return z.extract("binaries/linux64/TransfemoralKnee.so", tmp_path)


def test_exports_exactly_the_fmi2_and_fmi3_functions(fmu, tmp_path):
    library = extracted_library(fmu, tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", library], check=True, capture_output=True, text=True).stdout
    symbols = sorted(line.split()[-1] for line in out.splitlines() if line.strip())
    assert len(FMI2_FUNCTIONS) == 44 and len(FMI3_FUNCTIONS) == 75
    assert symbols == FMI_FUNCTIONS


def test_depends_only_on_the_c_runtime(fmu, tmp_path):
    library = extracted_library(fmu, tmp_path)
    out = subprocess.run(["readelf", "-d", library], check=True, capture_output=True, text=True).stdout
    needed = {line.split("[")[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line}
    # glibc's libraries (libpthread and libdl are their own files up to glibc
    # 2.33, the versions the binaries are linked against, and stubs since)
    # and the dynamic loader, present on every glibc system; zig links its
    # unwinder in, so not even libgcc_s.
    assert needed <= {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "ld-linux-x86-64.so.2"}, needed


OLDEST_GLIBC = (2, 17)  # manylinux2014's floor: RHEL 7, Ubuntu 14.04 and later


def glibc_versions(library):
    """The GLIBC_x.y symbol versions a library needs (readelf reads every
    architecture's ELF files)."""
    import re
    out = subprocess.run(["readelf", "--version-info", "--wide", library], check=True, capture_output=True,
                         text=True).stdout
    needs = out[out.index("Version needs section"):] if "Version needs section" in out else ""
    return {tuple(int(x) for x in m.groups()) for m in re.finditer(r"Name: GLIBC_(\d+)\.(\d+)(?:\.\d+)?", needs)}


def test_the_linux_binaries_load_on_glibc_2_17(fmu, playback, tmp_path):
    checked = []
    for unit in [fmu.parent / f"{model}.fmu" for model in MODELS]:
        with zipfile.ZipFile(unit) as z:
            for name in z.namelist():
                if name.startswith("binaries/") and name.endswith(".so"):
                    library = tmp_path / unit.stem / name
                    library.parent.mkdir(parents=True, exist_ok=True)
                    library.write_bytes(z.read(name))
                    versions = glibc_versions(library)
                    assert versions, f"{name}: no glibc symbol versions read"
                    assert max(versions) <= OLDEST_GLIBC, f"{unit.name} {name} needs GLIBC_{max(versions)}"
                    checked.append(f"{unit.stem}/{name}")
    assert sorted(checked) == sorted(f"{unit}/binaries/{folder}/{unit}.so" for unit in MODELS
                                     for folder in ["linux64", "aarch64-linux"])


def test_model_description_contract(fmu):
    md = read_model_description(fmu)
    assert md.fmiVersion == "2.0"
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "TransfemoralKnee"
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canInterpolateInputs
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.providesDirectionalDerivative
    assert md.numberOfEventIndicators == 0 and md.numberOfContinuousStates == 0
    by_name = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay", "beta2", "F1", "F2",
                      "cop_dx", "cop_dy"]
    # appended: the value references of the first 34 variables did not move
    assert [by_name[n].valueReference for n in ("cop_dx", "cop_dy", "grf_point")] == [34, 35, 36]
    assert by_name["tau2_grf"].valueReference == 33
    # the choice parameters are Integers (libcosim and Ecos cannot set FMI
    # Enumerations), their codes' meanings in the description
    for name, codes in [("friction_model", ["1 = paper", "2 = relative"]),
                        ("derivative_source", ["1 = inputs", "2 = input_derivatives", "3 = differentiate"]),
                        ("grf_point", ["1 = foot_point", "2 = inputs"])]:
        v = by_name[name]
        assert v.type == "Integer" and v.declaredType is None, name
        assert (v.start, v.min, v.max) == ("1", "1", str(len(codes))), name
        assert all(code in v.description for code in codes), (name, v.description)
    assert not md.typeDefinitions
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs == ["tau1", "tau2", "tau_hip", "knee_angle", "knee_power", "tau2_inertial", "tau2_centripetal",
                       "tau2_hip_acceleration", "tau2_gravity", "tau2_friction", "tau2_grf"]
    units = {u.name: u for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    assert {d.name for d in units["rad"].displayUnits} == {"deg"}
    assert units["N.m"].baseUnit.kg == 1 and units["N.m"].baseUnit.m == 2 and units["N.m"].baseUnit.s == -2
    assert by_name["beta2"].start == "0.3"
    assert md.defaultExperiment.stepSize == "0.0143"
    assert float(md.defaultExperiment.tolerance) == 1e-6  # FMI Library warns without one
    # knee_angle = theta1 - theta2: depends on exactly those two, with constant factors
    knee = next(u for u in md.outputs if u.variable.name == "knee_angle")
    assert [d.name for d in knee.dependencies] == ["theta1", "theta2"]
    assert knee.dependenciesKind == ["constant", "constant"]
    # the knee torque depends on F1 but the knee angle does not; tau2_gravity on theta2 only
    gravity = next(u for u in md.outputs if u.variable.name == "tau2_gravity")
    assert [d.name for d in gravity.dependencies] == ["theta2"]


def test_two_builds_are_byte_identical(fmu, tmp_path):
    """Every FMU and the SSP, built twice (each build links every FMU
    crate's library again)."""
    import hashlib
    digest = lambda p: hashlib.sha256(p.read_bytes()).hexdigest()  # noqa: E731 (a short diff on failure)
    builds = []
    for name in ["a", "b"]:
        out = tmp_path / name / "TransfemoralKnee.fmu"
        out.parent.mkdir()
        subprocess.run(["cargo", "run", "--release", "--quiet", "-p", "build-fmu", "--", "--no-demo", "-o", str(out)],
                       cwd=ROOT, check=True, capture_output=True)
        files = [f"{model}.fmu" for model in MODELS] + ["TransfemoralKnee.ssp", "TransfemoralLegLoop.ssp"]
        builds.append({f: digest(out.parent / f) for f in files})
    assert builds[0] == builds[1]
    assert builds[0]["TransfemoralKnee.fmu"] == digest(fmu)


def test_the_library_links_no_fmi_symbols(tmp_path):
    """The C functions live in the FMU crates (fmu/*: the shared libraries)
    only: the library depends on no FMU crate, and a shared library that
    links it (as a Python extension would) exports no fmi2 symbol."""
    tree = subprocess.run(["cargo", "tree", "--quiet", "-p", "transfemoral-knee", "--edges", "normal"], cwd=ROOT,
                          check=True, capture_output=True, text=True).stdout
    fmu_crates = [re.search(r'^name = "([^"]+)"', m.read_text(), re.M).group(1)
                  for m in sorted((ROOT / "fmu").glob("*/Cargo.toml"))]
    assert len(fmu_crates) >= 6 and "transfemoral-knee-fmu" in fmu_crates, fmu_crates
    assert "transfemoral-knee v" in tree and not [c for c in fmu_crates if f"{c} v" in tree], tree
    user = tmp_path / "library-user"
    (user / "src").mkdir(parents=True)
    (user / "Cargo.toml").write_text(f"""[package]
name = "library-user"
version = "0.0.0"
edition = "2024"

[lib]
crate-type = ["cdylib"]

[dependencies]
transfemoral-knee = {{ path = "{ROOT}" }}

[workspace]
""")
    (user / "src" / "lib.rs").write_text("""
/// Something of the library that the linker must keep.
#[unsafe(no_mangle)]
pub extern "C" fn library_user_knee_torque(theta2: f64) -> f64 {
    let mut x = [0.0; transfemoral_knee::Inputs::COUNT];
    x[1] = theta2;
    transfemoral_knee::Params::default()
        .evaluate(&transfemoral_knee::Inputs::from_array(x))
        .map_or(f64::NAN, |y| y.tau2)
}
""")
    import shutil
    shutil.copy(ROOT / "Cargo.lock", user / "Cargo.lock")  # the project's pinned versions
    env = dict(os.environ, CARGO_TARGET_DIR=str(ROOT / "target" / "library-user"))
    subprocess.run(["cargo", "build", "--quiet", "--release", "--offline"], cwd=user, check=True, env=env)
    library = ROOT / "target" / "library-user" / "release" / "liblibrary_user.so"
    symbols = subprocess.run(["nm", "-D", "--defined-only", library], check=True, capture_output=True,
                             text=True).stdout.split()
    assert "library_user_knee_torque" in symbols
    assert not [s for s in symbols if s.startswith("fmi2")], symbols
