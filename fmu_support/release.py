"""The armcosim release: the one place its number is written.

Bundled into every FMU with the rest of fmu_support, so the glue stamps each model description with
the release it belongs to without reaching above itself; the tool's armcosim.__version__ (and so the
package version in pyproject.toml) is read from here.
"""
ARMCOSIM_VERSION = "0.2.0"
