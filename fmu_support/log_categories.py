"""The log categories armcosim's FMUs declare beyond pythonfmu's standard ones: the one place they are named.

A plain constant, imported by the Python slaves (slave_base) and by the native build
(armcosim.builder.native), which writes it into the C glue, so both twins log a refused step alike;
a master reads a discard in this category as a failure, not as a request to end the run.
"""
#: The log category of a refused doStep (fmi2Discard with fmi2Terminated true: the model cannot go on).
STEP_REFUSED_CATEGORY = "logStepRefused"
