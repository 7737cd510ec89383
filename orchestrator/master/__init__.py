"""The co-simulation engine: scenarios and their overrides, the fixed-step FMI 2.0 and 3.0 master, results.

It knows nothing of manipulators, commands or results folders: it steps any FMI co-simulation FMUs
that a scenario wires. The application around it (options, output folders, run records, child
processes) is armcosim.application.
"""
