"""A Result handed from one process to another through a memory file, not a pickle of its arrays.

The API's warm child (application.child_run) returns every run's Result to its caller: 2.5 MB for the
paper's 10 s, which as a pickle cost about 15 ms per call (pickled, pushed through the socket in
pieces, each side waiting on the other, read and unpickled into new arrays). Here the child writes
the arrays into an anonymous memory file (Linux memfd_create: it has no name, in /dev/shm or
anywhere) with one system call, sends the Result without its arrays as the pickle and the file's
descriptor beside it over the same Unix socket (SCM_RIGHTS), and the caller reads the file into
arrays of its own with one system call and closes it. The memory belongs to whoever holds the file:
the kernel frees it when the last descriptor closes, so nothing is left behind on any path (the
child killed before or after sending, the caller interrupted before reading it), and the caller's
arrays hold no descriptor (a mapping would keep one per result alive). Where memfd_create does not
exist, or the result is small, the arrays go in the pickle.
"""
from __future__ import annotations

import dataclasses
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
    if (rows + rows * columns) * 8 < SHARED_FROM_BYTES:
        return result, None, None
    descriptor = os.memfd_create("armcosim-result", os.MFD_CLOEXEC)
    try:
        _transfer(os.pwritev, descriptor, [np.ascontiguousarray(result.time), np.ascontiguousarray(result.values)])
    except BaseException:
        os.close(descriptor)
        raise
    return dataclasses.replace(result, time=None, values=None), (rows, columns), descriptor


def imported(shell: Result, shape: tuple[int, int], descriptor: int) -> Result:
    """The Result of exported(), its arrays read from the memory file (the descriptor is closed here)."""
    rows, columns = shape
    time, values = np.empty(rows), np.empty((rows, columns))
    try:
        _transfer(os.preadv, descriptor, [time, values])
    finally:
        os.close(descriptor)
    return dataclasses.replace(shell, time=time, values=values)


def _transfer(call, descriptor: int, arrays: list[np.ndarray]) -> None:
    """Every byte of the arrays written to (os.pwritev) or read from (os.preadv) the file, in order."""
    views = [memoryview(array).cast("B") for array in arrays]
    offset = 0
    while views:
        done = call(descriptor, views, offset)
        if done <= 0:
            raise OSError(f"the result's memory file ended after {offset} bytes")
        offset += done
        while views and done >= len(views[0]):
            done -= len(views[0])
            views.pop(0)
        if views and done:
            views[0] = views[0][done:]
