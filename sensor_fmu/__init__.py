"""Joint sensors as their own FMU between plant and controller: quantised encoders, seeded noise, a
velocity from the quantised angle, a delay of whole steps (docs/tasks.md)."""
