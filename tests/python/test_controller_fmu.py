"""KneeController.fmu in FMPy. The finite-state mode (the hand-calibrated
baseline): its law and limit by hand, its phases through a gait-like
sequence of inputs, refusals, FMU states, and the loop closed around
TransfemoralLeg.fmu on Winter's thigh motion. The phase-based mode (the
default): its sampling and hold, standing, FMU states in the middle of a
stride. test_controller_trials.py walks both on every trial the project
has."""

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.interpolate import CubicSpline

from fmu_helpers import Opened

# Early stance's defaults (k, b, θ), restated: the law test fails if they move.
EARLY_STANCE = (120.0, 3.0, 0.25)
FINITE_STATE = {"mode": 2}


@pytest.fixture(scope="module")
def controller(fmu):
    return fmu.parent / "KneeController.fmu"


@pytest.fixture
def opened(controller):
    f = Opened(controller)
    yield f
    f.close()


def phase(f):
    return f.fmu.getInteger([f.vr["phase"]])[0]


def test_the_law_and_its_limit(controller, opened):
    assert validate_fmu(str(controller)) == []
    opened.init(integers=FINITE_STATE)
    k, b, equilibrium = EARLY_STANCE
    opened.set(knee_angle=0.4, knee_velocity=-1.5)
    assert opened.get("knee_torque")[0] == pytest.approx(k * (0.4 - equilibrium) + b * -1.5, abs=1e-12)
    opened.set(knee_angle=2.0, knee_velocity=5.0)
    assert opened.get("knee_torque") == [150.0]  # the torque_limit
    assert phase(opened) == 1


def test_the_phases_follow_the_gait_cues(opened):
    """Heel strike → the stance flexion peaks → toe-off → the swing flexion
    peaks → heel strike, each after min_phase_time; a cue inside the
    debounce time waits."""
    opened.init(parameters={"swing_load": 50.0, "stance_load": 100.0}, integers=FINITE_STATE)
    t, h = 0.0, 0.01

    def step(n=1, **inputs):
        nonlocal t
        opened.set(**inputs)
        for _ in range(n):
            opened.fmu.doStep(t, h)
            t += h
        return phase(opened)

    assert step(knee_angle=0.1, knee_velocity=1.0, load=700.0) == 1
    assert step(knee_velocity=-0.5) == 1, "debounced: 0.01 s in the phase"
    assert step(6) == 2  # the stance flexion peaked
    assert step(10, knee_velocity=0.5, load=400.0) == 2
    assert step(knee_velocity=2.0, load=20.0) == 3  # toe-off by the load
    assert step(10, knee_angle=0.9, knee_velocity=3.0, load=0.0) == 3
    assert step(knee_velocity=-3.0) == 4  # the swing flexion peaked
    assert step(10, knee_angle=0.1, knee_velocity=-1.0) == 4
    assert step(load=300.0) == 1  # heel strike by the load
    assert opened.get("time_in_phase")[0] == pytest.approx(h)


def test_bad_values_are_refused_and_the_instance_stays_usable(opened):
    opened.fmu.setupExperiment(startTime=0.0)
    opened.fmu.enterInitializationMode()
    status, _ = opened.status_of(opened.fmu.setReal, [opened.vr["stiffness_early_swing"]], [-1.0])
    assert status == 3
    message = opened.last_message()
    assert "stiffness_early_swing = -1.0" in message and "outside [0.0, 2000.0]" in message and "keeps 2.0" in message
    status, _ = opened.status_of(opened.fmu.setReal, [opened.vr["knee_angle"]], [float("nan")])
    assert status == 3 and "must be finite" in opened.last_message()
    opened.fmu.exitInitializationMode()
    opened.fmu.doStep(0.0, 0.01)


def test_an_fmu_state_repeats_the_phases(opened):
    opened.init(integers=FINITE_STATE)
    opened.set(knee_angle=0.2, knee_velocity=-1.0)
    for k in range(3):
        opened.fmu.doStep(k * 0.02, 0.02)
    saved = opened.fmu.getFMUstate()
    bytes_ = opened.fmu.serializeFMUstate(saved)
    run = lambda: [opened.fmu.doStep(0.06 + k * 0.02, 0.02) or (phase(opened), *opened.get("knee_torque"))  # noqa: E731
                   for k in range(5)]
    first = run()
    opened.fmu.setFMUstate(opened.fmu.deSerializeFMUstate(bytes_))
    assert run() == first
    opened.fmu.freeFMUstate(saved)


