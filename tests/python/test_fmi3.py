"""FMI 3.0 beside FMI 2.0: build-fmu packages TransfemoralKnee, GaitPlayback,
KneeController and the two legs as FMI 3.0 FMUs (target/fmu/fmi3/; the legs'
runs are in test_fmi3_legs.py) from the same tables
and the same binaries. FMPy validates them and simulates them with its
defaults; their results equal the FMI 2.0 FMUs' to the last bit; the calls
FMI 3.0 changed (instantiation, fmi3DoStep's out-arguments, the independent
variable, typed get/set) and the ones this FMU does not provide answer as
the standard asks, each refusal in FMI 3.0's words; the generated header
compiles against the official fmi3Functions.h."""

import ctypes
import os
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu

from conftest import ROOT
from fmu_helpers import OUTPUTS
from test_c_importer import FMI_HEADERS, compile_c
from test_fmu_simulation import input_signals

MODELS = ["TransfemoralKnee", "GaitPlayback", "KneeController", "TransfemoralLeg", "TransfemoralFreeLeg"]
FOLDERS = {"linux64": "x86_64-linux", "win64": "x86_64-windows", "aarch64-linux": "aarch64-linux"}


@pytest.fixture(scope="module")
def fmi3_dir(fmu):
    return fmu.parent / "fmi3"


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_each_fmi3_fmu(fmi3_dir, model):
    assert validate_fmu(str(fmi3_dir / f"{model}.fmu")) == []
    assert read_model_description(str(fmi3_dir / f"{model}.fmu")).fmiVersion == "3.0"


@pytest.mark.parametrize("model", MODELS)
def test_the_fmi3_fmu_has_the_fmi2_variables_and_binaries(fmu, fmi3_dir, model):
    """The same variables under the same value references, the same
    instantiation token as the GUID, time as the independent variable, each
    event indicator as a variable of its own (FMI 2.0 counts them), and the
    same binaries under FMI 3.0's folder names."""
    two = read_model_description(str(fmu.parent / f"{model}.fmu"))
    three = read_model_description(str(fmi3_dir / f"{model}.fmu"))
    assert three.guid == two.guid  # FMPy reads instantiationToken as guid
    independent = [v for v in three.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type) for v in independent] == [("time", "Float64")]
    types = {"Real": "Float64", "Integer": "Int32"}
    rows = lambda md, rename: [(v.name, v.valueReference, rename.get(v.type, v.type), v.causality,
                                v.variability, v.start, v.unit) for v in md.modelVariables
                               if v.causality != "independent" and v.valueReference < 1_000_000]
    assert rows(three, {}) == rows(two, types)
    indicators = [(e.variable.valueReference, e.variable.type, e.variable.causality) for e in three.eventIndicators]
    assert indicators == [(1_000_001 + i, "Float64", "local") for i in range(two.numberOfEventIndicators)]
    assert len(three.modelVariables) == len(two.modelVariables) + 1 + len(indicators)
    assert [o.variable.name for o in three.outputs] == [o.variable.name for o in two.outputs]
    with zipfile.ZipFile(fmu.parent / f"{model}.fmu") as z2, zipfile.ZipFile(fmi3_dir / f"{model}.fmu") as z3:
        binaries2 = {n: z2.read(n) for n in z2.namelist() if n.startswith("binaries/")}
        binaries3 = {n: z3.read(n) for n in z3.namelist() if n.startswith("binaries/")}
    # The same binaries under FMI 3.0's names; macOS's universal binary is
    # FMI 3.0's two folders (their bytes: test_macos.py).
    darwin = {n for n in binaries3 if "-darwin/" in n}
    assert sorted(darwin) == [f"binaries/aarch64-darwin/{model}.dylib", f"binaries/x86_64-darwin/{model}.dylib"]
    renamed = {f"binaries/{FOLDERS[n.split('/')[1]]}/{n.split('/')[2]}": b for n, b in binaries2.items()
               if "/darwin64/" not in n}
    assert renamed == {n: b for n, b in binaries3.items() if n not in darwin} and len(binaries3) == 5


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_fmpy_runs_the_fmi3_knee_as_the_fmi2_one(fmu, fmi3_dir, winter_kinematics, fmi_type):
    """FMPy's defaults for each interface, Winter's record as inputs: every
    output equals the FMI 2.0 FMU's bit for bit (test_fmu_simulation.py
    holds those against `knee evaluate`)."""
    _, columns = winter_kinematics
    dt = float(columns["time"][1] - columns["time"][0])
    signals = input_signals(columns, 0.9, 200.0, 400.0)
    options = dict(start_time=float(columns["time"][0]), stop_time=float(columns["time"][-1]),
                   output_interval=dt, input=signals, output=OUTPUTS, fmi_type=fmi_type)
    if fmi_type == "CoSimulation":
        options["step_size"] = dt
    two = simulate_fmu(str(fmu), **options)
    three = simulate_fmu(str(fmi3_dir / "TransfemoralKnee.fmu"), **options)
    assert len(three) == len(two) == len(columns["time"])
    for name in ["time", *OUTPUTS]:
        assert np.array_equal(three[name], two[name]), name
    assert np.ptp(three["tau2"]) > 10.0  # the record moved the knee


