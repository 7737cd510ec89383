"""A Result handed from one process to another through a memory file, not a pickle of its arrays.

The API's warm child (application.child_run) returns every run's Result to its caller: 2.4 MiB for
the paper's 10 s, which as a pickle cost about 15 ms per call (pickled, pushed through the socket in
pieces, each side waiting on the other, read and unpickled into new arrays). Here the child's master
records the rows straight into an anonymous memory file (Linux memfd_create: it has no name, in
/dev/shm or anywhere), the one the child keeps for that and maps, so its pages are in place from the
second run on (`recording_result` is the allocator the master takes); the child sends the Result
without its arrays as the pickle and the file's descriptor beside it over the same Unix socket
(SCM_RIGHTS), and the caller reads the file into arrays of its own with one system call and closes
it. The rows are copied once, by the reader, into memory its allocator reuses from call to call.

The child writes the file again only for its next run, which comes after the caller has read it (a
call that ends without reading ends the child). The memory belongs to whoever holds the file: the
kernel frees it when the last descriptor and mapping close, so nothing is left behind on any path
(the child killed before or after sending, the caller interrupted before reading), and the caller's
arrays hold no descriptor and no mapping. Where memfd_create does not exist, or the result is small,
the arrays go in the pickle; a Result recorded elsewhere (one thinned by output_interval) is written
into a file of its own.
"""
from __future__ import annotations

import dataclasses
import mmap
import os

import numpy as np

from armcosim.master.result import Result

#: Results smaller than this (bytes of arrays) travel in the pickle.
SHARED_FROM_BYTES = 1 << 16
#: A kept recording file is used for a result of at least this part of its size (else a new one is made).
_SMALLEST_USE = 4
_RECORDING: list[tuple[int, mmap.mmap]] = []     # this process's recording file: (its descriptor, its mapping)


def _bytes(rows: int, columns: int) -> int:
    return (rows + rows * columns) * 8


def recording_result(names: list[str], capacity: int, text_names: frozenset[str] = frozenset()) -> Result:
    """Result.empty's room for `capacity` rows, in this process's recording file when the rows are
    worth a file (exported() then sends that file as it is). The next result made here takes the
    same memory: a process hands each result on (exported) before it records the next."""
    size = _bytes(capacity, len(names))
    if not hasattr(os, "memfd_create") or size < SHARED_FROM_BYTES:
        return Result.empty(names, capacity, text_names)
    if not _RECORDING or not size <= len(_RECORDING[0][1]) <= _SMALLEST_USE * size:
        while _RECORDING:
            os.close(_RECORDING.pop()[0])     # its mapping goes with the last array on it
        descriptor = os.memfd_create("armcosim-result", os.MFD_CLOEXEC)
        try:
            os.ftruncate(descriptor, size)
            mapping = mmap.mmap(descriptor, size, flags=mmap.MAP_SHARED | getattr(mmap, "MAP_POPULATE", 0),
                                prot=mmap.PROT_READ | mmap.PROT_WRITE)
        except BaseException:
            os.close(descriptor)
            raise
        _RECORDING.append((descriptor, mapping))
    mapping = _RECORDING[0][1]
    time = np.frombuffer(mapping, dtype=np.float64, count=capacity)
    values = np.frombuffer(mapping, dtype=np.float64, count=capacity * len(names),
                           offset=capacity * 8).reshape(capacity, len(names))
    return Result(names=list(names), time=time, values=values, rows=0, text_names=frozenset(text_names))


def exported(result: Result | None) -> tuple[Result | None, tuple[int, int] | None, int | None]:
    """(the result to pickle, the arrays' shape (rows, columns) or None, a memory file holding the
    arrays or None). The caller sends the descriptor and closes it."""
    if result is None or not hasattr(os, "memfd_create"):
        return result, None, None
    rows, columns = result.values.shape
    if _bytes(rows, columns) < SHARED_FROM_BYTES:
        return result, None, None
    shell = dataclasses.replace(result, time=None, values=None)
    if _RECORDING and _root(result.time) is _RECORDING[0][1] is _root(result.values):
        return shell, (rows, columns), os.dup(_RECORDING[0][0])   # recorded there: time, then the rows
    descriptor = os.memfd_create("armcosim-result", os.MFD_CLOEXEC)
    try:
        _transfer(os.pwritev, descriptor, [np.ascontiguousarray(result.time), np.ascontiguousarray(result.values)])
    except BaseException:
        os.close(descriptor)
        raise
    return shell, (rows, columns), descriptor


def imported(shell: Result, shape: tuple[int, int], descriptor: int) -> Result:
    """The Result of exported(), its arrays read from the memory file (the descriptor is closed here)."""
    rows, columns = shape
    time, values = np.empty(rows), np.empty((rows, columns))
    try:
        _transfer(os.preadv, descriptor, [time, values])
    finally:
        os.close(descriptor)
    return dataclasses.replace(shell, time=time, values=values)


def _root(array: np.ndarray) -> object:
    """The object whose memory an array views (through numpy's views and a memoryview)."""
    while isinstance(array, np.ndarray):
        array = array.base
    return array.obj if isinstance(array, memoryview) else array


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
