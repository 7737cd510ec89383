"""The general FMI 2.0 co-simulation master: scenario files, the fixed-step master, results, run records.

It knows nothing of manipulators: it steps any FMI 2.0 co-simulation FMUs that a scenario wires.
"""
