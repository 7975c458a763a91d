"""Process-wide tuning for long-running ArmPose processes (the server, benchmarks).

:func:`warm_up` runs the compiled (numba) kernels once, so that the first call a server
answers does not pay for loading them from numba's cache (≈ 0.1–0.3 s) or for compiling
them when there is no cache yet (≈ 7 s on a fresh clone).

glibc serves every allocation above 128 KiB with a fresh ``mmap`` and returns it to the
kernel when freed, so each of the batch solver's chunk-sized temporaries costs page
faults on every call. Raising the mmap and trim thresholds keeps that memory in the heap
for reuse: measured here, the batch solver's CPU time per frame falls by about a third.
It is a process-wide setting, so the library never does it on import; ``armpose serve``
does it at start, and anyone may call :func:`tune_allocator` (or set the environment
variables ``MALLOC_MMAP_THRESHOLD_`` and ``MALLOC_TRIM_THRESHOLD_``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import time

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 64 * 1024 * 1024   # glibc's maximum for the mmap threshold on 64-bit
TRIM_THRESHOLD_BYTES = 256 * 1024 * 1024


def tune_allocator() -> bool:
    """Raise glibc's mmap/trim thresholds; False when the C library is not glibc."""
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))


def warm_up(spec) -> float:
    """Run the solver's and the Viterbi decoder's kernels once on a short synthetic
    sequence (whole-sequence and online decoding); returns the time it took [s].

    Args:
        spec: the served :class:`armpose.model.spec.ArmModelSpec`.
    """
    from armpose.sequence import OnlineDecoder, decode
    from armpose.sequence.evaluation import gesture_recording

    t0 = time.perf_counter()
    rec = gesture_recording(spec, 0, n_frames=8, sigma_px=1.0)  # solve_batch, with covariances
    decode(spec, rec.solution, rec.timestamps_s, "viterbi")
    online = OnlineDecoder(spec, "viterbi", lag=2)
    online.push(rec.solution, rec.timestamps_s)
    online.finish()
    return time.perf_counter() - t0