def test_fmpy_plays_the_fmi3_record_as_the_fmi2_one(fmu, fmi3_dir):
    two = simulate_fmu(str(fmu.parent / "GaitPlayback.fmu"))
    three = simulate_fmu(str(fmi3_dir / "GaitPlayback.fmu"))
    assert two.dtype.names == three.dtype.names and len(two) > 100
    for name in two.dtype.names:
        assert np.array_equal(three[name], two[name]), name


class Opened3:
    """An FMI 3.0 instance through FMPy's ctypes wrappers, with a logger
    that records every message. `extracted`: the FMU's description and
    folder, already read and unzipped."""

    def __init__(self, fmu_path, kind="CoSimulation", token=None, extracted=None, **instantiate):
        self.md, self.dir = extracted or (read_model_description(str(fmu_path)), fmpy.extract(str(fmu_path)))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        cls = FMU3Slave if kind == "CoSimulation" else FMU3Model
        self.fmu = cls(guid=token or self.md.guid, unzipDirectory=self.dir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="fmi3 test")
        self.fmu.instantiate(logMessage=self._log, **instantiate)

    def _log(self, env, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def refused(self, call, *args):
        """Calls the C function `call` (its name) and returns its status and
        the message it logged."""
        before = len(self.messages)
        status = getattr(self.fmu.dll, call)(self.fmu.component, *args)
        new = self.messages[before:]
        return status, (new[-1][2] if new else "")


def floats(*values):
    return (ctypes.c_double * len(values))(*values)


def vrs(*values):
    return (ctypes.c_uint32 * len(values))(*values)


def test_fmi3_co_simulation_calls(fmi3_dir):
    """The step's out-arguments, the independent variable, the typed
    get/set, the FMU state and the refusals, as FMI 3.0 asks."""
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu")
    f, vr = o.fmu, o.vr
    f.enterInitializationMode(startTime=1.0, stopTime=2.0)
    f.setFloat64([vr["theta1"], vr["beta2"]], [0.2, 0.5])
    f.exitInitializationMode()
    assert f.getFloat64([vr["time"]]) == [1.0]
    event, terminate, early, last = f.doStep(1.0, 0.25)
    assert (event, terminate, early, last) == (False, False, False, 1.25)
    assert f.getFloat64([vr["time"], vr["theta1"]]) == [1.25, 0.2]

    # A saved state comes back through its bytes.
    state = f.getFMUState()
    saved = f.serializeFMUState(state)
    f.doStep(1.25, 0.25)
    restored = f.deserializeFMUState(saved)
    f.setFMUState(restored)
    assert f.getFloat64([vr["time"]]) == [1.25]

    refusals = {
        "wrong step": o.refused("fmi3DoStep", ctypes.c_double(1.0), ctypes.c_double(0.1), ctypes.c_bool(True),
                                *(ctypes.byref(ctypes.c_bool()) for _ in range(3)), ctypes.byref(ctypes.c_double())),
        "Int8 of a Float64": o.refused("fmi3GetInt8", vrs(vr["theta1"]), ctypes.c_size_t(1),
                                       (ctypes.c_int8 * 1)(), ctypes.c_size_t(1)),
        "set time": o.refused("fmi3SetFloat64", vrs(vr["time"]), ctypes.c_size_t(1), floats(3.0), ctypes.c_size_t(1)),
        "arrays": o.refused("fmi3GetFloat64", vrs(vr["theta1"]), ctypes.c_size_t(1), floats(0.0, 0.0),
                            ctypes.c_size_t(2)),
        "NULL out": o.refused("fmi3DoStep", ctypes.c_double(1.25), ctypes.c_double(0.1), ctypes.c_bool(True),
                              None, ctypes.byref(ctypes.c_bool()), ctypes.byref(ctypes.c_bool()),
                              ctypes.byref(ctypes.c_double())),
        "clock": o.refused("fmi3GetClock", vrs(0), ctypes.c_size_t(1), (ctypes.c_bool * 1)()),
        "configuration": o.refused("fmi3EnterConfigurationMode"),
    }
    expected = {
        "wrong step": "fmi3DoStep: currentCommunicationPoint = 1 differs from the FMU's time 1.25",
        "Int8 of a Float64": "fmi3GetInt8: theta1 (value reference 0) is a Float64 variable: use fmi3GetFloat64",
        "set time": "fmi3SetFloat64: value reference 1000000 is time, the independent variable",
        "arrays": "fmi3GetFloat64: nValues = 2, but the 1 value references are all of scalar variables",
        "NULL out": "fmi3DoStep: eventHandlingNeeded is NULL",
        "clock": "fmi3GetClock: this FMU has no clocks",
        "configuration": "fmi3EnterConfigurationMode: this FMU has no structural parameters",
    }
    for case, (status, message) in refusals.items():
        assert status == 3, (case, status, message)  # fmi3Error
        assert message.startswith(expected[case]), (case, message)
    # The instance is as it was: the refused calls changed nothing.
    assert f.getFloat64([vr["time"], vr["theta1"]]) == [1.25, 0.2]
    # Empty calls of the types it has not are no-ops, as for any type.
    assert f.getInt8([]) == [] and f.getString([]) == []
    for status, _, message in o.messages:
        assert "fmi2" not in message, message
    f.terminate()
    f.freeInstance()


def test_a_discarded_fmi3_step_stays_in_step_mode(fmi3_dir):
    """A step whose outputs would not be finite (ω1 = 1e200) returns
    fmi3Discard with lastSuccessfulTime at its start; the instance stays in
    Step Mode (FMI 3.0 has no StepFailed: FMI 2.0's instance goes there,
    test_fmu_misuse.py) and steps on once the input is back in range."""
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu")
    f, vr = o.fmu, o.vr
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, 0.1)
    f.setFloat64([vr["theta1"], vr["omega1"]], [1.0, 1e200])
    out = [ctypes.c_bool(True), ctypes.c_bool(True), ctypes.c_bool(True), ctypes.c_double(-1.0)]
    status = f.dll.fmi3DoStep(f.component, ctypes.c_double(0.1), ctypes.c_double(0.1), ctypes.c_bool(True),
                              *(ctypes.byref(x) for x in out))
    assert status == 2, o.messages[-1:]  # fmi3Discard
    assert [x.value for x in out] == [False, False, False, 0.1]
    assert "not finite" in o.messages[-1][2] and "omega1 = 1e200" in o.messages[-1][2]
    assert f.getFloat64([vr["time"]]) == [0.1]
    f.setFloat64([vr["omega1"]], [1.0])
    assert f.doStep(0.1, 0.1)[3] == 0.1 + 0.1


