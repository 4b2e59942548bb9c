"""The executors' work for one chunk of a sweep (``ChunkWork``): the chunk's task into a reused
output buffer (or a shared slot), its checksums, and its fields written by the worker itself
or compressed there, for the main process to store."""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .chunks import Chunk


def _free(buffers: dict[str, np.ndarray]) -> bool:
    # nothing but the pool refers to these arrays: no chunk's fields are views of them
    return all(sys.getrefcount(a) <= _FREE_REFS for a in buffers.values())


_FREE_REFS = max(sys.getrefcount(a) for a in {"probe": np.empty(1)}.values())
_MAX_BUFFERS = 8


def output_buffers(state: dict, rows: int, nx: int, specs: dict) -> dict[str, np.ndarray]:
    """Output arrays (rows, nx, *extra) for a task, reused from ``state`` when no result
    still refers to them (a dask worker may hold a few results until they are fetched):
    fresh whole-chunk arrays cost page faults on every task."""
    pool = state.setdefault("buffers", {}).setdefault((rows, nx, tuple(specs)), [])
    for buffers in pool:
        if _free(buffers):
            return buffers
    buffers = {name: np.empty((rows, nx, *s.extra), dtype=s.dtype) for name, s in specs.items()}
    if len(pool) < _MAX_BUFFERS:
        pool.append(buffers)
    return buffers


@dataclass(frozen=True)
class ChunkWork:
    """The executors' work for a sweep: run ``task`` on rows r0:r1 into a reused buffer (or
    the shared ``slot``), add the chunk's checksums, and write its fields through the
    ``sink`` of the worker's state when there is one (the worker writes its own chunks into
    the result file). Returns the Chunk, with its fields unless they were written or are in
    the slot."""

    task: Callable
    rows: int
    nx: int
    specs: dict
    checksum: bool = True  # in memory (iter_chunks) there is nothing to check later
    packer: Any = None  # a store.Packer: compress the fields here, in parallel, for the main process to store

    def __call__(self, r0: int, r1: int, state: dict, slot: int | None = None) -> Chunk:
        from .checksums import checksums

        if slot is not None:
            out = state["slots"].views(slot)
        else:
            out = output_buffers(state, self.rows, self.nx, self.specs)
        chunk = self.task(r0, r1, out)
        if self.checksum:
            chunk.crc = checksums([chunk.fields[name] for name in self.specs], list(chunk.rows().values()))
        sink = state.get("sink")
        if self.packer is not None:
            chunk.packed = self.packer.pack(state, chunk.fields)
            chunk.fields = {}
        elif sink is not None:
            sink.write(r0, chunk.fields)
            chunk.fields = {}
        elif slot is not None:
            chunk.fields = {}  # the data is in the shared slot
        return chunk