def closed_loop(leg, controller, w, h=0.001, start=24, end=93, mode=2):
    """Winter's thigh (cubic splines of the record, with α1's derivative)
    drives the plant; at each communication point the controller reads the
    plant's knee angle and velocity, steps, and its torque drives the
    plant's step (Gauss–Seidel, the torque held over the step); no force
    (Winter's record has none): the controller's cues are the knee's."""
    t = w["time"]
    splines = {c: CubicSpline(t, w[c]) for c in ["theta1", "omega1", "alpha1", "hip_ax", "hip_ay"]}
    plant, ctl = Opened(leg), Opened(controller)
    try:
        plant.init(start=t[start], parameters=dict(theta1=w["theta1"][start], theta2_start=w["theta2"][start],
                                                   omega2_start=w["omega2"][start], beta2=0.0))
        ctl.init(start=t[start], integers={"mode": mode})
        rows = []
        for j in range(int(round((t[end] - t[start]) / h))):
            now = t[start] + j * h
            plant.set(**{c: float(s(now)) for c, s in splines.items()})
            plant.fmu.setRealInputDerivatives([plant.vr["alpha1"]], [1], [float(splines["alpha1"](now, 1))])
            angle, velocity = plant.get("knee_angle", "knee_velocity")
            ctl.set(knee_angle=angle, knee_velocity=velocity, load=0.0,
                    thigh_angle=float(splines["theta1"](now)), thigh_velocity=float(splines["omega1"](now)))
            ctl.fmu.doStep(now, h)
            plant.set(knee_torque=ctl.get("knee_torque")[0])
            plant.fmu.doStep(now, h)
            rows.append((now + h, plant.get("knee_angle")[0], phase(ctl)))
        return np.array(rows)
    finally:
        plant.close()
        ctl.close()


def test_the_finite_state_defaults_walk_winters_stride_in_a_closed_loop(fmu, controller, winter_kinematics):
    """Heel strike (frame 25) to the next (frame 94) on Winter's thigh: the
    phases in gait order, toe-off within 20 ms of the record's (the knee
    flexing through 0.3 rad at 0.88 s), and the knee angle's RMSE against
    the record ≤ 5° (measured 4.73°, largest difference 11.7° at the swing
    flexion's peak)."""
    _, w = winter_kinematics
    rows = closed_loop(fmu.parent / "TransfemoralLeg.fmu", controller, w)
    phases = rows[:, 2].astype(int)
    order = [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
    assert order == [1, 2, 3, 4, 1], order
    toe_off = rows[np.argmax(phases == 3), 0]
    assert abs(toe_off - 0.88) < 0.02, toe_off
    recorded = np.interp(rows[:, 0], w["time"], w["theta1"] - w["theta2"])
    rmse = np.degrees(np.sqrt(np.mean((rows[:, 1] - recorded) ** 2)))
    assert rmse <= 5.0, rmse


def test_the_phase_based_mode_samples_and_holds(opened):
    """The default mode samples every sample_period at a step's start and
    holds its torque: setting the knee's inputs between samples leaves the
    torque as it was; the first step's sample starts the estimate (in
    mid-stance by the thigh's reading here); a still thigh is standing,
    the knee pulled to 0.05 rad."""
    opened.init(parameters={"sample_period": 0.002})
    assert opened.fmu.getInteger([opened.vr["mode"]]) == [1]
    assert opened.get("knee_torque") == [0.0], "no sample before the first step"
    # Winter's thigh at mid-stance: extending through its centre.
    opened.set(thigh_angle=0.08, thigh_velocity=-2.0, knee_angle=0.2, knee_velocity=0.0)
    opened.fmu.doStep(0.0, 0.001)
    held = opened.get("knee_torque")[0]
    assert held != 0.0
    assert 0.2 < opened.get("gait_phase")[0] / (2 * np.pi) < 0.45
    assert phase(opened) == 2
    opened.set(knee_angle=0.6)
    assert opened.get("knee_torque")[0] == held, "held between samples"
    opened.fmu.doStep(0.001, 0.001)
    assert opened.get("knee_torque")[0] == held, "no sample due 1 ms after the last"
    opened.fmu.doStep(0.002, 0.001)
    assert opened.get("knee_torque")[0] != held
    opened.set(thigh_angle=0.05, thigh_velocity=0.0, knee_angle=0.05)
    opened.fmu.doStep(0.003, 0.001)
    opened.fmu.doStep(0.004, 0.001)
    assert opened.get("knee_torque")[0] == 0.0, "standing: the knee held at 0.05 rad"


def test_a_phase_based_state_repeats_the_stride(fmu, controller, winter_kinematics):
    """An FMU state saved in the middle of a stride, serialized and read
    back, repeats the phase-based torques bit for bit."""
    _, w = winter_kinematics
    f = Opened(controller)
    try:
        t = w["time"]
        f.init(start=t[24])

        def run(rows):
            out = []
            for k in rows:
                f.set(thigh_angle=w["theta1"][k], thigh_velocity=w["omega1"][k],
                      knee_angle=w["theta1"][k] - w["theta2"][k], knee_velocity=w["omega1"][k] - w["omega2"][k])
                f.fmu.doStep(t[k], t[k + 1] - t[k])
                out.append((*f.get("knee_torque", "gait_phase"), phase(f)))
            return out
        run(range(24, 50))
        bytes_ = f.fmu.serializeFMUstate(f.fmu.getFMUstate())
        first = run(range(50, 90))
        f.fmu.setFMUstate(f.fmu.deSerializeFMUstate(bytes_))
        assert run(range(50, 90)) == first
        assert len({p for *_, p in first}) == 3, "through late stance, early and late swing"
    finally:
        f.close()
