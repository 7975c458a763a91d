"""Frames in chunks over threads: the compiled stages release the GIL, so chunks of one
batch run in parallel (:func:`armpose.solver.batch.solve_batch`,
:func:`armpose.solver.uncertainty.propagate`)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, TypeVar

T = TypeVar("T")
DEFAULT_THREADS = min(os.cpu_count() or 1, 4)
# With the kernel, 4096–65536 measured alike on 2 cores (within noise); 8192 keeps the
# fixed cost of a chunk (≈ 50 µs of Python and numpy calls) under 1 % and still splits
# mid-size batches over the threads.
CHUNK_FRAMES = 8192


def over_chunks(n: int, run: Callable[[int, int], T], threads: int | None = None,
                chunk_frames: int | None = None) -> list[T]:
    """``run(a, b)`` for the chunks ``[a, b)`` of ``range(n)`` (one ``(0, 0)`` when n = 0)
    of ``chunk_frames`` (default :data:`CHUNK_FRAMES`), on up to ``threads`` threads
    (default :data:`DEFAULT_THREADS`); results in chunk order."""
    chunk_frames = chunk_frames or CHUNK_FRAMES
    bounds = [(a, min(a + chunk_frames, n)) for a in range(0, n, chunk_frames)] or [(0, 0)]
    workers = min(threads or DEFAULT_THREADS, len(bounds))
    if workers <= 1:
        return [run(a, b) for a, b in bounds]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda bound: run(*bound), bounds))
