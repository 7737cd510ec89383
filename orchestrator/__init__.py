"""armcosim's co-simulation master, scenario handling, FMU building, metrics, figures and CLI."""
__version__ = "0.1.0"
