"""TransfemoralFreeLeg.fmu, the leg as a plant with both segments free, in
FMPy: its model description (four states, no feedthrough from the torques
to the states), energy kept without damping in both interfaces, and the
motion and the knee's impacts against an independent reference: docs/model.md's
equations of motion (eq. 17) solved for both accelerations in numpy and
integrated by SciPy's DOP853, each impact on the extension stop an impulse
along the knee found from its own three equations (M Δω = [Λ, −Λ], the
knee's relative velocity times −e after it)."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from fmu_helpers import Opened


@pytest.fixture(scope="module")
def free_leg(fmu):
    return fmu.parent / "TransfemoralFreeLeg.fmu"


@pytest.fixture(scope="module")
def p(free_leg):
    """The FMU's default segments, from its model description."""
    md = read_model_description(free_leg)
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}


def mass_matrix(p, theta1, theta2):
    c = p["m2"] * p["L1"] * p["r2"] * np.cos(theta1 - theta2)
    return np.array([[p["I1"] + p["m1"] * p["r1"] ** 2 + p["m2"] * p["L1"] ** 2, c],
                     [c, p["I2"] + p["m2"] * p["r2"] ** 2]])


def accelerations(p, x, hip_torque=0.0, knee_torque=0.0, beta1=0.0, beta2=0.0):
    """docs/model.md's τ = M α + C + G + fm solved for α (the hip still, no
    force; the paper's damper), τ = [τ_hip − τ_knee, τ_knee]."""
    theta1, theta2, omega1, omega2 = x
    s = p["m2"] * p["L1"] * p["r2"] * np.sin(theta1 - theta2)
    bias = np.array([s * omega2**2 + (p["m1"] * p["r1"] + p["m2"] * p["L1"]) * p["g"] * np.sin(theta1)
                     + beta1 * omega1,
                     -s * omega1**2 + p["m2"] * p["r2"] * p["g"] * np.sin(theta2) + beta2 * omega2])
    tau = np.array([hip_torque - knee_torque, knee_torque])
    return np.linalg.solve(mass_matrix(p, theta1, theta2), tau - bias)


def energy(p, x):
    """½ ωᵀ M ω and the potential of the heights by hand (zero hanging)."""
    theta1, theta2, omega1, omega2 = x
    w = np.array([omega1, omega2])
    heights = (p["m1"] * p["r1"] * (1 - np.cos(theta1))
               + p["m2"] * (p["L1"] * (1 - np.cos(theta1)) + p["r2"] * (1 - np.cos(theta2))))
    return 0.5 * w @ mass_matrix(p, theta1, theta2) @ w + p["g"] * heights


def impact(p, x, e):
    """The velocities after an impact of restitution e: M (ω⁺ − ω⁻) =
    [Λ, −Λ] and ω1⁺ − ω2⁺ = −e (ω1⁻ − ω2⁻), three equations in ω1⁺, ω2⁺, Λ."""
    theta1, theta2, omega1, omega2 = x
    m = mass_matrix(p, theta1, theta2)
    a = np.array([[m[0, 0], m[0, 1], -1.0], [m[1, 0], m[1, 1], 1.0], [1.0, -1.0, 0.0]])
    b = np.array([m[0] @ [omega1, omega2], m[1] @ [omega1, omega2], -e * (omega1 - omega2)])
    w1, w2, _ = np.linalg.solve(a, b)
    return [theta1, theta2, w1, w2]


def locked_reaction(p, x):
    """The extension stop's reaction on the shank λ of a locked knee (the
    leg one body, no torque): the rows of M α + C + G = τ summed with
    α1 = α2 = α give α; the shank's row gives λ = (M21 + M22) α + b2."""
    theta1, theta2, omega1, omega2 = x
    m = mass_matrix(p, theta1, theta2)
    s = p["m2"] * p["L1"] * p["r2"] * np.sin(theta1 - theta2)
    bias = np.array([s * omega2**2 + (p["m1"] * p["r1"] + p["m2"] * p["L1"]) * p["g"] * np.sin(theta1),
                     -s * omega1**2 + p["m2"] * p["r2"] * p["g"] * np.sin(theta2)])
    alpha = -bias.sum() / m.sum()
    return (m[1, 0] + m[1, 1]) * alpha + bias[1]


