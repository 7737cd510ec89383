"""The two-link manipulator: arm dynamics, external disturbance, integrator and the FMU slave."""
