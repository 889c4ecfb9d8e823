"""Misuse from Python through the C ABI: every mistake gets the standard
status and a logged message naming the cause, and the instance stays usable."""

import math
from ctypes import byref, c_char_p, c_double, c_int, c_void_p, create_string_buffer

import pytest

from fmu_helpers import OUTPUTS, Opened, ints, reals, vrs

OK, WARNING, DISCARD, ERROR, FATAL = range(5)


@pytest.fixture
def cs(fmu):
    opened = Opened(fmu)
    yield opened
    opened.close()


def test_null_pointers_are_named(cs):
    cs.init()
    get_real = cs.raw("fmi2GetReal")
    assert get_real(cs.fmu.component, None, 2, reals([0, 0])) == ERROR
    assert "vr[] is NULL" in cs.last_message() and "fmi2GetReal" in cs.last_message()
    assert get_real(cs.fmu.component, vrs([cs.vr["tau2"]]), 1, None) == ERROR
    assert "value[] is NULL" in cs.last_message()
    # nvr = 0 with NULL arrays is fine
    assert get_real(cs.fmu.component, None, 0, None) == OK
    assert cs.raw("fmi2GetFMUstate")(cs.fmu.component, None) == ERROR
    assert "FMUstate is NULL" in cs.last_message()
    assert cs.raw("fmi2GetRealStatus")(cs.fmu.component, 2, None) == ERROR
    assert "value is NULL" in cs.last_message()
    # a NULL instance cannot be logged, but it is rejected
    assert cs.raw("fmi2DoStep")(None, 0.0, 0.1, 1) == ERROR
    cs.fmu.doStep(0.0, 0.01)  # still usable


def test_unknown_value_reference(cs):
    cs.init()
    value = reals([0.0])
    assert cs.raw("fmi2GetReal")(cs.fmu.component, vrs([9999]), 1, value) == ERROR
    assert "unknown value reference 9999" in cs.last_message()
    assert cs.raw("fmi2SetReal")(cs.fmu.component, vrs([cs.vr["theta1"], 4242]), 2, reals([0.5, 1.0])) == ERROR
    # nothing of a rejected batch is applied
    assert cs.get("theta1") == [0.0]


def test_wrong_type(cs):
    cs.init()
    assert cs.raw("fmi2GetReal")(cs.fmu.component, vrs([cs.vr["friction_model"]]), 1, reals([0.0])) == ERROR
    assert "friction_model" in cs.last_message() and "fmi2GetInteger" in cs.last_message()
    assert cs.raw("fmi2GetBoolean")(cs.fmu.component, vrs([cs.vr["tau2"]]), 1, (c_int * 1)()) == ERROR
    assert "tau2" in cs.last_message()


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_rejected_and_the_old_value_kept(cs, value):
    cs.init()
    cs.set(theta2=0.25)
    assert cs.raw("fmi2SetReal")(cs.fmu.component, vrs([cs.vr["theta2"]]), 1, reals([value])) == ERROR
    message = cs.last_message()
    assert "theta2" in message and "finite" in message and "keeps 0.25" in message
    assert cs.get("theta2") == [0.25]
    assert all(math.isfinite(v) for v in cs.get(*OUTPUTS))


def test_out_of_range_values(cs):
    cs.init()
    assert cs.raw("fmi2SetReal")(cs.fmu.component, vrs([cs.vr["beta2"]]), 1, reals([-0.1])) == ERROR
    assert "beta2 = -0.1" in cs.last_message() and "outside" in cs.last_message()
    assert cs.get("beta2") == [0.3]


def test_parameters_cannot_change_after_initialization(cs):
    cs.init()
    assert cs.raw("fmi2SetReal")(cs.fmu.component, vrs([cs.vr["m2"]]), 1, reals([4.0])) == ERROR
    assert "m2 is a fixed parameter" in cs.last_message()
    assert cs.get("m2") == [3.46]
    set_integer = cs.raw("fmi2SetInteger")
    assert set_integer(cs.fmu.component, vrs([cs.vr["friction_model"]]), 1, (c_int * 1)(2)) == ERROR


