"""FMI glue shared by the armcosim slaves: parameter tables, variable registration, XML details.

Bundled into every FMU next to the slave script, so it must import nothing from the orchestrator.
"""
__version__ = "0.1.0"
