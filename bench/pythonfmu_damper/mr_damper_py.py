"""COMPARISON BASELINE ONLY -- not a product of this project.

The viscous Dahl MR damper of ``fmu-damper`` (eq. (1)-(2), same variable names, units and
default parameters) written in Python with pythonfmu, as a user who wants an FMU quickly would
write it.  It exists so that ``scripts/bench`` can compare the Rust FMU with what users would
pick instead (``docs/performance.md``).  The FMU it builds needs a Python interpreter at run
time (pythonfmu loads this file into the importing process).

Physics and integration are the same as the Rust FMU's: with ``v_rel`` and ``u`` held over a
step, ``w(h) = s + (w0 - s) exp(-rho |v| h)`` (``s = sign(v)``), and the dissipated energy in
closed form, so both FMUs compute the same numbers up to rounding; only the cost differs.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Variability, Fmi2Slave, Real


class MrDamperPy(Fmi2Slave):
    author = "mr-damper-fmu developers (benchmark baseline)"
    description = ("COMPARISON BASELINE (bench/): the viscous Dahl MR damper in Python/pythonfmu; "
                   "F = k_d*v_rel + (k_wa + k_wb*u)*w, dw/dt = rho*(v_rel - |v_rel|*w)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.v_rel = 0.0
        self.u = 0.0
        self.w = 0.0
        self.E_dissipated = 0.0
        self.k_d = 500.0
        self.k_wa = 80.0
        self.k_wb = 80.0
        self.rho = 1000.0
        self.R_coil = 1.0
        self.w_start = 0.0
        self.register_variable(Real("v_rel", causality=Fmi2Causality.input,
                                    description="Piston velocity v_b - v_w [m/s]"))
        self.register_variable(Real("u", causality=Fmi2Causality.input,
                                    description="Coil voltage [V]"))
        self.register_variable(Real("F", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous,
                                    getter=self.force, description="Damper force [N]"))
        self.register_variable(Real("w", causality=Fmi2Causality.output,
                                    description="Dahl hysteresis variable"))
        self.register_variable(Real("P_coil", causality=Fmi2Causality.output,
                                    getter=lambda: self.u * self.u / self.R_coil,
                                    description="Coil power [W]"))
        self.register_variable(Real("E_dissipated", causality=Fmi2Causality.output,
                                    description="Dissipated energy [J]"))
        for name in ("k_d", "k_wa", "k_wb", "rho", "R_coil", "w_start"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))

    def force(self):
        return self.k_d * self.v_rel + (self.k_wa + self.k_wb * self.u) * self.w

    def exit_initialization_mode(self):
        self.w = self.w_start
        self.E_dissipated = 0.0

    def do_step(self, current_time, step_size):
        v, h, w0 = self.v_rel, step_size, self.w
        a = self.rho * abs(v)
        c = self.k_wa + self.k_wb * self.u
        if a == 0.0:
            self.E_dissipated += (self.k_d * v + c * w0) * v * h
            return True
        s = 1.0 if v > 0.0 else -1.0
        phi = -math.expm1(-a * h)                      # 1 - exp(-a h)
        self.w = w0 + (s - w0) * phi
        int_w = s * h + (w0 - s) * phi / a             # integral of w over the step
        self.E_dissipated += self.k_d * v * v * h + c * v * int_w
        return True
