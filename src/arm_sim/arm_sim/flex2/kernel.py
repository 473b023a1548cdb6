"""flex2's sub-step loop and Jacobian compiled by numba: `arm_models.flex2.equations`' `substeps` (for
`ExponentialStepper`'s unlimited laws) and `jacobian`, with the model's own `rates` compiled into them.

Without fastmath the scalar arithmetic keeps CPython's IEEE operations and the matrix-vector products go to
BLAS as numpy's do: the same doubles as the Python path. The compiled code is cached in the __pycache__ beside
equations.py, or where numba falls back to when that is read-only (~/.cache/numba, or NUMBA_CACHE_DIR).
"""
import warnings

from numba import njit
from numba.extending import register_jitable

from arm_models.flex2 import equations

register_jitable(equations.rates)   # the loops' calls of `rates` compile it with them


def _compiled(function):
    try:
        return njit(cache=True)(function)
    except RuntimeError as e:   # no writable place for a cache: compile in every process (seconds) instead
        warnings.warn(f"{e}; set NUMBA_CACHE_DIR to a writable folder", RuntimeWarning, stacklevel=2)
        return njit(function)


substeps = _compiled(equations.substeps)
jacobian = _compiled(equations.jacobian)
