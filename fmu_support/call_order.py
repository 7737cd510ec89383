"""The co-simulation state machine of FMI 2.0 (section 4.2.4) and FMI 3.0 (section 4.2, without
event mode), as far as a Python slave sees its calls.

pythonfmu's and pythonfmu3's wrappers check no call order: they hand every call to the slave
(armcosim's FMI 2.0 wrapper, native/python_wrapper, checks it in C with the same rules). The slave
base asks `CallOrder.problem` before it does anything, with the same states and texts as the
native glue (native/fmi/fmi2_glue.c, fmi3_glue.c: "fmi2DoStep must not be called in state
instantiated"). FMI 2.0's "step failed" is no state of its own here: the slave's `failed` flag
says it (every later step is refused), so a message names it "step complete".
"""
from __future__ import annotations

INSTANTIATED, INITIALIZATION, STEP, TERMINATED = "instantiated", "initialization", "step", "terminated"

#: The states in which each kind of call is allowed (the native glue's GETTABLE and SETTABLE).
GETTABLE = (INITIALIZATION, STEP, TERMINATED)
SETTABLE = (INSTANTIATED, INITIALIZATION, STEP)

#: How each FMI version names the states in its messages (the native glue's phase_name).
FMI2_NAMES = {INSTANTIATED: "instantiated", INITIALIZATION: "initialization mode", STEP: "step complete",
              TERMINATED: "terminated"}
FMI3_NAMES = {INSTANTIATED: "Instantiated", INITIALIZATION: "Initialization Mode", STEP: "Step Mode",
              TERMINATED: "Terminated"}


class CallOrder:
    """Where an instance is in the state machine, and whether a call may be made there."""

    def __init__(self, names: dict[str, str]) -> None:
        self.names = names
        self.state = INSTANTIATED

    def problem(self, function: str, allowed: tuple[str, ...]) -> str | None:
        """None if `function` may be called now, else the native glue's message."""
        if self.state in allowed:
            return None
        return f"{function} must not be called in state {self.names[self.state]}"
