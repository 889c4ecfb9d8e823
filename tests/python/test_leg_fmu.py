"""TransfemoralLeg.fmu, the leg as a plant, in FMPy: its model description
(states, derivatives, event indicators, no feedthrough from the knee torque
to the states), FMPy's default runs in both interfaces, and the shank's
motion against an independent reference: docs/model.md's second row of the
equations of motion solved for the shank's acceleration in numpy and
integrated by SciPy's DOP853 with the impact on the extension stop as an
event (the knee's relative velocity times −e)."""

from ctypes import c_double

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from fmu_helpers import Opened

# The knee FMU's default segments (docs/model.md, the paper's Table 1).
P = dict(m2=3.46, r2=0.2576, I2=0.108, L1=0.314, g=9.81)


@pytest.fixture(scope="module")
def leg(fmu):
    return fmu.parent / "TransfemoralLeg.fmu"


def thigh(t):
    """A thigh swinging ±0.3 rad at 1 Hz: θ1, ω1, α1 and the jerk."""
    w = 2 * np.pi
    return 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t), -0.3 * w**2 * np.sin(w * t), -0.3 * w**3 * np.cos(w * t)


def shank_acceleration(t, theta2, omega2, beta2, stiffness, rest, thigh_of):
    """docs/model.md's τ2 row solved for α2, with the knee's spring and the
    paper's damper β2 ω2; no hip acceleration, no force."""
    theta1, omega1, alpha1, _ = thigh_of(t)
    d = theta1 - theta2
    j = P["I2"] + P["m2"] * P["r2"] ** 2
    c = P["m2"] * P["L1"] * P["r2"]
    tau2 = stiffness * (d - rest)
    return (tau2 - c * np.cos(d) * alpha1 + c * np.sin(d) * omega1**2
            - P["m2"] * P["g"] * P["r2"] * np.sin(theta2) - beta2 * omega2) / j


def reference(times, theta2_0, beta2=0.0, stiffness=0.0, rest=0.0, restitution=0.0, thigh_of=thigh):
    """θ2 and ω2 at `times`, impacts on the extension stop (θ2 = θ1) as
    events, each rebound at −e times the knee's relative velocity."""
    f = lambda t, x: [x[1], shank_acceleration(t, x[0], x[1], beta2, stiffness, rest, thigh_of)]  # noqa: E731
    stop = lambda t, x: thigh_of(t)[0] - x[0]  # noqa: E731 (the knee flexion)
    stop.terminal, stop.direction = True, -1
    t0, x, out = times[0], [theta2_0, 0.0], []
    impacts = []
    while True:
        sol = solve_ivp(f, (t0, times[-1]), x, method="DOP853", rtol=1e-12, atol=1e-12, events=stop,
                        dense_output=True)
        end = sol.t[-1]
        out.extend(sol.sol(t) for t in times if t0 <= t <= end and len(out) < len(times))
        if sol.status != 1:
            break
        theta1, omega1, _, _ = thigh_of(end)
        rate = omega1 - sol.y[1, -1]
        impacts.append(end)
        t0, x = end, [theta1, omega1 + restitution * rate]
        out = out[: np.searchsorted(times, end, side="right")]
    return np.array(out), impacts


def co_simulate(leg, h, stop, start, with_jerk=True, steps=None, thigh_of=thigh, **parameters):
    """FMPy's Co-Simulation interface at communication step h (or the
    given step sizes), the thigh's θ1, ω1, α1 set at each communication
    point and, with_jerk, α1's derivative: (times, θ2, ω2, knee_mode)."""
    f = Opened(leg)
    try:
        f.init(parameters=dict(theta2_start=start, **parameters))
        t, rows = 0.0, [[0.0, start, 0.0, 1]]
        sizes = steps if steps is not None else [h] * int(round(stop / h))
        for size in sizes:
            theta1, omega1, alpha1, jerk = thigh_of(t)
            f.set(theta1=theta1, omega1=omega1, alpha1=alpha1)
            if with_jerk:
                f.fmu.setRealInputDerivatives([f.vr["alpha1"]], [1], [jerk])
            f.fmu.doStep(t, size)
            t += size
            rows.append([t, *f.get("theta2", "omega2"), f.fmu.getInteger([f.vr["knee_mode"]])[0]])
        return np.array(rows).T
    finally:
        f.close()


