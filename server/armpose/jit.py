"""How ArmPose compiles its kernels (:mod:`armpose.solver` stages, :mod:`armpose.sequence.kernels`).

numba's on-disk cache keys a function on the source of the file that defines it only. The
solver's kernel is cut into stages over several files (and reads constants defined in
others), so a change to a stage would leave a stale kernel in the cache. Every cached
function therefore also carries :data:`SOURCE_DIGEST`, a hash of every file whose code or
constants the kernels compile in: change one and every kernel recompiles.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent
# Files whose functions or module constants end up in compiled code.
KERNEL_SOURCES = (*sorted((_PACKAGE / "solver").glob("*.py")), _PACKAGE / "jit.py",
                  _PACKAGE / "sequence" / "kernels.py", _PACKAGE / "sequence" / "joint_space.py")
SOURCE_DIGEST = hashlib.sha256(b"".join(p.read_bytes() for p in KERNEL_SOURCES if p.is_file())).hexdigest()


def _stamp_with_digest(dispatcher) -> None:
    """Make the cache of ``dispatcher`` depend on :data:`SOURCE_DIGEST` as well as on its
    own file (numba's private cache index; skipped if numba changes it)."""
    cache = getattr(dispatcher, "_cache", None) or getattr(dispatcher, "cache", None)
    cache_file = getattr(cache, "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, SOURCE_DIGEST)


def jit(**options):
    """Decorator: ``numba.njit(cache=True, nogil=True, **options)``.

    ``nogil`` lets the batch solver run chunks on several threads; ``cache`` stores the
    machine code in ``__pycache__`` next to the module (or ``NUMBA_CACHE_DIR``, or the user
    cache). Where numba finds no writable cache directory (a read-only install), the kernel
    is compiled once per process instead of failing at import.
    """
    def decorate(fn):
        try:
            dispatcher = numba.njit(cache=True, nogil=True, **options)(fn)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return numba.njit(cache=False, nogil=True, **options)(fn)
        _stamp_with_digest(dispatcher)
        return dispatcher

    return decorate


def stage(fn):
    """A kernel stage: a scalar function compiled into its callers (``inline='always'``:
    numba inlines it at the IR level, so cutting the kernel into stages costs no calls)."""
    return numba.njit(inline="always", nogil=True, cache=False)(fn)


def vectorize(fn):
    """Decorator: a numpy ufunc of a scalar function, compiled for the argument types of
    its first call (numba's DUFunc; cached as :func:`jit` is, with :data:`SOURCE_DIGEST`).
    Lazy, so that importing the library loads no ufunc it does not use."""
    try:
        ufunc = numba.vectorize(cache=True, nopython=True)(fn)
    except RuntimeError:  # no writable cache directory
        return numba.vectorize(cache=False, nopython=True)(fn)
    _stamp_with_digest(getattr(ufunc, "_dispatcher", None))
    return ufunc
