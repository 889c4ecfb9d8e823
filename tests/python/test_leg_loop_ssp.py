"""TransfemoralLegLoop.ssp: GaitPlayback moves the thigh of
TransfemoralLeg, KneeController closes the loop around the plant's knee. The
package validates against the SSP 1.0 schemas, and FMPy's run equals a
reference loop over the same three FMUs written here with FMPy's alignment
(a Jacobi master: every component steps from t with the connector values
exchanged after the step before, zero before the first; a row at t holds
the values after the step from t)."""

import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv
from lxml import etree

from fmu_helpers import Opened
from test_ssp import schema

STEP, STOP = 1e-3, 1.5
THIGH = ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay", "F1", "F2"]


@pytest.fixture(scope="module")
def loop(fmu, tmp_path_factory):
    path = fmu.parent / "TransfemoralLegLoop.ssp"
    directory = tmp_path_factory.mktemp("loop")
    with zipfile.ZipFile(path) as z:
        z.extractall(directory)
    return path, directory


def test_the_loop_is_valid_against_the_ssp_schemas(loop):
    _, directory = loop
    schema("SystemStructureDescription.xsd").assertValid(etree.parse(str(directory / "SystemStructure.ssd")))
    ssv = schema("SystemStructureParameterValues.xsd")
    for name in ["leg", "controller"]:
        ssv.assertValid(etree.parse(str(directory / "resources" / f"{name}.ssv")))
    names = sorted(n for n in zipfile.ZipFile(loop[0]).namelist() if n.endswith(".fmu"))
    assert names == ["resources/GaitPlayback.fmu", "resources/KneeController.fmu", "resources/TransfemoralLeg.fmu"]


def bound_values(directory):
    """The values of the components' parameter bindings, by element (an
    Integer as int, a Real as float)."""
    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    values = {}
    for element in ["leg", "controller"]:
        tree = etree.parse(str(directory / "resources" / f"{element}.ssv"))
        for p in tree.findall(".//ssv:Parameter", ns):
            real, integer = p.find("ssv:Real", ns), p.find("ssv:Integer", ns)
            value = float(real.get("value")) if real is not None else int(integer.get("value"))
            values[f"{element}.{p.get('name')}"] = value
    return values


def reference_loop(directory, values, steps):
    """The Jacobi loop FMPy runs, written out: (θ2, knee angle, torque)
    after each step."""
    units = {name: Opened(directory / "resources" / f"{fmu}.fmu") for name, fmu in
             [("playback", "GaitPlayback"), ("leg", "TransfemoralLeg"), ("controller", "KneeController")]}
    try:
        for name, unit in units.items():
            unit.fmu.setupExperiment(startTime=0.0)
            for key, value in values.items():
                element, variable = key.split(".")
                if element == name:
                    if isinstance(value, int):
                        unit.fmu.setInteger([unit.vr[variable]], [value])
                    else:
                        unit.fmu.setReal([unit.vr[variable]], [float(value)])
            unit.fmu.enterInitializationMode()
            unit.fmu.exitInitializationMode()
        thigh = {n: 0.0 for n in THIGH}
        angle = velocity = load = torque = 0.0
        rows, time = [], 0.0
        for _ in range(steps):
            play, leg, ctl = units["playback"], units["leg"], units["controller"]
            play.fmu.doStep(time, STEP)
            new_thigh = dict(zip(THIGH, play.get(*THIGH)))
            leg.set(**thigh, knee_torque=torque)
            leg.fmu.doStep(time, STEP)
            new_angle, new_velocity, theta2 = leg.get("knee_angle", "knee_velocity", "theta2")
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=load)
            ctl.fmu.doStep(time, STEP)
            new_torque = ctl.get("knee_torque")[0]
            thigh, angle, velocity, load, torque = new_thigh, new_angle, new_velocity, new_thigh["F2"], new_torque
            rows.append((theta2, new_angle, new_torque))
            time += STEP
        return np.array(rows)
    finally:
        for unit in units.values():
            unit.close()


def test_fmpy_runs_the_loop_as_the_reference_loop(loop):
    path, directory = loop
    values = bound_values(directory)
    # FMPy applies a parameter set given to simulate_ssp, not the SSD's
    # bindings: pass them as one set, named element.variable.
    parameter_set = read_ssv(str(directory / "resources" / "leg.ssv"))
    parameter_set.parameters = []
    for element in ["leg", "controller"]:
        for p in read_ssv(str(directory / "resources" / f"{element}.ssv")).parameters:
            p.name = f"{element}.{p.name}"
            parameter_set.parameters.append(p)
    result = simulate_ssp(str(path), stop_time=STOP, step_size=STEP, parameter_set=parameter_set)
    ref = reference_loop(directory, values, len(result))
    np.testing.assert_allclose(result["leg.theta2"], ref[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["leg.knee_angle"], ref[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["controller.knee_torque"], ref[:, 2], rtol=0, atol=1e-9)
    assert result["leg.theta2"][0] != 0.0, "the plant's initial state was bound"