def test_outputs_cannot_be_set(cs):
    cs.init()
    assert cs.raw("fmi2SetReal")(cs.fmu.component, vrs([cs.vr["tau2"]]), 1, reals([1.0])) == ERROR
    assert "tau2 is an output" in cs.last_message()


def test_invalid_parameter_combination_is_reported_at_initialization(cs):
    cs.fmu.setupExperiment(startTime=0.0)
    cs.fmu.enterInitializationMode()
    cs.fmu.setReal([cs.vr["r2"]], [0.5])  # beyond L2 = 0.425
    assert cs.raw("fmi2ExitInitializationMode")(cs.fmu.component) == ERROR
    assert "r2 = 0.5" in cs.last_message()
    cs.fmu.setReal([cs.vr["r2"]], [0.2])  # fixed: initialization can finish
    cs.fmu.exitInitializationMode()


def test_illegal_call_sequence_changes_nothing(cs):
    assert cs.raw("fmi2DoStep")(cs.fmu.component, 0.0, 0.1, 1) == ERROR
    assert "illegal call sequence" in cs.last_message() and "Instantiated" in cs.last_message()
    enter_event_mode = cs.raw("fmi2EnterEventMode")  # not wrapped by FMU2Slave
    enter_event_mode.argtypes, enter_event_mode.restype = [c_void_p], c_int
    assert enter_event_mode(cs.fmu.component) == ERROR
    assert "Model Exchange function" in cs.last_message()
    cs.init()
    assert cs.raw("fmi2EnterInitializationMode")(cs.fmu.component) == ERROR
    assert cs.raw("fmi2CancelStep")(cs.fmu.component) == ERROR
    cs.fmu.doStep(0.0, 0.01)


def test_step_arguments(cs):
    cs.init()
    do_step = cs.raw("fmi2DoStep")
    for t, h in [(0.0, 0.0), (0.0, -0.1), (0.0, math.nan), (0.5, 0.1)]:
        assert do_step(cs.fmu.component, t, h, 1) == ERROR, (t, h)
    assert "differs from the FMU's time" in cs.last_message()
    cs.fmu.doStep(0.0, 0.01)


def test_non_finite_result_discards_the_step(cs):
    cs.init()
    cs.fmu.doStep(0.0, 0.01)
    state = cs.fmu.getFMUstate()
    cs.set(theta1=1.0, omega1=1e200)
    assert cs.raw("fmi2DoStep")(cs.fmu.component, 0.01, 0.01, 1) == DISCARD
    message = cs.last_message()
    assert "not finite" in message and "omega1 = 1e200" in message, message
    value = reals([0.0])
    assert cs.raw("fmi2GetRealStatus")(cs.fmu.component, 2, value) == OK
    assert value[0] == 0.01  # the last successful time
    # restore the state saved before the failure and go on
    cs.fmu.setFMUstate(state)
    cs.fmu.freeFMUstate(state)
    cs.fmu.doStep(0.01, 0.01)


def test_wrong_guid_is_refused_with_both_guids(fmu):
    opened = Opened(fmu, guid="{00000000-0000-0000-0000-000000000000}", instantiate=False)
    try:
        with pytest.raises(Exception):
            opened.fmu.instantiate(callbacks=opened.callbacks)
        message = opened.last_message()
        assert "00000000-0000-0000-0000-000000000000" in message and opened.md.guid in message
    finally:
        opened.fmu.freeLibrary()


def test_hostile_state_buffers(cs):
    cs.init()
    state = cs.fmu.getFMUstate()
    data = bytearray(cs.fmu.serializeFMUstate(state))
    cs.fmu.freeFMUstate(state)
    deserialize = cs.raw("fmi2DeSerializeFMUstate")
    cases = {
        "truncated": data[:-1],
        "oversized": data + b"\0",
        "bit flip": data[:40] + bytes([data[40] ^ 1]) + data[41:],
        "foreign version": data[:8] + b"\x09\0\0\0" + data[12:],
        "empty": b"",
    }
    for what, buffer in cases.items():
        out = c_void_p()
        cbuf = create_string_buffer(bytes(buffer), len(buffer)) if buffer else None
        status = deserialize(cs.fmu.component, cbuf, len(buffer), byref(out))
        assert status == ERROR, what
        assert "rejected state buffer" in cs.last_message() or "NULL" in cs.last_message(), what
        assert not out.value
    cs.fmu.doStep(0.0, 0.01)


