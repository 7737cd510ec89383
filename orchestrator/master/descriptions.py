"""Model descriptions read once per FMU file and process: the Python API checks every call's scenario
against the FMUs (armcosim.api.run), and a loop of calls would otherwise parse the same three XML
files each time. A file rebuilt in place (another size or modification time) is read again.

A description is bounded before it is used: the FMU passes armcosim.master.archive.check_archive
(its modelDescription.xml at most 64 MiB) before fmpy parses it, each FMI 3.0 array at most MAX_ARRAY_ELEMENTS elements and all of
them at most MAX_ELEMENTS (the master makes one port per element: a hostile Dimension of 1e9, or a
structural parameter of that start, would otherwise exhaust the memory). A description beyond a
limit raises DescriptionRefused naming the limit.
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

from fmpy import read_model_description

from armcosim.master.archive import check_archive

#: The most elements of one FMI 3.0 array variable, and of all variables together.
MAX_ARRAY_ELEMENTS = 100_000
MAX_ELEMENTS = 1_000_000


class DescriptionRefused(ValueError):
    """A model description beyond armcosim's limits, or one fmpy cannot resolve (the message says which)."""


def model_description(path: Path):
    """fmpy's ModelDescription of the FMU at `path` (shared: callers must not change it)."""
    stat = Path(path).stat()
    return _read(str(path), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _read(path: str, size: int, mtime_ns: int):
    check_archive(Path(path))                # member names, sizes, the description's size: before fmpy reads it
    try:
        description = read_model_description(path)
    except KeyError as missing:              # fmpy's lookup of a Dimension's valueReference: the bare key
        raise DescriptionRefused(f"a Dimension refers to valueReference {missing.args[0]}, which no variable "
                                 "of the model description has") from None
    check_elements(description)
    return description


def check_elements(description) -> None:
    """DescriptionRefused for an array variable of more than MAX_ARRAY_ELEMENTS elements, or more
    than MAX_ELEMENTS elements in all."""
    total = 0
    for variable in description.modelVariables:
        shape = tuple(getattr(variable, "shape", None) or ())
        if any(not isinstance(extent, int) or extent < 0 for extent in shape):
            raise DescriptionRefused(f"variable {variable.name!r} has the dimensions {list(shape)}; each must be a "
                                     "whole number >= 0")
        size = math.prod(shape) if shape else 1
        if size > MAX_ARRAY_ELEMENTS:
            raise DescriptionRefused(f"variable {variable.name!r} has the dimensions {list(shape)} ({size} elements); "
                                     f"armcosim takes arrays of at most {MAX_ARRAY_ELEMENTS} elements")
        total += size
        if total > MAX_ELEMENTS:
            raise DescriptionRefused(f"the variables have more than {MAX_ELEMENTS} elements in all (at "
                                     f"{variable.name!r}); armcosim takes at most {MAX_ELEMENTS}")
