"""The SSP system model target/fmu/TransfemoralKnee.ssp: valid against the
SSP 1.0 schemas (those fmpy ships), and run by three masters nobody here
wrote, each equal to `knee evaluate` on Winter's rows with the parameter
set's values:

- FMPy (fmpy.ssp.simulate_ssp) with every parameter set; its rows are the
  outputs after the step from t_k with the playback's values at t_k (row 0
  carries the connectors' initial zeros, so rows 1.. are compared);
- OSP libcosim (libcosimpy, the SSD's own parameter binding, base.ssv),
  where after k steps the knee shows row k − 1 (FMI 2.0's one-step
  alignment of a direct-feedthrough unit);
- Ecos (ecospy), which passes the playback's values at t_k before reading,
  so that after k steps it shows row k.
Each parameter set is also given through libcosim's and Ecos's own APIs.
Torques agree to 1e-10 N·m (the FMU and the library sum the same terms;
where the knee torque crosses zero the last bits can differ)."""

import os
import subprocess
import zipfile

import numpy as np
import pytest
from lxml import etree
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from conftest import ROOT, read_csv, run

RECORD = ROOT / "modelDescription" / "GaitPlayback" / "resources" / "trial.csv"
SCHEMAS = ROOT / ".venv" / "lib" / "python3.11" / "site-packages" / "fmpy" / "ssp" / "schema"
STEP = 0.0143
SETS = ["base", *[f"table2-case{k}" for k in range(1, 7)], "subject01"]
FLAGS = {"beta2": "--beta2", "F1": "--f1", "F2": "--f2", "m1": "--m1", "r1": "--r1", "I1": "--I1",
         "L1": "--L1", "m2": "--m2", "r2": "--r2", "I2": "--I2", "L2": "--L2"}


@pytest.fixture(scope="module")
def ssp(fmu, tmp_path_factory):
    path = fmu.with_suffix(".ssp")
    directory = tmp_path_factory.mktemp("ssp")
    zipfile.ZipFile(path).extractall(directory)
    return path, directory


def schema(name):
    import fmpy.ssp
    folder = os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema")
    return etree.XMLSchema(etree.parse(os.path.join(folder, name)))