def test_logging_categories(fmu):
    opened = Opened(fmu, logging_on=True)
    try:
        opened.init()
        assert any(category == "logAll" for _, category, _ in opened.messages)
        categories = (c_char_p * 1)(b"logStatusError")
        set_debug = opened.raw("fmi2SetDebugLogging")
        assert set_debug(opened.fmu.component, 0, 1, categories) == OK
        before = len(opened.messages)
        opened.raw("fmi2SetReal")(opened.fmu.component, vrs([9999]), 1, reals([0.0]))
        assert len(opened.messages) == before  # errors switched off
        assert set_debug(opened.fmu.component, 1, 1, categories) == OK
        bad = (c_char_p * 1)(b"noSuchCategory")
        assert set_debug(opened.fmu.component, 1, 1, bad) == ERROR
        assert "noSuchCategory" in opened.last_message()
    finally:
        opened.close()


def test_steps_past_the_stop_time_are_refused(fmu):
    opened = Opened(fmu)
    try:
        opened.fmu.setupExperiment(startTime=0.0, stopTime=0.02)
        opened.fmu.enterInitializationMode()
        opened.fmu.exitInitializationMode()
        opened.fmu.doStep(0.0, 0.02)
        assert opened.raw("fmi2DoStep")(opened.fmu.component, 0.02, 0.01, 1) == ERROR
        assert "stopTime" in opened.last_message()
    finally:
        opened.close()


def test_model_exchange_refuses_co_simulation_derivative_sources_when_set(fmu):
    # FMI 2.0.4 text: an illegal argument is refused by the call that passes it
    # (fmi2Error), and nothing may be computed with it
    opened = Opened(fmu, kind="ModelExchange")
    try:
        opened.fmu.setupExperiment(startTime=0.0)
        opened.fmu.enterInitializationMode()
        set_integer = opened.raw("fmi2SetInteger")
        for source in (2, 3):
            status = set_integer(opened.fmu.component, vrs([opened.vr["derivative_source"]]), 1, ints([source]))
            assert status == ERROR, source
            message = opened.last_message()
            assert "Co-Simulation only" in message and f"derivative_source = {source}" in message, message
        assert opened.fmu.getInteger([opened.vr["derivative_source"]]) == [1]
        # omega2 is used as given, never replaced by 0
        opened.set(omega2=2.0)
        assert opened.get("tau2_friction") == [pytest.approx(0.6)]
        seed = opened.fmu.getDirectionalDerivative([opened.vr["tau2"]], [opened.vr["omega2"]], [1.0])
        assert seed == [pytest.approx(0.3)]
        opened.fmu.exitInitializationMode()
    finally:
        opened.close()


def test_finite_outputs_are_readable_in_every_state(fmu):
    """A non-finite output makes only the reads that ask for it fail, with
    every requested value written; Co-Simulation warns (the standard leaves
    fmi2Discard there to fmi2DoStep), Model Exchange discards."""
    for kind, status_of_bad in (("CoSimulation", WARNING), ("ModelExchange", DISCARD)):
        opened = Opened(fmu, kind=kind)
        try:
            get_real = opened.raw("fmi2GetReal")
            c = opened.fmu.component

            def read(*names):
                out = reals([0.0] * len(names))
                status = get_real(c, vrs([opened.vr[n] for n in names]), len(names), out)
                return status, list(out)

            opened.fmu.setupExperiment(startTime=0.0)
            opened.fmu.enterInitializationMode()
            opened.set(theta1=0.5, omega1=1e200)
            assert read("knee_angle") == (OK, [0.5])  # finite: readable
            status, values = read("knee_angle", "tau2")
            assert status == status_of_bad and values[0] == 0.5 and math.isinf(values[1])
            assert "tau2" in opened.last_message() and "not finite" in opened.last_message()
            opened.fmu.exitInitializationMode()
            if kind == "CoSimulation":
                assert opened.raw("fmi2DoStep")(c, 0.0, 0.1, 1) == DISCARD  # stepFailed
                assert read("knee_angle", "tau2_gravity") == (OK, [0.5, 0.0])
                assert read("tau2")[0] == WARNING
            opened.fmu.terminate()
            assert read("knee_angle") == (OK, [0.5])
            assert read("tau_hip")[0] == status_of_bad
        finally:
            opened.close()