def test_fmi3_model_exchange_calls(fmi3_dir):
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu", kind="ModelExchange")
    f, vr = o.fmu, o.vr
    assert f.getNumberOfContinuousStates() == 0 and f.getNumberOfEventIndicators() == 0
    f.enterInitializationMode()
    f.setFloat64([vr["omega2"]], [1.0])
    f.exitInitializationMode()
    flags = f.updateDiscreteStates()
    assert flags[:5] == (False, False, False, False, False)
    f.enterContinuousTimeMode()
    f.setTime(0.5)
    assert f.getFloat64([vr["time"]]) == [0.5]
    assert f.completedIntegratorStep() == (False, False)
    # ∂tau2/∂omega2 is beta2 (the friction's slope), from the directional derivative.
    beta2 = f.getFloat64([vr["beta2"]])[0]
    assert f.getDirectionalDerivative([vr["tau2"]], [vr["omega2"]], [1.0]) == [pytest.approx(beta2, rel=1e-12)]
    status, message = o.refused("fmi3DoStep", ctypes.c_double(0.5), ctypes.c_double(0.1), ctypes.c_bool(True),
                                *(ctypes.byref(ctypes.c_bool()) for _ in range(3)), ctypes.byref(ctypes.c_double()))
    assert (status, message) == (3, "fmi3DoStep: illegal call sequence: fmi3DoStep is a Co-Simulation function, "
                                    "and this instance was instantiated for Model Exchange")
    f.terminate()
    f.freeInstance()