def test_the_package_is_valid_against_the_ssp_schemas(ssp):
    path, directory = ssp
    names = zipfile.ZipFile(path).namelist()
    assert {"SystemStructure.ssd", "resources/TransfemoralKnee.fmu", "resources/GaitPlayback.fmu"} <= set(names)
    assert sorted(n for n in names if n.endswith(".ssv")) == sorted(f"resources/{s}.ssv" for s in SETS)
    ssd_schema = schema("SystemStructureDescription.xsd")
    ssd_schema.assertValid(etree.parse(str(directory / "SystemStructure.ssd")))
    ssv_schema = schema("SystemStructureParameterValues.xsd")
    for s in SETS:
        ssv_schema.assertValid(etree.parse(str(directory / "resources" / f"{s}.ssv")))
    ssd = read_ssd(str(path), validate=True)
    assert [e.name for e in ssd.system.elements] == ["playback", "knee"]
    assert len(ssd.system.connections) == 8
    # Units on every connector.
    tree = etree.parse(str(directory / "SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    reals = tree.findall(".//ssd:Connector/ssc:Real", ns)
    assert reals and all(r.get("unit") for r in reals)


def parameter_values(directory, name):
    return {p.name: float(p.value) for p in read_ssv(str(directory / "resources" / f"{name}.ssv")).parameters}


def reference(knee, tmp_path, values):
    args = []
    for k, v in values.items():
        args += [FLAGS[k], v]
    if "beta2" not in values:
        args += ["--beta2", 0.3]
    out = tmp_path / "ref.csv"
    run(knee, "evaluate", RECORD, *args, "-o", out)
    return read_csv(out)


def test_the_system_carries_openmodelicas_annotation_for_omsimulator(ssp):
    """OMSimulator reads the system's kind and master only from its own
    annotation (oms:SimulationInformation); it must be the system's last
    child, a fixed-step master at the record's step, and in the namespace
    OMSimulator's SSD import expects."""
    _, directory = ssp
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
    system = etree.parse(str(directory / "SystemStructure.ssd")).getroot().find("ssd:System", ns)
    annotations = system[-1]
    assert annotations.tag == f"{{{ns['ssd']}}}Annotations"
    (annotation,) = annotations.findall("ssc:Annotation", ns)
    assert annotation.get("type") == "org.openmodelica"
    (master,) = annotation.findall("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ns)
    assert master.get("description") == "oms-ma"
    assert float(master.get("stepSize")) == STEP


@pytest.mark.parametrize("name", SETS)
def test_fmpy_runs_the_system_with_each_parameter_set(ssp, knee, tmp_path, name):
    path, directory = ssp
    parameter_set = read_ssv(str(directory / "resources" / f"{name}.ssv"))
    for p in parameter_set.parameters:  # names in the system: element.variable
        p.name = "knee." + p.name
    rows = len(read_csv(RECORD)["time"])
    result = simulate_ssp(str(path), stop_time=(rows - 0.5) * STEP, step_size=STEP, parameter_set=parameter_set)
    ref = reference(knee, tmp_path, parameter_values(directory, name))
    assert len(result) == rows
    for output in ["tau2", "tau_hip", "tau1"]:
        np.testing.assert_allclose(result[f"knee.{output}"][1:], ref[output][1:], rtol=1e-12, atol=1e-10)


def libcosim_run(directory, values, integers=None):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(directory), step_size=int(round(STEP * 1e9)))
    knee = ex.slave_index_from_instance_name("knee")
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(knee)}
    for name, value in values.items():
        assert ex.real_initial_value(knee, vr[name], value)
    for name, value in (integers or {}).items():
        assert ex.integer_initial_value(knee, vr[name], value)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    out = []
    for _ in range(len(read_csv(RECORD)["time"]) - 1):
        ex.step()
        out.append(observer.last_real_values(knee, [vr["tau2"], vr["tau_hip"]]))
    return np.array(out)


def test_libcosim_runs_the_system_with_its_own_binding(ssp, knee, tmp_path):
    _, directory = ssp
    got = libcosim_run(directory, {})
    ref = reference(knee, tmp_path, parameter_values(directory, "base"))
    np.testing.assert_allclose(got[:, 0], ref["tau2"][:-1], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(got[:, 1], ref["tau_hip"][:-1], rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("name", SETS[1:])
def test_libcosim_takes_every_parameter_set_through_its_api(ssp, knee, tmp_path, name):
    _, directory = ssp
    values = parameter_values(directory, name)
    got = libcosim_run(directory, values, {"friction_model": 2, "grf_point": 1, "derivative_source": 1})
    args = [a for k, v in values.items() for a in (FLAGS[k], v)]
    out = tmp_path / "ref.csv"
    run(knee, "evaluate", RECORD, *args, "--friction-model", "relative", "-o", out)
    ref = read_csv(out)
    np.testing.assert_allclose(got[:, 0], ref["tau2"][:-1], rtol=1e-12, atol=1e-10)


def ecos_run(path, values, integers=None):
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.lib import EcosLib
    EcosLib.set_log_level("warn")
    sim = EcosSimulation(step_size=STEP, ssp_path=str(path))
    try:
        for name, value in values.items():
            sim.set_real(f"knee::{name}", value)
        for name, value in (integers or {}).items():
            sim.set_integer(f"knee::{name}", value)
        assert sim.init()
        out = []
        for _ in range(len(read_csv(RECORD)["time"]) - 1):
            sim.step()
            out.append((sim.get_real("knee::tau2"), sim.get_real("knee::tau_hip")))
        return np.array(out)
    finally:
        sim.terminate()
        sim.free()


@pytest.mark.parametrize("name", SETS)
def test_ecos_runs_the_system_with_every_parameter_set(ssp, knee, tmp_path, name):
    path, directory = ssp
    values = parameter_values(directory, name)
    got = ecos_run(path, values, {"friction_model": 1, "grf_point": 1})
    ref = reference(knee, tmp_path, values)
    np.testing.assert_allclose(got[:, 0], ref["tau2"][1:], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(got[:, 1], ref["tau_hip"][1:], rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("name", ["TransfemoralKnee", "GaitPlayback"])
def test_fmutool_check_is_clean(fmu, name):
    result = subprocess.run([str(ROOT / ".venv" / "bin" / "fmutool"), "-input", str(fmu.parent / f"{name}.fmu"),
                             "-check"], capture_output=True, text=True)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert "This FMU seems to be compliant with FMI-2.0." in text
    assert "No semantic error against the FMI-2 standard." in text
    assert "ERROR" not in text and "WARNING" not in text, text


# Every parameter of the knee away from its start value, and every choice.
EVERY_REAL = {"m1": 9.1, "r1": 0.19, "I1": 0.12, "L1": 0.44, "m2": 4.2, "r2": 0.25, "I2": 0.09, "L2": 0.43,
              "g": 9.80665, "beta1": 0.2, "beta2": 0.7, "F1": 150.0, "F2": 500.0}
EVERY_CHOICE = {"friction_model": 2, "derivative_source": 1, "grf_point": 1}


def every_parameter_reference(knee, tmp_path):
    args = [a for k, v in EVERY_REAL.items() for a in (f"--{k}" if k not in FLAGS else FLAGS[k], v)]
    out = tmp_path / "every.csv"
    run(knee, "evaluate", RECORD, *args, "--friction-model", "relative", "-o", out)
    return read_csv(out)


def test_libcosim_sets_every_parameter(ssp, knee, tmp_path):
    _, directory = ssp
    got = libcosim_run(directory, EVERY_REAL, EVERY_CHOICE)
    ref = every_parameter_reference(knee, tmp_path)
    np.testing.assert_allclose(got[:, 0], ref["tau2"][:-1], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(got[:, 1], ref["tau_hip"][:-1], rtol=1e-12, atol=1e-10)


def test_ecos_sets_every_parameter(ssp, knee, tmp_path):
    path, _ = ssp
    got = ecos_run(path, EVERY_REAL, EVERY_CHOICE)
    ref = every_parameter_reference(knee, tmp_path)
    np.testing.assert_allclose(got[:, 0], ref["tau2"][1:], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(got[:, 1], ref["tau_hip"][1:], rtol=1e-12, atol=1e-10)
