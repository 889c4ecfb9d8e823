"""TransfemoralLegLoop.ssp: GaitPlayback moves the thigh of
TransfemoralLeg, KneeController closes the loop around the plant's knee. The
package validates against the SSP 1.0 schemas, and FMPy's run equals a
reference loop over the same three FMUs written here with FMPy's alignment
(a Jacobi master: every component steps from t with the connector values
exchanged after the step before, zero before the first; a row at t holds
the values after the step from t), and so does OSP libcosim's with its own
(the outputs exchanged once in initialization, the time in nanoseconds)."""

import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv
from lxml import etree

from fmu_helpers import Opened
from test_ssp import schema

STEP, STOP = 1e-3, 1.5
THIGH = ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay", "F1", "F2", "cop_dx", "cop_dy"]
# The package's two systems: each SSD and the parameter sets it binds to
# the plant and the controller.
VARIANTS = {
    "controlled": ("SystemStructure.ssd", {"leg": "leg", "controller": "controller"}),
    "passive": ("PassiveKnee.ssd", {"leg": "leg-passive", "controller": "controller-passive"}),
}


@pytest.fixture(scope="module")
def loop(fmu, tmp_path_factory):
    path = fmu.parent / "TransfemoralLegLoop.ssp"
    directory = tmp_path_factory.mktemp("loop")
    with zipfile.ZipFile(path) as z:
        z.extractall(directory)
    return path, directory


def test_the_loop_is_valid_against_the_ssp_schemas(loop):
    _, directory = loop
    ssv = schema("SystemStructureParameterValues.xsd")
    for ssd, sets in VARIANTS.values():
        schema("SystemStructureDescription.xsd").assertValid(etree.parse(str(directory / ssd)))
        for name in sets.values():
            ssv.assertValid(etree.parse(str(directory / "resources" / f"{name}.ssv")))
    names = sorted(n for n in zipfile.ZipFile(loop[0]).namelist() if n.endswith(".fmu"))
    assert names == ["resources/GaitPlayback.fmu", "resources/KneeController.fmu", "resources/TransfemoralLeg.fmu"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_each_system_carries_openmodelicas_annotation_for_omsimulator(loop, variant):
    """OMSimulator 3.0 aborts loading a system without its own annotation
    (`Model "" does not exist in the scope`): each SSD's system ends with a
    fixed-step master at the loop's step, as TransfemoralKnee.ssp's does
    (test_ssp.py)."""
    _, directory = loop
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
    system = etree.parse(str(directory / VARIANTS[variant][0])).getroot().find("ssd:System", ns)
    annotations = system[-1]
    assert annotations.tag == f"{{{ns['ssd']}}}Annotations"
    (annotation,) = annotations.findall("ssc:Annotation", ns)
    assert annotation.get("type") == "org.openmodelica"
    (master,) = annotation.findall("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", ns)
    assert master.get("description") == "oms-ma" and float(master.get("stepSize")) == STEP


def test_the_passive_knee_has_the_swing_studys_damper_and_no_torque(loop, knee):
    """The passive variant's damper is the one `knee swing` finds closest to
    Winter's swing (its default dampers), in the knee-damper form; the
    controller's torque is limited to zero."""
    import re
    from conftest import run
    _, directory = loop
    values = bound_values(directory, "passive")
    best = re.search(r"closest to the record: beta2 = ([0-9.]+) ", run(knee, "swing").stdout)
    assert values["leg.beta2"] == float(best.group(1))
    assert values["leg.friction_model"] == 2  # relative: β2 (ω2 − ω1)
    assert values["controller.torque_limit"] == 0.0
    for key, value in bound_values(directory, "controlled").items():
        if key not in ("leg.beta2",):
            assert values[key] == value, key


def bound_values(directory, variant):
    """The values of a variant's parameter bindings, by element (an Integer
    as int, a Real as float)."""
    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    values = {}
    for element, file in VARIANTS[variant][1].items():
        tree = etree.parse(str(directory / "resources" / f"{file}.ssv"))
        for p in tree.findall(".//ssv:Parameter", ns):
            real, integer = p.find("ssv:Real", ns), p.find("ssv:Integer", ns)
            value = float(real.get("value")) if real is not None else int(integer.get("value"))
            values[f"{element}.{p.get('name')}"] = value
    return values


def reference_loop(directory, values, steps, clock=None, exchange_in_initialization=False):
    """A Jacobi loop over the three FMUs, written out: every component steps
    from t_k by t_(k+1) − t_k with the values exchanged after the step
    before; before the first step, the connectors hold zeros (FMPy) or,
    with `exchange_in_initialization`, the outputs after one pass of
    exchange in initialization mode (playback → plant → controller →
    plant, libcosim). `clock(k)` is t_k (FMPy adds the step to the time;
    libcosim counts nanoseconds). Returns (θ2, knee angle, torque) after
    each step."""
    units = {name: Opened(directory / "resources" / f"{fmu}.fmu") for name, fmu in
             [("playback", "GaitPlayback"), ("leg", "TransfemoralLeg"), ("controller", "KneeController")]}
    play, leg, ctl = units["playback"], units["leg"], units["controller"]
    try:
        for name, unit in units.items():
            unit.fmu.setupExperiment(startTime=0.0)
            for key, value in values.items():
                element, variable = key.split(".")
                if element == name and isinstance(value, int):
                    unit.fmu.setInteger([unit.vr[variable]], [value])
                elif element == name:
                    unit.fmu.setReal([unit.vr[variable]], [value])
            unit.fmu.enterInitializationMode()
        if exchange_in_initialization:
            leg.set(**dict(zip(THIGH, play.get(*THIGH))))
            angle, velocity = leg.get("knee_angle", "knee_velocity")
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=play.get("F2")[0],
                    thigh_angle=play.get("theta1")[0], thigh_velocity=play.get("omega1")[0])
            leg.set(knee_torque=ctl.get("knee_torque")[0])
        for unit in units.values():
            unit.fmu.exitInitializationMode()
        if exchange_in_initialization:
            thigh = dict(zip(THIGH, play.get(*THIGH)))
            (angle, velocity), torque = leg.get("knee_angle", "knee_velocity"), ctl.get("knee_torque")[0]
        else:
            thigh, angle, velocity, torque = {n: 0.0 for n in THIGH}, 0.0, 0.0, 0.0
        rows, time = [], 0.0
        for k in range(steps):
            end = clock(k + 1) if clock else time + STEP
            leg.set(**thigh, knee_torque=torque)
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=thigh["F2"],
                    thigh_angle=thigh["theta1"], thigh_velocity=thigh["omega1"])
            for unit in (play, leg, ctl):
                unit.fmu.doStep(time, end - time if clock else STEP)
            thigh = dict(zip(THIGH, play.get(*THIGH)))
            angle, velocity, theta2 = leg.get("knee_angle", "knee_velocity", "theta2")
            torque = ctl.get("knee_torque")[0]
            rows.append((theta2, angle, torque))
            time = end
        return np.array(rows)
    finally:
        for unit in units.values():
            unit.close()


