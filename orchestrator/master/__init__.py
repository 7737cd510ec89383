"""The co-simulation engine: scenarios and their overrides, the fixed-step FMI 2.0 and 3.0 master, results.

It knows nothing of manipulators, commands or results folders, nor of armcosim's own FMUs: it steps
any FMI co-simulation FMUs that a scenario wires. Where armcosim keeps its FMUs and scenarios and how
its FMUs log a refused step it is told (master.scenario.FmuDirectory, ShippedScenarios,
Scenario.refused_step_categories: armcosim.application.scenario_files). The application around it
(options, output folders, run records, child processes) is armcosim.application.
"""
