"""Each FMI version gets what it can have, and its documents name only what
it has. FMI 3.0 has no call that sets input derivatives, so the FMI 3.0
knee refuses derivative_source = 2 (input_derivatives) instead of running
with omega = alpha = 0, and refuses an FMI 2.0 state that carries them.
Every committed description and header names only functions of its own
version that fmpy's official headers declare."""

import ctypes
import re
from pathlib import Path

import pytest

from conftest import ROOT
from fmu_helpers import Opened
from test_c_importer import FMI_HEADERS
from test_fmi3 import Opened3, fmi3_dir, vrs  # noqa: F401 (fmi3_dir: the fixture)

ERROR = 3  # fmi2Error and fmi3Error
NAME = re.compile(r"\bfmi([23])[A-Z][A-Za-z0-9_]*")


def declared_names(version):
    """Every fmiN identifier of the official headers of FMI `version` (the
    functions, their types without the TYPE suffix, the enums' values)."""
    names = set()
    for header in Path(FMI_HEADERS).glob(f"fmi{version}*.h"):
        for match in NAME.finditer(header.read_text(errors="replace")):
            names.add(re.sub(r"TYPE$", "", match.group(0)))
    assert len(names) > 40, (version, FMI_HEADERS)
    return names


def named_functions(path):
    return {(m.group(1), m.group(0)) for m in NAME.finditer(path.read_text())}


def committed_descriptions():
    """(path, version) of each committed modelDescription.xml and generated
    header: FMI 3.0's under modelDescription/fmi3/, FMI 2.0's elsewhere."""
    folder = ROOT / "modelDescription"
    found = []
    for path in sorted([*folder.rglob("modelDescription.xml"), *folder.rglob("*.h")]):
        found.append((path, "3" if "fmi3" in path.relative_to(folder).parts else "2"))
    return found


def test_every_description_names_only_real_functions_of_its_version():
    declared = {"2": declared_names("2"), "3": declared_names("3")}
    descriptions = committed_descriptions()
    assert {v for _, v in descriptions} == {"2", "3"} and len(descriptions) >= 12
    for path, version in descriptions:
        names = named_functions(path)
        other = sorted(n for v, n in names if v != version)
        assert not other, f"{path.relative_to(ROOT)} (FMI {version}.0) names {other}"
        unknown = sorted(n for v, n in names if n not in declared[v])
        assert not unknown, f"{path.relative_to(ROOT)} names {unknown}, which fmpy's FMI {version}.0 headers lack"
    # The documentation ships in both versions' FMUs: each name it gives is
    # a real one of the version its prefix says.
    documentation = ROOT / "modelDescription/documentation/index.html"
    unknown = sorted(n for v, n in named_functions(documentation) if n not in declared[v])
    assert not unknown, f"the documentation names {unknown}"


def test_the_check_catches_a_made_up_name(tmp_path):
    """The case the layer's old prefix rewriting produced."""
    declared = declared_names("3")
    made_up = tmp_path / "modelDescription.xml"
    made_up.write_text('<x description="set with fmi3SetFloat64InputDerivatives"/>')
    assert [n for _, n in named_functions(made_up) if n not in declared] == ["fmi3SetFloat64InputDerivatives"]


def test_the_fmi3_knee_refuses_input_derivatives_and_says_what_to_use(fmi3_dir):
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu")
    f, vr = o.fmu, o.vr
    status, message = o.refused("fmi3SetInt32", vrs(vr["derivative_source"]), ctypes.c_size_t(1),
                                (ctypes.c_int32 * 1)(2), ctypes.c_size_t(1))
    assert status == ERROR, message
    assert message.startswith("fmi3SetInt32: derivative_source = 2 (input_derivatives)"), message
    assert "FMI 3.0 cannot set" in message and "derivative_source = 1" in message, message
    assert "derivative_source = 3" in message and "fmi2" not in message, message
    # Nothing changed, the instance goes on: the rates are the inputs.
    assert f.getInt32([vr["derivative_source"]]) == [1]
    f.enterInitializationMode()
    f.setFloat64([vr["omega2"], vr["beta2"]], [2.0, 0.5])
    f.exitInitializationMode()
    assert f.getFloat64([vr["tau2_friction"]]) == [pytest.approx(1.0)]
    # Differentiation is Co-Simulation's, in either version.
    f.terminate()
    f.freeInstance()
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu")
    o.fmu.setInt32([o.vr["derivative_source"]], [3])
    assert o.fmu.getInt32([o.vr["derivative_source"]]) == [3]
    o.fmu.freeInstance()


def test_an_fmi2_state_with_input_derivatives_is_refused_by_fmi3(fmu, fmi3_dir):
    """Both versions share the binary and the state format; a state that
    needs input derivatives cannot be continued where none can be set."""
    two = Opened(fmu)
    try:
        two.init(integers={"derivative_source": 2})
        two.fmu.setRealInputDerivatives([two.vr["theta1"]], [1], [0.7])
        saved = two.fmu.serializeFMUstate(two.fmu.getFMUstate())
    finally:
        two.close()
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu")
    o.fmu.enterInitializationMode()
    o.fmu.exitInitializationMode()
    data = (ctypes.c_uint8 * len(saved)).from_buffer_copy(bytes(saved))
    state = ctypes.c_void_p()
    status = o.fmu.dll.fmi3DeserializeFMUState(o.fmu.component, data, ctypes.c_size_t(len(saved)),
                                               ctypes.byref(state))
    assert status == ERROR, o.messages[-1:]
    message = o.messages[-1][2]
    assert message.startswith("fmi3DeserializeFMUState:"), message
    assert "FMI 3.0" in message and "input derivatives" in message, message
    # The instance is untouched and steps on.
    assert o.fmu.getInt32([o.vr["derivative_source"]]) == [1]
    assert o.fmu.doStep(0.0, 0.1)[3] == pytest.approx(0.1)
    o.fmu.freeInstance()
