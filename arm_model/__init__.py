"""The two-link arm model (M, C, G and its parameters): the one copy that the plant and controller FMUs bundle."""
