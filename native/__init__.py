"""The C sources of the native FMUs, installed with armcosim as package data (no Python code here).

armcosim.build.native finds this folder by path and copies the sources into each native FMU.
"""
