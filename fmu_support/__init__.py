"""FMI glue shared by the armcosim pythonfmu slaves: variable registration, XML, the call order, error containment.

Bundled into every FMU beside the model it serves, so it imports nothing but its own modules and the
plain parameter tables of parameter_table/; the release number it stamps is its own (release.py),
which the tool's armcosim.__version__ reads in turn.
"""
