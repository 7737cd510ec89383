"""Working with other FMI tools: SSP 1.0 export, and describing an FMU's interface."""