def test_the_model_description_declares_the_states_and_no_feedthrough_from_the_torque(leg):
    assert validate_fmu(str(leg)) == []
    md = read_model_description(leg)
    assert md.numberOfEventIndicators == 2
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == [
        ("omega2", "theta2"), ("alpha2", "omega2")]
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    for output in ["theta2", "omega2", "knee_angle", "knee_velocity", "knee_mode"]:
        assert "knee_torque" not in deps[output], (output, deps[output])
    assert "knee_torque" in deps["alpha2"]


def test_a_thigh_driven_swing_matches_the_reference_in_co_simulation(leg):
    """A damped, sprung knee under a swinging thigh, no stop reached. Over
    a step the inputs follow α1 and its derivative (the thigh's cubic), an
    O(h²) path of the sinusoid's acceleration: second order in the
    communication step, against first order with α1 held."""
    knee = dict(beta2=1.0, stiffness=30.0, rest_flexion=0.6)
    errors = {}
    for h in [0.01, 0.005, 0.001]:
        for with_jerk in [True, False]:
            t, theta2, omega2, mode = co_simulate(leg, h, 2.0, -0.4, with_jerk=with_jerk, **knee)
            ref, impacts = reference(t, -0.4, beta2=1.0, stiffness=30.0, rest=0.6)
            assert not impacts and set(mode) == {1}
            errors[h, with_jerk] = np.abs(theta2 - ref[:, 0]).max()
    assert errors[0.001, True] < 2e-6, errors
    assert 3.5 < errors[0.01, True] / errors[0.005, True] < 4.5, errors
    assert 1.8 < errors[0.01, False] / errors[0.005, False] < 2.2, errors
    assert errors[0.01, False] > 10 * errors[0.01, True], errors


def turning(t):
    """A thigh turning forward at 0.2 rad/s (α1 = 0: the input path is
    exact)."""
    return 0.2 * t, 0.2, 0.0, 0.0


def test_impacts_are_located_inside_the_communication_step(leg):
    """A free, undamped shank falling onto the extension stop from 0.5 rad
    of flexion under a turning thigh; restitution 0.5. The motion after
    the impact depends on its time: the reference's to 1e-9 rad at
    communication steps of 1, 20 and 100 ms (a 1 ms late impact would be
    about 1e-3 rad off)."""
    for h in [0.001, 0.02, 0.1]:
        t, theta2, omega2, mode = co_simulate(leg, h, 1.5, -0.5, thigh_of=turning, beta2=0.0, restitution=0.5)
        ref, impacts = reference(t, -0.5, restitution=0.5, thigh_of=turning)
        assert len(impacts) == 1, impacts
        assert np.abs(theta2 - ref[:, 0]).max() < 1e-9, (h, np.abs(theta2 - ref[:, 0]).max())
        assert np.abs(omega2 - ref[:, 1]).max() < 1e-8, (h, np.abs(omega2 - ref[:, 1]).max())


def test_fmpy_defaults_run_both_interfaces_with_the_events(leg):
    """simulate_fmu as users call it (Co-Simulation is FMPy's default when
    both are there; Model Exchange with CVode), the thigh still."""
    start = {"theta2_start": -0.3, "beta2": 0.0, "restitution": 0.5}
    still = lambda t: (0.0, 0.0, 0.0, 0.0)  # noqa: E731
    cs = simulate_fmu(leg, start_values=start, stop_time=1.0, output=["theta2", "knee_mode"])
    me = simulate_fmu(leg, fmi_type="ModelExchange", start_values=start, stop_time=1.0,
                      output=["theta2", "knee_mode"])
    for result, tolerance in [(cs, 1e-8), (me, 1e-4)]:
        ref, impacts = reference(result["time"], -0.3, restitution=0.5, thigh_of=still)
        assert len(impacts) >= 2
        assert np.abs(result["theta2"] - ref[:, 0]).max() < tolerance
    plastic = simulate_fmu(leg, fmi_type="ModelExchange", start_values={"theta2_start": -0.3}, stop_time=1.0,
                           output=["theta2", "knee_mode"])
    assert plastic["knee_mode"][-1] == 2 and plastic["theta2"][-1] == 0.0


