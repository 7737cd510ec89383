"""End a process that loaded pythonfmu FMUs without running the FMU libraries' finalizers.

pythonfmu 0.7.0's FMU library has a library destructor, finalizePythonInterpreter, that at process
exit reads pythonfmu's interpreter state after a C++ static destructor of the same library has
already freed it (valgrind on a plain fmpy run: "Invalid read of size 4 at finalizePythonInterpreter
... inside a block of size 128 free'd by __run_exit_handlers", the block allocated in
pythonfmu::createInstance). dlclose does not unmap these libraries, so this happens at every exit
of every process that instantiated one of them, after all FMI work is done; now and then the freed
memory has been reused and glibc aborts the process ("corrupted double-linked list", SIGABRT).
Leaving through os._exit once Python's own streams are flushed skips those finalizers.
"""
from __future__ import annotations

import logging
import os
import sys
from typing import NoReturn

#: Exit codes of every armcosim command: 0 success, 1 a run that failed, 2 input refused before running.
EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2


def exit_process(code: int) -> NoReturn:
    """Flush logging and the standard streams, then end the process with `code` at once."""
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:        # None: started with the stream closed (`armcosim ... >&-`)
                stream.flush()
        except (OSError, ValueError):     # a closed or broken pipe: nothing more can be said there
            pass
    os._exit(code)
