"""numba's `njit` with its on-disk cache (beside the source, or where numba falls back to when that is
read-only: ~/.cache/numba, or NUMBA_CACHE_DIR), and without it where no folder is writable. The compiled code
lets go of the GIL: in real time the sim's clock thread integrates while the executor thread runs the nodes'
callbacks on the other core (the same doubles: only the lock changes)."""
import hashlib
import warnings
from pathlib import Path

from numba import njit


def compiled(function, depends_on=()):
    """`function` compiled and cached. `depends_on`: the modules whose functions it compiles in from other files.
    numba drops a cache when the function's own file changes, not when one of those does, so their sources'
    hash is kept beside the cache and a new hash empties it."""
    try:
        dispatcher = njit(cache=True, nogil=True)(function)
    except RuntimeError as e:   # no writable place for a cache: compile in every process (seconds) instead
        warnings.warn(f"{e}; set NUMBA_CACHE_DIR to a writable folder", RuntimeWarning, stacklevel=2)
        return njit(nogil=True)(function)
    if depends_on:
        _empty_when_changed(dispatcher, depends_on)
    return dispatcher


def _empty_when_changed(dispatcher, modules) -> None:
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in modules)).hexdigest()
    cache = dispatcher._cache     # numba's FunctionCache: `cache_path` and `flush` (its index emptied)
    stamp = Path(cache.cache_path) / f"{_function_name(dispatcher)}.sources"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    cache.flush()
    try:
        stamp.write_text(digest)
    except OSError:   # a cache without its stamp is emptied again by the next process: slower, never stale
        pass


def _function_name(dispatcher) -> str:
    py_func = dispatcher.py_func
    return f"{py_func.__module__}.{py_func.__qualname__}"
