"""The knee model (docs/model.md section 2, the paper's friction form) as a
PythonFMU Co-Simulation slave: 11 inputs, the 10 real parameters, tau1 and
tau2. Benchmark tooling only (docs/performance.md compares its step time
with TransfemoralKnee.fmu's from the same C host); it is not part of the
product. Written from the equations, not from the Rust code, so that the
comparison also checks the outputs."""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

INPUTS = ("theta1", "theta2", "omega1", "omega2", "alpha1", "alpha2",
          "hip_ax", "hip_ay", "beta2", "F1", "F2")
# docs/model.md section 5; the comparison script overwrites them with the start
# values of TransfemoralKnee.fmu's modelDescription.xml.
PARAMETERS = {"m1": 8.0, "r1": 0.136, "I1": 0.0823, "L1": 0.314, "m2": 3.46,
              "r2": 0.2576, "I2": 0.108, "L2": 0.425, "g": 9.81, "beta1": 0.0}


class TransfemoralKneePy(Fmi2Slave):
    author = "transfemoral-knee benchmark tooling"
    description = "The transfemoral knee model in Python (PythonFMU), for speed comparisons"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in INPUTS:
            setattr(self, name, 0.3 if name == "beta2" else 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name, value in PARAMETERS.items():
            setattr(self, name, value)
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.tau1 = 0.0
        self.tau2 = 0.0
        self.register_variable(Real("tau1", causality=Fmi2Causality.output))
        self.register_variable(Real("tau2", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        s1, c1 = math.sin(self.theta1), math.cos(self.theta1)
        s2, c2 = math.sin(self.theta2), math.cos(self.theta2)
        s12, c12 = math.sin(self.theta1 - self.theta2), math.cos(self.theta1 - self.theta2)
        k = self.m2 * self.L1 * self.r2
        first_moment1 = self.m1 * self.r1 + self.m2 * self.L1
        self.tau2 = ((self.I2 + self.m2 * self.r2 ** 2) * self.alpha2
                     + k * c12 * self.alpha1
                     - k * s12 * self.omega1 ** 2
                     + self.m2 * self.r2 * (self.hip_ax * c2 + self.hip_ay * s2)
                     + self.m2 * self.g * self.r2 * s2
                     + self.beta2 * self.omega2
                     - self.L2 * (self.F1 * c2 + self.F2 * s2))
        self.tau1 = ((self.I1 + self.m1 * self.r1 ** 2 + self.m2 * self.L1 ** 2) * self.alpha1
                     + k * c12 * self.alpha2
                     + k * s12 * self.omega2 ** 2
                     + first_moment1 * (self.hip_ax * c1 + self.hip_ay * s1)
                     + first_moment1 * self.g * s1
                     + self.beta1 * self.omega1
                     - self.L1 * (self.F1 * c1 + self.F2 * s1))
        return True
