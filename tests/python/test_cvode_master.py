"""examples/c/cvode_me.c, an FMI 2.0 and 3.0 Model Exchange master on
SUNDIALS' CVODE (Debian's libsundials-dev) that drives the root finding as the
Reference FMUs' fmusim does: the FMU's event indicators as CVODE's root
functions, Event Mode at a root, CVODE reinitialized only where the event
changed the states, so that its next step first checks the indicators
right at the root (cvRcheck2). The free leg let go at θ1 = 0.3, θ2 = −0.7
(the run of fmusim that stopped) hits its stop at 0.223 s, locks at
0.705 s and unlocks at 1.311 s.

Before the unlock's indicator was reported 1e-12 away from its stop, this
master stopped there as fmusim did (rtol = atol = 1e-4, fmusim's
defaults: `cvRcheck2`, "Root found at and very near t = 1.3112"; also at
1e-5 and 1e-6). Now every tolerance runs to the end in both versions (the
same rows), its event times and
angles within the tolerance's reach of the FMU's own Co-Simulation run
(RK4 at 0.5 ms with events located to 1e-12 s)."""

import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import ROOT
from test_c_importer import FMI_HEADERS, compile_c

STOP, INTERVAL = 1.5, 0.01


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    out = tmp_path_factory.mktemp("cvode") / "cvode_me"
    built = compile_c(ROOT / "examples" / "c" / "cvode_me.c", out, [FMI_HEADERS],
                      libraries=["-lsundials_cvode", "-lsundials_nvecserial"])
    assert built.returncode == 0, built.stderr
    return out


@pytest.fixture(scope="module", params=["2", "3"])
def free_leg(fmu, tmp_path_factory, request):
    """The free leg's FMU in FMI 2.0 or 3.0, unzipped."""
    version = request.param
    path = fmu.parent / "TransfemoralFreeLeg.fmu" if version == "2" else fmu.parent / "fmi3" / "TransfemoralFreeLeg.fmu"
    directory = tmp_path_factory.mktemp(f"free-leg-{version}")
    with zipfile.ZipFile(path) as z:
        z.extractall(directory)
    return version, path, directory


@pytest.mark.parametrize("tolerance", [1e-4, 1e-5, 1e-6, 1e-8])
def test_cvode_with_fmusims_root_handling_runs_the_free_leg_through_its_unlock(master, free_leg, tolerance):
    version, path, directory = free_leg
    md = read_model_description(str(directory))
    token = md.guid if version == "2" else md.instantiationToken
    vr = {v.name: v.valueReference for v in md.modelVariables}
    printed = ["theta1", "theta2", "knee_angle"]
    run = subprocess.run([str(master), version, str(directory), "TransfemoralFreeLeg", token, "4", "2", str(STOP),
                          str(INTERVAL), repr(tolerance), repr(tolerance), f"{vr['theta1_start']}=0.3",
                          f"{vr['theta2_start']}=-0.7", "--", *(str(vr[n]) for n in printed)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "CVODE ERROR" not in run.stderr
    rows = np.array([[float(v) for v in line.split(",")] for line in run.stdout.split()])
    assert len(rows) == round(STOP / INTERVAL) + 1
    events = [float(line.split("=")[1]) for line in run.stderr.splitlines() if line.startswith("event at")]
    cs = simulate_fmu(str(path), stop_time=STOP, output_interval=1e-3,
                      start_values={"theta1_start": 0.3, "theta2_start": -0.7},
                      output=["theta1", "theta2", "knee_angle", "knee_mode"])
    changes = cs["time"][1:][np.diff(cs["knee_mode"]) != 0]
    # The impact at 0.223 s leaves the knee free; it locks at 0.705 s and
    # unlocks at 1.311 s.
    assert len(changes) == 2 and abs(changes[-1] - 1.311) < 2e-3, changes
    # Each change of the mode is one of CVODE's roots, as near as the
    # tolerance locates it (CVODE's path moves by about 10 × tolerance s).
    reach = max(2e-3, 30 * tolerance)
    for change in changes:
        assert min(abs(np.array(events) - change)) <= reach + 1e-3, (change, events)
    # The angles: within 2e-3 rad (CVODE at 1e-6 ends 1.4e-3 rad off in
    # the knee's flexion after the unlock, at 1e-8 within 1e-3), or 100 ×
    # the tolerance where that is more.
    grid = np.round(cs["time"] / INTERVAL).astype(int)
    on_grid = np.isclose(cs["time"], grid * INTERVAL, atol=1e-9)
    for k, name in enumerate(printed, start=1):
        reference = cs[name][on_grid]
        np.testing.assert_allclose(rows[:, k], reference, rtol=0, atol=max(2e-3, 100 * tolerance), err_msg=f"{name} at {tolerance}")
