"""The fork server's first import: Dask's pre-spawn environment (OMP_NUM_THREADS=1 and the like) set in
the server's own environment, which every worker forked from it inherits, before the server imports
numpy, whose libraries read those variables as they load (armcosim.sweeps.fork_server).
"""
from __future__ import annotations

import os

from armcosim.sweeps.fork_server import pre_spawn_environment

os.environ.update(pre_spawn_environment())