def test_fmi3_instantiation_refuses_what_it_cannot_honour(fmi3_dir):
    """A wrong instantiation token, Event Mode in Co-Simulation and
    intermediate variables: no instance, and the reason in the log."""
    path = fmi3_dir / "TransfemoralKnee.fmu"
    cases = [
        (dict(token="{00000000-0000-0000-0000-000000000000}"), "instantiationToken {00000000"),
        (dict(eventModeUsed=True), "eventModeUsed = true, but this FMU has no Event Mode in Co-Simulation"),
        (dict(requiredIntermediateVariables=[0]), "requiredIntermediateVariables is not empty"),
    ]
    for kwargs, words in cases:
        messages = []
        md = read_model_description(str(path))
        slave = FMU3Slave(guid=kwargs.pop("token", md.guid), unzipDirectory=fmpy.extract(str(path)),
                          modelIdentifier="TransfemoralKnee", instanceName="refused")
        with pytest.raises(Exception, match="Failed to instantiate"):
            slave.instantiate(logMessage=lambda env, s, c, m: messages.append(m.decode()), **kwargs)
        assert any(words in m for m in messages), (kwargs, messages)
        assert not any("fmi2" in m for m in messages), messages


def test_the_log_message_is_text_not_a_format(fmi3_dir):
    """FMI 3.0's logger takes plain text: a value with '%' reaches it as
    written (FMI 2.0's takes a format, and gets "%s")."""
    o = Opened3(fmi3_dir / "TransfemoralKnee.fmu", loggingOn=True)
    names = (ctypes.c_char_p * 1)(b"log%s%n")
    status = o.fmu.dll.fmi3SetDebugLogging(o.fmu.component, ctypes.c_bool(True), ctypes.c_size_t(1), names)
    assert status == 3
    assert 'unknown log category "log%s%n"' in o.messages[-1][2]


def test_the_fmi3_header_compiles_against_the_official_one_and_catches_a_mismatch(tmp_path):
    header = ROOT / "modelDescription" / "fmi3" / "TransfemoralKnee.h"
    main = tmp_path / "main.c"
    main.write_text('#include "TransfemoralKnee.h"\nint main(void) { return TRANSFEMORALKNEE_VR_TIME == 1000000u ? 0 : 1; }\n')
    ok = compile_c(main, tmp_path / "main", [FMI_HEADERS, header.parent])
    assert ok.returncode == 0, ok.stderr
    text = header.read_text()
    for old, new in [("fmi3Boolean loggingOn,", "int loggingOn,"), ("size_t nValues);", "int nValues);")]:
        broken = tmp_path / "broken"
        broken.mkdir(exist_ok=True)
        assert old in text
        (broken / "TransfemoralKnee.h").write_text(text.replace(old, new, 1))
        bad = compile_c(main, tmp_path / "bad", [FMI_HEADERS, broken])
        assert bad.returncode != 0 and "conflicting types" in bad.stderr, (old, bad.stderr[-500:])


def ecos_loop(playback, knee, steps):
    """Ecos (its own C++ FMI library, fmilibcpp, for both versions): the
    playback's signals into the knee; the knee's torques after each step."""
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    from ecospy.lib import EcosLib
    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    structure.add_model("playback", str(playback))
    structure.add_model("knee", str(knee))
    for name in ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay"]:
        structure.make_real_connection(f"playback::{name}", f"knee::{name}")
    sim = EcosSimulation(step_size=0.0143, structure=structure)
    try:
        sim.set_real("knee::beta2", 0.9)
        assert sim.init()
        out = []
        for _ in range(steps):
            sim.step()
            out.append((sim.get_real("knee::tau2"), sim.get_real("knee::tau_hip")))
        return np.array(out)
    finally:
        sim.terminate()
        sim.free()


def test_ecos_runs_the_fmi3_loop_as_the_fmi2_one(fmu, fmi3_dir):
    """A second importer nobody here wrote, in C++: Ecos gives the FMI 3.0
    playback-to-knee loop the FMI 2.0 loop's torques bit for bit (test_ssp.py
    holds the FMI 2.0 loop against `knee evaluate`)."""
    two = ecos_loop(fmu.parent / "GaitPlayback.fmu", fmu, 100)
    three = ecos_loop(fmi3_dir / "GaitPlayback.fmu", fmi3_dir / "TransfemoralKnee.fmu", 100)
    assert np.ptp(two[:, 0]) > 10.0
    assert np.array_equal(three, two)
