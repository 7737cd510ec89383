# PYTHON_ARGCOMPLETE_OK  (argcomplete's global completion looks for this marker in the entry point)
"""The `armcosim` console script's first code: stop signals handled before anything is imported.

A SIGTERM or SIGHUP while Python still imports the command line (the first tenth of a second) would
kill the process by the signal, a SIGINT would end it with a KeyboardInterrupt traceback; from here
on they end it with 128 + the signal's number, until armcosim.cli.main installs its own handlers.
"""
from __future__ import annotations

import os
import signal


def _stop_early(signum: int, frame) -> None:
    raise SystemExit(128 + signum)


def console_main() -> None:
    for signum in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        signal.signal(signum, _stop_early)
    try:
        from armcosim.cli.main import console_main as run
    except SystemExit as stopped:
        os._exit(stopped.code if isinstance(stopped.code, int) else 1)
    run()
