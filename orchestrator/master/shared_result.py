"""A Result handed from one process to another through a memory file, not a pickle of its arrays.

The API's warm child (master.child_run) returns every run's Result to its caller: 2.5 MB for the
paper's 10 s, which as a pickle cost about 15 ms per call (pickled, written through the socket, read
and unpickled into new arrays). Here the child copies the arrays into an anonymous memory file
(Linux memfd_create: it has no name, in /dev/shm or anywhere), sends the Result without its arrays
as the pickle, and the file's descriptor beside it over the same Unix socket (SCM_RIGHTS); the
caller maps the file and reads the arrays in place. The memory belongs to whoever holds the file or
a mapping of it: the kernel frees it when the last one goes, so nothing is left behind on any path
(the child killed before or after sending, the caller interrupted before mapping it, the result
dropped). The caller's mapping is private (copy-on-write): the arrays are writable and their changes
its own. Where memfd_create does not exist, or the result is small, the arrays go in the pickle.
"""
from __future__ import annotations

import dataclasses
import mmap
import os

import numpy as np

from armcosim.master.result import Result

#: Results smaller than this (bytes of arrays) travel in the pickle.
SHARED_FROM_BYTES = 1 << 16


def exported(result: Result | None) -> tuple[Result | None, tuple[int, int] | None, int | None]:
    """(the result to pickle, the arrays' shape (rows, columns) or None, a memory file holding the
    arrays or None). The caller sends the descriptor and closes it."""
    if result is None or not hasattr(os, "memfd_create"):
        return result, None, None
    rows, columns = result.values.shape
    size = (rows + rows * columns) * 8
    if size < SHARED_FROM_BYTES:
        return result, None, None
    descriptor = os.memfd_create("armcosim-result", os.MFD_CLOEXEC)
    try:
        os.ftruncate(descriptor, size)
        with mmap.mmap(descriptor, size) as memory:
            flat = np.frombuffer(memory, dtype=np.float64)
            flat[:rows] = result.time
            flat[rows:].reshape(rows, columns)[:] = result.values
            del flat                           # the mapping closes only without views on it
    except BaseException:
        os.close(descriptor)
        raise
    return dataclasses.replace(result, time=None, values=None), (rows, columns), descriptor


def imported(shell: Result, shape: tuple[int, int], descriptor: int) -> Result:
    """The Result of exported(), its arrays mapped from the memory file (the descriptor is closed here)."""
    rows, columns = shape
    size = (rows + rows * columns) * 8
    try:
        memory = mmap.mmap(descriptor, size, flags=mmap.MAP_PRIVATE, prot=mmap.PROT_READ | mmap.PROT_WRITE)
    finally:
        os.close(descriptor)                   # the mapping keeps the memory while the arrays live
    flat = np.frombuffer(memory, dtype=np.float64)
    return dataclasses.replace(shell, time=flat[:rows], values=flat[rows:].reshape(rows, columns))
