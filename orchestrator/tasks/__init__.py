"""A lab's own task as a robot's reference: joint waypoints, a recorded motion or a path of the tool,
read from a CSV file and turned into the table a trajectory FMU carries (docs/tasks.md)."""
