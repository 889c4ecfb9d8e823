"""Low-level access to the FMU through FMPy's ctypes wrappers, with a logger
that records every message (FMPy's native proxy formats the variadic text)."""

import itertools
import shutil
import tempfile
import weakref
from ctypes import byref, c_double, c_int, c_uint, c_void_p, POINTER

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi1 import FMICallException
from fmpy.logging import addLoggerProxy


# FMPy's logger proxy keeps one process-wide pointer to the last Python
# logger it was given and calls it for every FMU that logs through the
# proxy, also those opened with FMPy's default callbacks. A logger that is
# garbage-collected leaves that pointer dangling (the next message through
# the proxy crashes the process), so there is one logger for the whole
# session, kept here, and each instance is found by its environment.
_OPEN = weakref.WeakValueDictionary()
_KEYS = itertools.count(1)
_LABELS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


def _dispatch(env, instance, status, category, message):
    target = _OPEN.get(env)
    if target is not None:
        target.messages.append((status, category.decode(), message.decode()))
    else:  # an FMU opened with FMPy's default callbacks: print as FMPy does
        print(f"[{_LABELS[status]}] {message.decode('utf-8')}")


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)


class Opened:
    """An instantiated FMU with its model description, value references by
    name and the messages its logger received."""

    def __init__(self, fmu_path, kind="CoSimulation", logging_on=False, guid=None, instantiate=True):
        self.md = read_model_description(fmu_path)
        self.dir = extract(fmu_path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        cls = FMU2Slave if kind == "CoSimulation" else FMU2Model
        self.fmu = cls(guid=guid or self.md.guid, unzipDirectory=self.dir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="test")
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _LOGGER
        key = next(_KEYS)
        self.callbacks.componentEnvironment = c_void_p(key)
        _OPEN[key] = self
        addLoggerProxy(byref(self.callbacks))
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def last_message(self):
        return self.messages[-1][2] if self.messages else ""

    def init(self, start=0.0, parameters=None, integers=None):
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        for name, value in (parameters or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        for name, value in (integers or {}).items():
            self.fmu.setInteger([self.vr[name]], [value])
        self.fmu.exitInitializationMode()

    def set(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def raw(self, name):
        """The bare ctypes function (no status check)."""
        return getattr(self.fmu.dll, name)

    def status_of(self, call, *args):
        """Status of a wrapped call that may raise FMICallException."""
        try:
            result = call(*args)
            return 0, result
        except FMICallException as e:
            return e.status, None

    def close(self):
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


def vrs(values):
    return (c_uint * len(values))(*values)


def reals(values):
    return (c_double * len(values))(*values)


def ints(values):
    return (c_int * len(values))(*values)


INPUTS = ["theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2", "hip_ax", "hip_ay", "beta2", "F1", "F2",
          "cop_dx", "cop_dy"]
OUTPUTS = ["tau1", "tau2", "tau_hip", "knee_angle", "knee_power", "tau2_inertial", "tau2_centripetal",
           "tau2_hip_acceleration", "tau2_gravity", "tau2_friction", "tau2_grf"]
