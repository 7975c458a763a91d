"""How ArmPose compiles its kernels (:mod:`armpose.kernel`, :mod:`armpose.sequence.kernels`)."""

from __future__ import annotations

import numba


def jit(**options):
    """Decorator: ``numba.njit(cache=True, nogil=True, **options)``.

    ``nogil`` lets the batch solver run chunks on several threads; ``cache`` stores the
    machine code in ``__pycache__`` next to the module (or ``NUMBA_CACHE_DIR``, or the user
    cache). Where numba finds no writable cache directory (a read-only install), the kernel
    is compiled once per process instead of failing at import.
    """
    def decorate(fn):
        try:
            return numba.njit(cache=True, nogil=True, **options)(fn)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return numba.njit(cache=False, nogil=True, **options)(fn)

    return decorate