def reference(p, times, x0, e=0.0, impacts=1, lock_rate=0.0, max_step=np.inf, **drive):
    """The states at `times` up to the impact after `impacts` impacts on
    the extension stop (θ1 = θ2, the knee extending), each an event
    followed by the impulse, or up to the first impact whose rebound is
    slower than `lock_rate` (rad/s: where the FMU locks); (states, impact
    times). SciPy's event test sees a sign change between its steps: a
    rebound that returns within one step needs `max_step` below its
    flight. The reference has no lock itself (after a plastic impact the
    knee may lock, which the FMU's tests of the thigh-prescribed leg
    check)."""
    f = lambda t, x: [x[2], x[3], *accelerations(p, x, **drive)]  # noqa: E731
    stop = lambda t, x: x[0] - x[1]  # noqa: E731 (the knee flexion)
    stop.terminal, stop.direction = True, -1
    t0, x, out, found = times[0], list(x0), [], []
    while True:
        sol = solve_ivp(f, (t0, times[-1]), x, method="DOP853", rtol=1e-12, atol=1e-12, events=stop,
                        dense_output=True, max_step=max_step)
        end = sol.t[-1]
        out.extend(sol.sol(t) for t in times if t0 < t <= end or (t == t0 and not out))
        if sol.status != 1:
            break
        found.append(end)
        if len(found) > impacts:
            break
        t0, x = end, impact(p, sol.y[:, -1], e)
        if abs(x[2] - x[3]) < lock_rate:
            break
    return np.array(out), found


def co_simulate(free_leg, h, stop, start, hip_torque=None, **parameters):
    """FMPy's Co-Simulation interface at communication step h, the hip
    torque set at each communication point: (times, states, knee_mode)."""
    f = Opened(free_leg)
    try:
        f.init(parameters=dict(zip(["theta1_start", "theta2_start", "omega1_start", "omega2_start"], start),
                               **parameters))
        t, rows, modes = 0.0, [list(start)], [1]
        for _ in range(int(round(stop / h))):
            if hip_torque is not None:
                f.set(hip_torque=hip_torque(t))
            f.fmu.doStep(t, h)
            t += h
            rows.append(f.get("theta1", "theta2", "omega1", "omega2"))
            modes.append(f.fmu.getInteger([f.vr["knee_mode"]])[0])
        return np.arange(len(rows)) * h, np.array(rows), np.array(modes)
    finally:
        f.close()


def test_the_model_description_declares_four_states_and_no_feedthrough_from_the_torques(free_leg):
    assert validate_fmu(str(free_leg)) == []
    md = read_model_description(free_leg)
    assert md.numberOfEventIndicators == 2
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == [
        ("omega1", "theta1"), ("omega2", "theta2"), ("alpha1", "omega1"), ("alpha2", "omega2")]
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    for output in ["theta1", "theta2", "omega1", "omega2", "knee_angle", "knee_velocity", "knee_mode"]:
        for torque in ["knee_torque", "hip_torque"]:
            assert torque not in deps[output], (output, deps[output])
    assert {"knee_torque", "hip_torque"} <= set(deps["alpha1"]) & set(deps["alpha2"])


def test_energy_is_kept_without_damping_in_both_interfaces(free_leg, p, capfd):
    """The issue's check: no damper (β1 = β2 = 0), no torque, no force, the
    hip fixed, 5 s from (θ1, θ2) = (0.6, −0.4) rad at rest: the relative
    drift of the energy ≤ 1e-9 in Co-Simulation at a 10 µs substep and
    ≤ 1e-7 in Model Exchange with FMPy's CVode at rtol 1e-10 (measured
    9.6e-14 and 2.0e-8). The double pendulum swings onto the extension
    stop: with restitution 1 each impact's impulse keeps the kinetic
    energy (with 0 it would lose the knee's relative motion), so the
    impacts are in the check too. FMPy prints no error line."""
    start = {"theta1_start": 0.6, "theta2_start": -0.4, "beta1": 0.0, "beta2": 0.0, "restitution": 1.0}
    names = ["theta1", "theta2", "omega1", "omega2"]
    cs = simulate_fmu(free_leg, start_values=dict(start, max_substep=1e-5), stop_time=5.0, output_interval=0.01,
                      output=names + ["knee_mode"])
    me = simulate_fmu(free_leg, fmi_type="ModelExchange", start_values=start, stop_time=5.0,
                      relative_tolerance=1e-10, output_interval=0.01, output=names + ["knee_mode"])
    e0 = energy(p, [0.6, -0.4, 0.0, 0.0])
    for result, bound in [(cs, 1e-9), (me, 1e-7)]:
        assert set(result["knee_mode"]) == {1}
        drift = max(abs(energy(p, [r[n] for n in names]) / e0 - 1) for r in result)
        assert drift <= bound, (drift, bound)
        assert np.abs(result["omega1"]).max() > 1.0  # it moved
    assert (np.diff(me["time"]) == 0).sum() >= 2  # events: impacts on the stop
    out, err = capfd.readouterr()
    assert "rror" not in out + err, out + err


