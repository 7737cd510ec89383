"""The true manipulator: the arm with model error, the external disturbance, the integrator and the FMU slave."""
