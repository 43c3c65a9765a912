"""How the ILS kernels are compiled: numba, cached on disk where a cache can be written.

``kernel`` is ``numba.njit(cache=True)``: the compiled machine code of an entry point (with
the helpers it calls compiled into it) is stored next to its source, in ``__pycache__`` (or,
where that folder cannot be written, in numba's user-wide cache or ``NUMBA_CACHE_DIR``), so
only a machine's first run compiles (tens of seconds of CPU); later processes load the code
in well under a second. Where no cache location can be written numba refuses ``cache=True``
when the function is defined; ``kernel`` then compiles without a cache (every process pays
the compile) and logs one warning saying so, instead of failing the import.

numba keys a cached entry point on its own source file only, not on the files of the
helpers it calls. So each module with cached entry points that call helpers of another
module carries ``HELPER_SOURCES``, a digest of those helper files (``helper_digest``);
``tests/test_ils_kernel_cache.py`` fails when it is stale, and updating it changes the
entry points' file, which makes numba recompile them.
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

from numba import njit

log = logging.getLogger(__name__)

_warned = False


def kernel(fn, *, _njit=njit):
    """``njit(cache=True)(fn)``, or ``njit(fn)`` with a warning where caching is refused."""
    global _warned
    try:
        return _njit(cache=True)(fn)
    except RuntimeError as exc:  # numba: "cannot cache function ...: no locator available"
        if not _warned:
            log.warning("numba cannot cache the ILS kernels (%s); compiling them in every "
                        "process (set NUMBA_CACHE_DIR to a writable folder to cache them)",
                        exc)
            _warned = True
        return _njit(fn)


def helper_digest(*names: str) -> str:
    """The first 16 hex digits of SHA-256 over the named files of this package, in order."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in names:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]