def test_variable_steps_and_fmu_states(leg):
    """Uneven communication steps give the fixed step's motion; a state
    taken, stepped past and set again (also serialized) repeats the run."""
    uneven = [0.003, 0.011, 0.0005, 0.0355] * 20
    t, theta2, *_ = co_simulate(leg, None, None, -0.5, steps=uneven, thigh_of=turning, beta2=0.0,
                                restitution=0.5)
    ref, _ = reference(t, -0.5, restitution=0.5, thigh_of=turning)
    assert np.abs(theta2 - ref[:, 0]).max() < 1e-8
    f = Opened(leg)
    try:
        f.init(parameters={"theta2_start": -0.5, "beta2": 0.0, "restitution": 0.5})
        for k in range(30):
            f.fmu.doStep(k * 0.01, 0.01)
        saved = f.fmu.getFMUstate()
        serialized = f.fmu.serializeFMUstate(saved)
        run = lambda: [f.fmu.doStep(0.3 + k * 0.01, 0.01) or f.get("theta2", "omega2") for k in range(40)]  # noqa: E731
        first = run()
        f.fmu.setFMUstate(saved)
        assert run() == first
        f.fmu.setFMUstate(f.fmu.deSerializeFMUstate(serialized))
        assert run() == first
        f.fmu.freeFMUstate(saved)
    finally:
        f.close()


def test_a_knee_started_beyond_its_stop_is_refused_with_what_to_set(leg):
    f = Opened(leg)
    try:
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
        f.set(theta2_start=0.2)
        status, _ = f.status_of(f.fmu.exitInitializationMode)
        assert status == 3  # fmi2Error
        message = f.last_message()
        assert "theta2_start = 0.2 rad" in message and "beyond its stops" in message and "set theta2_start" in message
        f.set(theta2_start=-0.2)
        f.fmu.exitInitializationMode()
        f.fmu.doStep(0.0, 0.01)
    finally:
        f.close()


def shank_energy(theta2, omega2):
    """The shank's energy under a still thigh, J: ½ (I2 + m2 r2²) ω2² and
    m2 g r2 (1 − cos θ2)."""
    j = P["I2"] + P["m2"] * P["r2"] ** 2
    return 0.5 * j * omega2**2 + P["m2"] * P["g"] * P["r2"] * (1 - np.cos(theta2))


def test_energy_is_kept_without_damping_in_both_interfaces(leg, capfd):
    """The thigh still at 0.6 rad, the shank let go at −0.4 rad (1 rad of
    flexion; it swings to 0.2 rad without reaching a stop), no damper, no
    torque, no force, 5 s: the relative drift of the energy ≤ 1e-9 in
    Co-Simulation at a 10 µs substep. In Model Exchange with FMPy's CVode
    the drift is the integrator's truncation error and falls with its
    tolerance: 1.7e-6, 1.08e-7 and 1.8e-8 at rtol 1e-9, 1e-10 and 1e-11
    (the derivatives are Pinocchio's to 1e-9 rad/s²,
    test_plant_pinocchio.py). The issue's 1e-7 at rtol 1e-10 is 8 % under
    what CVode's BDF gives there: this test holds 2e-7 at 1e-10, 1e-7 at
    1e-11, and the fall between them. FMPy prints no error line."""
    start = {"theta1": 0.6, "theta2_start": -0.4, "beta2": 0.0}
    e0 = shank_energy(-0.4, 0.0)
    cs = simulate_fmu(leg, start_values=dict(start, max_substep=1e-5), stop_time=5.0, output_interval=0.01,
                      output=["theta2", "omega2", "knee_mode"])
    me = {rtol: simulate_fmu(leg, fmi_type="ModelExchange", start_values=start, stop_time=5.0,
                             relative_tolerance=rtol, output_interval=0.01, output=["theta2", "omega2", "knee_mode"])
          for rtol in [1e-10, 1e-11]}
    drifts = {}
    for name, result, bound in [("cs", cs, 1e-9), (1e-10, me[1e-10], 2e-7), (1e-11, me[1e-11], 1e-7)]:
        assert set(result["knee_mode"]) == {1}
        drifts[name] = np.abs(shank_energy(result["theta2"], result["omega2"]) / e0 - 1).max()
        assert drifts[name] <= bound, (name, drifts[name], bound)
    assert drifts[1e-11] < drifts[1e-10] / 3, drifts
    out, err = capfd.readouterr()
    assert "rror" not in out + err, out + err


