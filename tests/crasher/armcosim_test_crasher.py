"""A test-only FMU that fails on purpose, the way a broken FMU would: its parameter `mode` says how.

    0  never fails (an ordinary FMU with one output, `t`, the time after the last step)
    1  the process receives SIGSEGV in the first doStep at or after `at` s (a crash in native code)
    2  the process ends with os._exit(3) at that step (an FMU that kills its host)
    3  getReal raises at that step, past any guard: pythonfmu's fatal path

It derives from pythonfmu's Fmi2Slave directly, not from armcosim's guarded base: it stands for
FMUs armcosim does not control. tests/test_crashes.py builds it and adds it to the paper scenario.
"""
import os
import signal

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial


class ArmcosimTestCrasher(Fmi2Slave):
    author = "armcosim tests"
    description = "Fails on purpose (tests only)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mode = 0
        self.at = 0.1
        self.t = 0.0
        self.register_variable(Integer("mode", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(Real("at", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("t", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    initial=Fmi2Initial.exact, getter=self._time))

    def _time(self):
        if self.mode == 3 and self.t >= self.at:
            raise RuntimeError("getReal fails on purpose")
        return self.t

    def do_step(self, current_time, step_size):
        if current_time >= self.at:
            if self.mode == 1:
                os.kill(os.getpid(), signal.SIGSEGV)
            elif self.mode == 2:
                os._exit(3)
        self.t = current_time + step_size
        return True
