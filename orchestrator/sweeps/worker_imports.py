"""What a sweep's worker process imports before its first task: imported once, by the local
cluster's fork server (armcosim.sweeps.local_cluster), so that every worker forked from it starts with
them and its first run goes at once.

Imports only (the server has set Dask's pre-spawn environment before them:
armcosim.sweeps.worker_environment): no FMU is loaded, no thread started, no file written here; the
fork server is a fresh interpreter (started by exec, not forked) with one thread, so a worker forked
from it holds nothing of the submitting process (its FMUs, its threads, its locks: docs/fmi-notes.md).
"""
from __future__ import annotations

import distributed.nanny  # noqa: F401 - the worker process's own code (Nanny._run, Worker)
import distributed.worker  # noqa: F401
import fmpy.fmi2  # noqa: F401 - what a run loads its FMUs with
import numpy  # noqa: F401
import numpy.random  # noqa: F401 - a worker's start reseeds it (dask.multiprocessing.default_initializer)
# what the first run imported as it loaded the FMUs (about 10 ms of each worker's CPU): the zip's member
# names, the model description's reader and checks, the C step loop's arrays
import encodings.cp437  # noqa: F401
import fmpy.validation  # noqa: F401
import lxml.etree  # noqa: F401
import numpy.ctypeslib  # noqa: F401

import armcosim.application.checked_run  # noqa: F401 - a run: PreparedRun and what it imports
import armcosim.application.kept_master  # noqa: F401
import armcosim.application.overrides  # noqa: F401
import armcosim.application.prepared_base  # noqa: F401
import armcosim.builder.generated_text  # noqa: F401 - the values' TOML text (application.overrides)
import armcosim.master.cosimulation  # noqa: F401
import armcosim.study.metrics  # noqa: F401
import armcosim.sweeps.joints  # noqa: F401
import armcosim.sweeps.runner  # noqa: F401 - the task's function (run_batch)
import armcosim.sweeps.worker_setup  # noqa: F401 - the worker's preload