@pytest.mark.parametrize("saver,restorer", [("ModelExchange", "CoSimulation"), ("CoSimulation", "ModelExchange")])
def test_a_state_restores_only_into_its_interface(fmu, saver, restorer):
    a, b = Opened(fmu, kind=saver), Opened(fmu, kind=restorer)
    try:
        a.init()
        b.init()
        state = a.fmu.getFMUstate()
        before = b.fmu.serializeFMUstate(b.fmu.getFMUstate())
        assert b.raw("fmi2SetFMUstate")(b.fmu.component, state) == ERROR
        message = b.last_message()
        assert "saved by a" in message and "interface" in message, message
        a.fmu.freeFMUstate(state)
        # unchanged and usable
        assert b.fmu.serializeFMUstate(b.fmu.getFMUstate()) == before
        b.set(theta1=0.1)
        assert b.get("knee_angle") == [pytest.approx(0.1)]
    finally:
        a.close()
        b.close()


def test_pending_status_is_discarded_not_an_error(fmu):
    opened = Opened(fmu)
    try:
        opened.init()
        opened.fmu.doStep(0.0, 0.01)
        value = (c_char_p * 1)()
        get_string_status = opened.raw("fmi2GetStringStatus")
        assert get_string_status(opened.fmu.component, 1, value) == DISCARD  # fmi2PendingStatus
        assert "synchronous" in opened.last_message()
        # a kind that this function does not give is a bad argument
        assert get_string_status(opened.fmu.component, 0, value) == ERROR
        opened.fmu.doStep(0.01, 0.01)
    finally:
        opened.close()


def test_directional_derivatives_with_respect_to_parameters_in_initialization(fmu):
    opened = Opened(fmu)
    try:
        opened.fmu.setupExperiment(startTime=0.0)
        opened.fmu.enterInitializationMode()
        x = dict(theta1=0.4, theta2=-0.3, omega1=1.5, omega2=-2.0, alpha1=3.0, alpha2=-4.0, hip_ax=0.5,
                 hip_ay=-0.8, beta2=0.4, F1=120.0, F2=500.0)
        opened.set(**x)
        unknowns = [opened.vr[n] for n in OUTPUTS]
        start = {n: opened.get(n)[0] for n in ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]}
        for name, value in start.items():
            seed = opened.fmu.getDirectionalDerivative(unknowns, [opened.vr[name]], [1.0])
            h = 1e-6 * max(1.0, abs(value))
            low = value - h if value - h >= 0 else value  # beta1 = 0 is its minimum: one-sided
            opened.set(**{name: value + h})
            up = opened.get(*OUTPUTS)
            opened.set(**{name: low})
            down = opened.get(*OUTPUTS)
            opened.set(**{name: value})
            for out, a, u, d in zip(OUTPUTS, seed, up, down):
                fd = (u - d) / (value + h - low)
                assert abs(a - fd) <= 1e-6 * max(1.0, abs(fd)), (name, out, a, fd)
        # an enumeration is no known of a derivative
        status = opened.raw("fmi2GetDirectionalDerivative")(
            opened.fmu.component, vrs([opened.vr["tau2"]]), 1, vrs([opened.vr["friction_model"]]), 1, reals([1.0]),
            reals([0.0]))
        assert status == ERROR and "not a Real" in opened.last_message()
        opened.fmu.exitInitializationMode()
        # after initialization the parameters are fixed: refused, saying when it is possible
        status = opened.raw("fmi2GetDirectionalDerivative")(
            opened.fmu.component, vrs([opened.vr["tau2"]]), 1, vrs([opened.vr["m2"]]), 1, reals([1.0]), reals([0.0]))
        assert status == ERROR and "Initialization Mode only" in opened.last_message()
    finally:
        opened.close()


