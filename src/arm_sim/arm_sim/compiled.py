"""numba's `njit` with its on-disk cache (beside the source, or where numba falls back to when that is
read-only: ~/.cache/numba, or NUMBA_CACHE_DIR), and without it where no folder is writable. The compiled code
lets go of the GIL: in real time the sim's clock thread integrates while the executor thread runs the nodes'
callbacks on the other core (the same doubles: only the lock changes)."""
import warnings

from numba import njit


def compiled(function):
    try:
        return njit(cache=True, nogil=True)(function)
    except RuntimeError as e:   # no writable place for a cache: compile in every process (seconds) instead
        warnings.warn(f"{e}; set NUMBA_CACHE_DIR to a writable folder", RuntimeWarning, stacklevel=2)
        return njit(nogil=True)(function)