def test_a_driven_swing_matches_the_reference_in_co_simulation(free_leg, p):
    """A hip torque held over each 1 ms step (the reference holds it too)
    swings the damped leg, its knee on a spring (30 N·m/rad about 0.6
    rad), without reaching a stop: both segments within 1e-9 rad of the
    reference."""
    h = 0.001
    torque = lambda t: 15.0 * np.sin(2 * np.pi * np.floor(t / h + 1e-9) * h)  # noqa: E731
    t, states, modes = co_simulate(free_leg, h, 1.0, (0.0, -0.3, 0.0, 0.0), hip_torque=torque,
                                   beta1=0.2, beta2=0.5, stiffness=30.0, rest_flexion=0.6, max_substep=1e-4)
    assert set(modes) == {1}
    f = lambda s, x: [x[2], x[3], *accelerations(p, x, hip_torque=torque(s), knee_torque=30.0 * (x[0] - x[1] - 0.6),  # noqa: E731
                                                 beta1=0.2, beta2=0.5)]
    x, ref = [0.0, -0.3, 0.0, 0.0], [[0.0, -0.3, 0.0, 0.0]]
    for k in range(len(t) - 1):
        sol = solve_ivp(f, (t[k], t[k + 1]), x, method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        ref.append(x)
    assert np.abs(states[:, :2] - np.array(ref)[:, :2]).max() < 1e-9


@pytest.mark.parametrize("restitution", [0.0, 0.5])
def test_impacts_are_located_and_keep_the_angular_momentum(free_leg, p, restitution):
    """The leg let go at rest with the thigh at 0.3 rad and the knee at 60°
    of flexion: the shank swings onto the extension stop. Co-Simulation at
    10 ms steps follows the reference up to the impact, and with rebounds
    through it to the next (the motion after it depends on its time: a
    1 ms late impact is about 1e-3 rad off);
    Model Exchange with CVode (rtol 1e-10) locates it within 1e-8 s of
    SciPy's event, and the velocities just after it are the impulse's
    (angular momentum about the hip kept, the knee's relative velocity
    times −e). Plastic, the knee locks if the stop's reaction holds it
    there (λ ≤ 0, docs/model.md's shank row with α1 = α2 from the summed rows)."""
    x0 = (0.3, 0.3 - np.radians(60), 0.0, 0.0)
    t, states, modes = co_simulate(free_leg, 0.01, 1.0, x0, beta2=0.0, beta1=0.0, restitution=restitution)
    # Plastic: up to the impact; with rebounds, through the first impact
    # up to the second.
    ref, impacts = reference(p, t, x0, e=restitution, impacts=0 if restitution == 0.0 else 1)
    assert len(impacts) >= 1 and len(ref) > 10
    error = np.abs(states[: len(ref), :2] - ref[:, :2]).max()
    assert error < 1e-9, error
    me = simulate_fmu(free_leg, fmi_type="ModelExchange", relative_tolerance=1e-10, stop_time=1.0,
                      start_values={"theta1_start": x0[0], "theta2_start": x0[1], "beta1": 0.0, "beta2": 0.0,
                                    "restitution": restitution},
                      output=["theta1", "theta2", "omega1", "omega2", "knee_mode"])
    events = me["time"][1:][np.diff(me["time"]) == 0]
    assert len(events) >= 1 and abs(events[0] - impacts[0]) < 1e-8, (events, impacts)
    at = np.argmax(me["time"] == events[0])
    before = [me[n][at] for n in ["theta1", "theta2", "omega1", "omega2"]]
    after = [me[n][at + 1] for n in ["omega1", "omega2"]]
    assert np.allclose(after, impact(p, before, restitution)[2:], rtol=0, atol=1e-9), (after, before)
    if restitution == 0.0:
        assert after[0] == after[1]
        assert me["knee_mode"][at + 1] == (2 if locked_reaction(p, [*before[:2], *after]) <= 0 else 1)


def test_a_rebound_train_keeps_every_contact_at_the_default_substep(free_leg, p):
    """Restitution 0.3 and the paper's damper (beta2 = 0.3), the leg let go
    with the thigh vertical and the knee at 0.7 rad of flexion: the rebounds
    shrink until one is slower than the
    lock rate (1e-3 rad/s, docs/leg.md). Late in the train a rebound leaves
    the stop and comes back within one 0.5 ms substep; Co-Simulation at
    FMPy's 1 ms steps and the default substep must see each return. Against
    SciPy's reference through every impact up to that one: the same states
    to 1e-7 rad, the free knee never past its stop, and the knee locked from
    the first communication point after the reference's last impact (before
    the fix: 273 of 3000 points past the stop, the lock 0.27 s late)."""
    x0 = (0.0, -0.7, 0.0, 0.0)
    h = 1e-3
    t, states, modes = co_simulate(free_leg, h, 1.5, x0, beta2=0.3, beta1=0.0, restitution=0.3)
    ref, impacts = reference(p, t, x0, e=0.3, impacts=1000, lock_rate=1e-3, max_step=2e-5, beta2=0.3)
    assert len(impacts) >= 5 and len(ref) > 100, impacts
    error = np.abs(states[: len(ref), :2] - ref[:, :2]).max()
    assert error < 1e-7, error
    flexion = states[:, 0] - states[:, 1]
    assert (flexion[modes == 1] >= -1e-9).all(), flexion[modes == 1].min()
    locked = t[np.argmax(modes == 2)]
    assert (modes == 2).any() and impacts[-1] <= locked < impacts[-1] + h, (locked, impacts[-1])


def test_a_knee_started_beyond_its_stop_is_refused_with_what_to_set(free_leg):
    f = Opened(free_leg)
    try:
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
        f.set(theta1_start=0.1, theta2_start=0.3)
        status, _ = f.status_of(f.fmu.exitInitializationMode)
        assert status == 3  # fmi2Error
        message = f.last_message()
        assert "theta2_start = 0.3 rad with theta1_start = 0.1 rad" in message and "beyond its stops" in message
        assert "set theta2_start" in message
        f.set(theta2_start=-0.2)
        f.fmu.exitInitializationMode()
        f.fmu.doStep(0.0, 0.01)
    finally:
        f.close()


def test_fmu_states_repeat_the_run(free_leg):
    """A state taken, stepped past and set again (also serialized) repeats
    the run bit for bit, impacts included."""
    f = Opened(free_leg)
    try:
        f.init(parameters={"theta1_start": 0.3, "theta2_start": -0.7, "restitution": 0.5})
        for k in range(10):
            f.fmu.doStep(k * 0.01, 0.01)
        saved = f.fmu.getFMUstate()
        serialized = f.fmu.serializeFMUstate(saved)
        run = lambda: [f.fmu.doStep(0.1 + k * 0.01, 0.01) or f.get("theta1", "theta2", "omega1", "omega2")  # noqa: E731
                       for k in range(60)]
        first = run()
        f.fmu.setFMUstate(saved)
        assert run() == first
        f.fmu.setFMUstate(f.fmu.deSerializeFMUstate(serialized))
        assert run() == first
        f.fmu.freeFMUstate(saved)
    finally:
        f.close()


def test_a_knee_locked_at_rest_lets_go_in_model_exchange_as_soon_as_its_stop_would_pull(free_leg, p):
    """The leg hanging straight, its knee locked on the extension stop with
    a reaction of exactly 0, and a hip torque of 5 N·m from the start: the
    thigh swings forward and the shank lags, so the stop would have to
    pull. The lock's indicator starts at STOP_HOLD (1e-9 N·m) above zero,
    so CVode sees it cross (docs/leg.md). Before, it started at exactly 0,
    CVode masked it, and the knee stayed locked for 0.9 s of swing (0.8 rad
    off in the cross-check). Against SciPy's free motion from rest: the
    same states to 1e-6 rad until the first impact, the knee free."""
    times = np.linspace(0.0, 0.3, 31)
    result = simulate_fmu(str(free_leg), fmi_type="ModelExchange", stop_time=0.3, output_interval=0.01,
                          relative_tolerance=1e-10, start_values={"hip_torque": 5.0, "beta1": 0.0, "beta2": 0.0},
                          output=["theta1", "theta2", "knee_mode"])
    ref, impacts = reference(p, times, (0.0, 0.0, 0.0, 0.0), hip_torque=5.0)
    assert impacts == [] or impacts[0] > 0.3, impacts
    rows = [np.where(np.abs(result["time"] - t) < 1e-12)[0][-1] for t in times[1:]]
    assert (result["knee_mode"][rows] == 1).all()
    for k, name in enumerate(["theta1", "theta2"]):
        np.testing.assert_allclose(result[name][rows], ref[1:, k], rtol=0, atol=1e-6)
