"""Run an SSP package in Ecos through ecospy (Python host), in a fresh process; print one JSON line:
the time and the named signals after initialisation and after every step, each float as repr.

    LD_LIBRARY_PATH=$VIRTUAL_ENV/lib python tests/ecos_host.py PACKAGE.ssp STEPS STEP NAME...

(ecospy's library loads TBB from the tbb wheel's lib/, found only through LD_LIBRARY_PATH.) NAME as
Ecos spells it, `plant::q[1]`. Ecos steps every FMU from the outputs of t_k and advances t += STEP.
"""
from __future__ import annotations

import json
import sys

from ecospy import EcosSimulation

from armcosim.application.process_exit import exit_process


def main(package: str, steps: int, step: float, names: list[str]) -> None:
    rows = []
    with EcosSimulation(step_size=step, ssp_path=package) as simulation:
        simulation.init()
        rows.append([simulation.get_time()] + [simulation.get_real(name) for name in names])
        for _ in range(steps):
            simulation.step()
            rows.append([simulation.get_time()] + [simulation.get_real(name) for name in names])
        simulation.terminate()
    print(json.dumps(rows))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4:])
    exit_process(0)          # pythonfmu's exit-time finalizer can abort a process's exit (docs/other-tools.md)