@pytest.mark.parametrize("variant", VARIANTS)
def test_fmpy_runs_the_loop_as_the_reference_loop(loop, variant):
    """FMPy reads only SystemStructure.ssd and applies the parameter set it
    is given, not the SSD's bindings: each variant's sets are passed as one,
    named element.variable."""
    path, directory = loop
    values = bound_values(directory, variant)
    files = VARIANTS[variant][1]
    parameter_set = read_ssv(str(directory / "resources" / "leg.ssv"))
    parameter_set.parameters = []
    for element, file in files.items():
        for p in read_ssv(str(directory / "resources" / f"{file}.ssv")).parameters:
            p.name = f"{element}.{p.name}"
            parameter_set.parameters.append(p)
    result = simulate_ssp(str(path), stop_time=STOP, step_size=STEP, parameter_set=parameter_set)
    ref = reference_loop(directory, values, len(result))
    np.testing.assert_allclose(result["leg.theta2"], ref[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["leg.knee_angle"], ref[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["controller.knee_torque"], ref[:, 2], rtol=0, atol=1e-9)
    assert result["leg.theta2"][0] != 0.0, "the plant's initial state was bound"
    if variant == "passive":
        assert np.all(result["controller.knee_torque"] == 0.0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_libcosim_runs_the_loop_as_the_reference_loop(loop, variant):
    """libcosim applies the SSD's bindings itself; its row k holds the
    values after step k; its time is k·1e6 ns, as seconds k·1e6/1e9 and
    each step t_(k+1) − t_k (found by comparing the playback's outputs:
    k·1e-3 differs from it in the last bits, and a phase transition of the
    controller one step apart would follow from that)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    _, directory = loop
    log_output_level(CosimLogLevel.ERROR)
    steps = int(round(STOP / STEP))
    # libcosim loads a variant by its SSD's path.
    ssd = VARIANTS[variant][0]
    ex = CosimExecution.from_ssp_file(str(directory if ssd == "SystemStructure.ssd" else directory / ssd),
                                      step_size=1_000_000)
    leg, ctl = ex.slave_index_from_instance_name("leg"), ex.slave_index_from_instance_name("controller")
    vr_leg = {v.name.decode(): v.reference for v in ex.slave_variables(leg)}
    vr_ctl = {v.name.decode(): v.reference for v in ex.slave_variables(ctl)}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    got = []
    for _ in range(steps):
        ex.step()
        got.append(observer.last_real_values(leg, [vr_leg["theta2"], vr_leg["knee_angle"]])
                   + observer.last_real_values(ctl, [vr_ctl["knee_torque"]]))
    ref = reference_loop(directory, bound_values(directory, variant), steps, clock=lambda k: k * 1_000_000 / 1e9,
                         exchange_in_initialization=True)
    np.testing.assert_allclose(np.array(got), ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("variant", VARIANTS)
def test_ecos_runs_the_loop_as_the_reference_loop(loop, variant):
    """Ecos takes the bindings' values through its API (it does not apply
    the SSD's bindings), exchanges the outputs once in initialization and
    adds the step to its time, as FMPy does: the shank's angle equals the
    reference loop's to 1e-9 rad (measured: bit for bit). Ecos reads the
    plant's knee angle and the controller's torque after it has passed the
    new values on, so those two are of the exchanged inputs and are not
    compared row by row."""
    path, directory = loop
    values = bound_values(directory, variant)
    steps = int(round(STOP / STEP))
    theta2 = ecos_theta2(path, values, steps)
    ref = reference_loop(directory, values, steps, exchange_in_initialization=True)
    np.testing.assert_allclose(theta2, ref[:, 0], rtol=0, atol=1e-9)


def libcosim_run(ssp, element, names, steps):
    """libcosim on the SSP at `ssp` (a folder or an .ssp, its bindings
    applied by libcosim, 1 ms steps counted in nanoseconds): `names` of
    `element` after each step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=1_000_000)
    index = ex.slave_index_from_instance_name(element)
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    rows = []
    for _ in range(steps):
        ex.step()
        rows.append(observer.last_real_values(index, [vr[n] for n in names]))
    return np.array(rows)


def ecos_theta2(path, values, steps):
    """Ecos on the package at `path`, the bindings' values set through its
    API: the shank's angle after each step."""
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.lib import EcosLib
    EcosLib.set_log_level("warn")
    sim = EcosSimulation(step_size=STEP, ssp_path=str(path))
    try:
        for key, value in values.items():
            element, variable = key.split(".")
            (sim.set_integer if isinstance(value, int) else sim.set_real)(f"{element}::{variable}", value)
        assert sim.init()
        theta2 = []
        for _ in range(steps):
            sim.step()
            theta2.append(sim.get_real("leg::theta2"))
        return theta2
    finally:
        sim.terminate()
        sim.free()


@pytest.fixture(scope="module")
def passive_package(fmu, tmp_path_factory):
    path = fmu.parent / "TransfemoralLegLoopPassive.ssp"
    directory = tmp_path_factory.mktemp("passive")
    with zipfile.ZipFile(path) as z:
        z.extractall(directory)
    return path, directory


def test_the_passive_knee_is_its_own_package_too(loop, passive_package):
    """TransfemoralLegLoopPassive.ssp: the passive variant as the default
    system of a package of its own (masters such as Ecos and OMSimulator
    run only an archive's SystemStructure.ssd), the same SSD and sets as
    the variant, valid against the schemas."""
    _, directory = loop
    path, passive = passive_package
    assert (passive / "SystemStructure.ssd").read_bytes() == (directory / "PassiveKnee.ssd").read_bytes()
    with zipfile.ZipFile(path) as z:
        names = sorted(z.namelist())
    assert names == ["SystemStructure.ssd", "resources/GaitPlayback.fmu", "resources/KneeController.fmu",
                     "resources/TransfemoralLeg.fmu", "resources/controller-passive.ssv", "resources/leg-passive.ssv"]
    for name in names[1:]:
        assert (passive / name).read_bytes() == (directory / name).read_bytes(), name
    schema("SystemStructureDescription.xsd").assertValid(etree.parse(str(passive / "SystemStructure.ssd")))


def test_libcosim_and_ecos_run_the_passive_package_as_shipped(loop, passive_package):
    """libcosim applies the passive package's bindings from its default
    SSD; Ecos opens the package by its path (the values through its API, as
    it takes them): both equal the reference loop of the passive knee, and
    its torque is zero throughout."""
    _, directory = loop
    path, passive = passive_package
    values = bound_values(directory, "passive")
    steps = int(round(STOP / STEP))
    got = libcosim_run(passive, "leg", ["theta2"], steps)[:, 0]
    ref = reference_loop(directory, values, steps, clock=lambda k: k * 1_000_000 / 1e9,
                         exchange_in_initialization=True)
    np.testing.assert_allclose(got, ref[:, 0], rtol=0, atol=1e-9)
    assert np.all(ref[:, 2] == 0.0)
    theta2 = ecos_theta2(path, values, steps)
    ref = reference_loop(directory, values, steps, exchange_in_initialization=True)
    np.testing.assert_allclose(theta2, ref[:, 0], rtol=0, atol=1e-9)
