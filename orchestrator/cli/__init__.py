"""The `armcosim` command line, on top of every other subpackage."""