def test_empty_instance_names_are_refused(fmu):
    for name in ("", "   "):
        opened = Opened(fmu, instantiate=False)
        try:
            opened.fmu.instanceName = name
            with pytest.raises(Exception):
                opened.fmu.instantiate(callbacks=opened.callbacks)
            assert "instanceName" in opened.last_message() and "empty" in opened.last_message()
        finally:
            opened.fmu.freeLibrary()


def test_the_stop_time_tolerance_is_relative_to_the_time_scale_in_co_simulation(fmu):
    for kind in ("CoSimulation", "ModelExchange"):
        opened = Opened(fmu, kind=kind)
        try:
            opened.fmu.setupExperiment(startTime=0.0, stopTime=0.001)
            opened.fmu.enterInitializationMode()
            opened.fmu.exitInitializationMode()
            if kind == "CoSimulation":
                # 1e-9 s past a stop time of 1 ms is a millionth of the run: refused
                assert opened.raw("fmi2DoStep")(opened.fmu.component, 0.0, 0.001 + 1e-9, 1) == ERROR
                assert "stopTime" in opened.last_message()
                # rounding of the grid (an ulp) is accepted
                opened.fmu.doStep(0.0, 0.001 * (1 + 2e-16))
            else:
                # Model Exchange goes past the stop time: integrators step
                # past the end and interpolate back (docs/reliability.md)
                set_time = opened.raw("fmi2SetTime")
                set_time.argtypes = [c_void_p, c_double]
                assert set_time(opened.fmu.component, 0.002) == OK
                assert set_time(opened.fmu.component, 0.001) == OK
        finally:
            opened.close()


def test_output_derivatives_of_nothing_are_fine(fmu):
    opened = Opened(fmu)
    try:
        opened.init()
        opened.fmu.doStep(0.0, 0.01)
        get = opened.raw("fmi2GetRealOutputDerivatives")
        assert get(opened.fmu.component, None, 0, None, None) == OK
        assert get(opened.fmu.component, vrs([opened.vr["tau2"]]), 1, ints([1]), reals([0.0])) == ERROR
        assert "maxOutputDerivativeOrder = 0" in opened.last_message()
    finally:
        opened.close()


def test_refused_instantiation_says_why(fmu):
    """Each refused fmi2Instantiate returns NULL and logs the argument at fault."""
    from ctypes import POINTER, c_char_p, c_int, c_void_p
    from fmpy.fmi2 import fmi2CallbackFunctions
    opened = Opened(fmu, instantiate=False)
    try:
        instantiate = opened.raw("fmi2Instantiate")
        instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, POINTER(fmi2CallbackFunctions), c_int, c_int]
        instantiate.restype = c_void_p
        guid = opened.md.guid.encode()
        cases = [
            ((b"x", 1, b"{not-the-guid}"), "does not match"),
            ((b"x", 1, None), "fmuGUID is NULL"),
            ((None, 1, guid), "instanceName is NULL"),
            ((b"x", 7, guid), "fmuType = 7"),
            ((b"", 1, guid), "is empty"),
        ]
        for (name, kind, g), reason in cases:
            before = len(opened.messages)
            assert instantiate(name, kind, g, None, byref(opened.callbacks), 0, 0) is None, reason
            assert len(opened.messages) == before + 1, reason
            assert reason in opened.last_message() and "fmi2Instantiate" in opened.last_message(), opened.last_message()
        # no callbacks: nothing to log with, still refused
        assert instantiate(b"x", 1, guid, None, None, 0, 0) is None
    finally:
        opened.fmu.freeLibrary()