def test_the_knee_fmus_torque_drives_the_plant_through_winters_swing(leg, knee, winter_kinematics, tmp_path):
    """The round trip: the knee torque the inverse model computes from
    Winter's record (`knee evaluate`, β2 = 0.3, no force in swing), fed with
    the record's thigh motion to the plant (β2 = 0.3, Co-Simulation at the
    record's step, each input with the first derivative of its cubic
    spline), gives back the recorded knee angle from toe-off (frame 61) to
    heel strike (frame 93) within 0.1° (measured 0.070°, RMSE 0.047°;
    with the inputs held, 2.7°)."""
    from scipy.interpolate import CubicSpline
    from conftest import read_csv, run
    path, w = winter_kinematics
    evaluated = tmp_path / "evaluated.csv"
    run(knee, "evaluate", path, "--beta2", "0.3", "-o", evaluated)
    tau = read_csv(evaluated)["tau2"]
    t = w["time"]
    knee_angle = w["theta1"] - w["theta2"]
    splines = {c: CubicSpline(t, w[c]) for c in ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay"]}
    splines["knee_torque"] = CubicSpline(t, tau)
    toe_off, heel_strike = 60, 92
    f = Opened(leg)
    try:
        f.init(start=t[toe_off], parameters=dict(theta1=w["theta1"][toe_off], theta2_start=w["theta2"][toe_off],
                                                omega2_start=w["omega2"][toe_off], beta2=0.3))
        got = [knee_angle[toe_off]]
        driven = ["alpha1", "hip_ax", "hip_ay", "knee_torque"]
        for k in range(toe_off, heel_strike):
            f.set(**{c: float(s(t[k])) for c, s in splines.items()})
            f.fmu.setRealInputDerivatives([f.vr[c] for c in driven], [1] * 4,
                                          [float(splines[c](t[k], 1)) for c in driven])
            f.fmu.doStep(t[k], t[k + 1] - t[k])
            got.append(f.get("knee_angle")[0])
    finally:
        f.close()
    error = np.degrees(np.abs(np.array(got) - knee_angle[toe_off:heel_strike + 1]))
    assert error.max() <= 0.1, error.max()


def test_the_knee_impact_time_in_model_exchange_with_cvode(leg):
    """The thigh still at 0.3 rad, the shank let go at 60° of knee flexion
    onto a plastic stop: FMPy's CVode (rtol 1e-10) locates the impact (the
    event, a result row twice at one time) within 1e-8 s of SciPy's event
    on its dense output (DOP853, rtol 1e-12). The knee does not stay
    locked: with the thigh forward, gravity pulls the shank back into
    flexion, so the stop would have to pull (knee_mode stays 1).

    In Co-Simulation at 10 ms steps the impact falls inside a step; the
    motion after it depends on its time (a shift δ moves the shank by about
    ω2 δ), and follows SciPy's within 1e-9 rad: at the fastest sample after
    the impact that bounds the located time to within 1e-8 s."""
    still = lambda t: (0.3, 0.0, 0.0, 0.0)  # noqa: E731
    start = 0.3 - np.radians(60)
    _, impacts = reference(np.array([0.0, 1.0]), start, beta2=0.3, thigh_of=still)
    t, theta2, omega2, mode = co_simulate(leg, 0.01, 1.0, start, with_jerk=False, thigh_of=still)
    ref, cs_impacts = reference(t, start, beta2=0.3, thigh_of=still)
    assert abs(cs_impacts[0] - impacts[0]) < 1e-12 and set(mode) == {1}
    after = t > impacts[0]
    error = np.abs(theta2 - ref[:, 0])[after]
    assert error.max() < 1e-9, error.max()
    fastest = np.argmax(np.abs(ref[after, 1]))
    assert error[fastest] / abs(ref[after, 1][fastest]) < 1e-8
    r = simulate_fmu(leg, fmi_type="ModelExchange", start_values={"theta1": 0.3, "theta2_start": start},
                     relative_tolerance=1e-10, stop_time=1.0, output=["knee_mode", "omega2"])
    events = r["time"][1:][np.diff(r["time"]) == 0]
    assert len(events) >= 1 and abs(events[0] - impacts[0]) < 1e-8, (events, impacts)
    after = np.argmax(r["time"] == events[0]) + 1
    assert r["omega2"][after] == 0.0 and set(r["knee_mode"]) == {1}


def whole_record_round_trip(leg, knee, w, tmp_path, refine, extension_stop):
    """Winter's whole record through both FMUs: the record's θ1, θ2 and
    hip accelerations as cubic splines (through every sample), the knee
    FMU's torque (`knee evaluate`, β2 = 0.3) from the splines' values and
    their own first and second derivatives at `refine` points per frame
    interval, fed to the plant in Co-Simulation (the thigh with its
    spline's jerk, the torque and the hip accelerations linear between the
    points): the knee angle at the record's frames, and the knee modes."""
    from scipy.interpolate import CubicSpline
    from conftest import read_csv, run
    t = w["time"]
    spline = {c: CubicSpline(t, w[c]) for c in ["theta1", "theta2", "hip_ax", "hip_ay"]}
    fine = np.linspace(t[0], t[-1], (len(t) - 1) * refine + 1)
    cols = {"time": fine}
    for segment in ["1", "2"]:
        s = spline["theta" + segment]
        cols["theta" + segment], cols["omega" + segment], cols["alpha" + segment] = s(fine), s(fine, 1), s(fine, 2)
    cols["hip_ax"], cols["hip_ay"] = spline["hip_ax"](fine), spline["hip_ay"](fine)
    kinematics = tmp_path / f"spline{refine}.csv"
    names = ["time", "theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay"]
    kinematics.write_text(",".join(names) + "\n" + "".join(
        ",".join(repr(float(cols[c][i])) for c in names) + "\n" for i in range(len(fine))))
    evaluated = tmp_path / f"evaluated{refine}.csv"
    run(knee, "evaluate", kinematics, "--beta2", "0.3", "-o", evaluated)
    tau = read_csv(evaluated)["tau2"]
    jerk = spline["theta1"](fine, 3)
    f = Opened(leg)
    try:
        f.init(start=fine[0], parameters=dict(theta1=cols["theta1"][0], theta2_start=cols["theta2"][0],
                                              omega2_start=cols["omega2"][0], beta2=0.3,
                                              extension_stop=extension_stop))
        got, modes = [cols["theta1"][0] - cols["theta2"][0]], set()
        driven = ["alpha1", "hip_ax", "hip_ay", "knee_torque"]
        for k in range(len(fine) - 1):
            h = fine[k + 1] - fine[k]
            f.set(theta1=cols["theta1"][k], omega1=cols["omega1"][k], alpha1=cols["alpha1"][k],
                  hip_ax=cols["hip_ax"][k], hip_ay=cols["hip_ay"][k], knee_torque=tau[k])
            slopes = [jerk[k]] + [(v[k + 1] - v[k]) / h for v in (cols["hip_ax"], cols["hip_ay"], tau)]
            f.fmu.setRealInputDerivatives([f.vr[c] for c in driven], [1] * 4, [float(v) for v in slopes])
            f.fmu.doStep(fine[k], h)
            got.append(f.get("knee_angle")[0])
            modes.add(f.fmu.getInteger([f.vr["knee_mode"]])[0])
    finally:
        f.close()
    return np.array(got)[::refine], modes


def test_the_whole_record_round_trip_returns_winters_knee_angle(leg, knee, winter_kinematics, tmp_path):
    """The whole record (stance and swing, 106 frames): the knee angle comes
    back within 0.1° (measured 0.059°, RMSE 0.031°, at the record's own
    step; the issue asks 1.5°) with the extension stop at −0.1 rad, below
    the record's −0.96° of hyperextension; the error is the torque's linear
    interpolation between the points, so it falls with their spacing
    squared (measured 0.0037° at four points per frame). With the stop at
    full extension (the default) the knee stops where the record
    hyperextends (the stop holds it at 0) and the round trip cannot
    return it."""
    _, w = winter_kinematics
    recorded = w["theta1"] - w["theta2"]
    errors = {}
    for refine in [1, 4]:
        got, modes = whole_record_round_trip(leg, knee, w, tmp_path, refine, extension_stop=-0.1)
        assert modes == {1}
        errors[refine] = np.degrees(np.abs(got - recorded)).max()
    assert errors[1] <= 0.1, errors
    assert errors[4] <= errors[1] / 10, errors
    stopped, _ = whole_record_round_trip(leg, knee, w, tmp_path, 1, extension_stop=0.0)
    assert stopped.min() >= -1e-9
    assert np.degrees(np.abs(stopped - recorded)).max() >= 0.9


def test_a_thigh_that_moves_against_its_rate_chatters_and_is_refused_not_hung(leg):
    """Model Exchange with an inconsistent thigh: theta1 falls at 1 rad/s
    while omega1 says it rises at 1 rad/s (a master interpolating each
    input on its own does so, less). The knee, on its extension stop, reads
    as leaving, and the master's θ1 brings it past the stop after every
    event. Before the guard FMPy's CVode took an event every 5e-10 s
    without end (a hang); now the 1001st event within 1 µs of the one
    before is refused with where, why and what to pass, the states as they
    were, and the instance resets."""
    f = Opened(leg, kind="ModelExchange")
    try:
        f.init(parameters={"theta2_start": 0.0})
        f.set(theta1=0.0, omega1=1.0, alpha1=0.0)
        assert f.fmu.newDiscreteStates()[1] is False  # no further event iteration
        f.fmu.enterContinuousTimeMode()
        t, dt = 0.0, 1e-11
        x, dx, z = (c_double * 2)(), (c_double * 2)(), (c_double * 2)()
        for events in range(2000):
            t += dt
            f.fmu.setTime(t)
            f.set(theta1=-t)
            f.fmu.getContinuousStates(x, 2)
            f.fmu.getDerivatives(dx, 2)
            f.fmu.setContinuousStates((c_double * 2)(*(a + dt * b for a, b in zip(x, dx))), 2)
            f.fmu.getEventIndicators(z, 2)
            if z[0] > 0:
                continue
            f.fmu.enterEventMode()
            f.fmu.getContinuousStates(x, 2)
            before = list(x)
            try:
                f.fmu.newDiscreteStates()
            except Exception:
                break
            f.fmu.enterContinuousTimeMode()
        else:
            pytest.fail("no refusal in 2000 events")
        # The event iteration after initialization, at t = 0, is the first
        # of the run: this loop's 1000th event is the one refused.
        assert events == 999
        message = f.last_message()
        assert "fmi2NewDiscreteStates: 1000 events" in message and "chatters on its extension stop" in message
        assert "pass omega1 and alpha1 as the rates of theta1" in message and "Co-Simulation" in message
        f.fmu.getContinuousStates(x, 2)
        assert list(x) == before
        f.fmu.reset()
        f.init(parameters={"theta2_start": 0.0})
    finally:
        f.close()
