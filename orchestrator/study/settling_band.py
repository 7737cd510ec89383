"""The settling band of the run table and Table 1 (--band, band=): light, for the command line's options."""
from __future__ import annotations

import math

DEFAULT_BAND = 0.02          # rad


def check_band(band: float) -> float:
    """The settling band, refused unless a finite number > 0 rad."""
    from armcosim.master.scenario import ScenarioError

    if not (math.isfinite(band) and band > 0):
        raise ScenarioError(f"--band {band!r}: the settling band must be a finite number > 0 rad")
    return band
