"""The desired joint trajectory as its own small FMU (Section V: q_d1 = sin 3t, q_d2 = cos 3t)."""
