"""flex2's sub-step loop and Jacobian compiled by numba: `arm_models.flex2.equations`' `substeps` (for
`ExponentialStepper`'s unlimited laws) and `jacobian`, with the model's own `rates` compiled into them.

Without fastmath the scalar arithmetic keeps CPython's IEEE operations and the matrix-vector products go to
BLAS as numpy's do: the same doubles as the Python path. The compiled code is cached in the __pycache__ beside
equations.py, or where numba falls back to when that is read-only (~/.cache/numba, or NUMBA_CACHE_DIR).
"""
from numba.extending import register_jitable

from arm_models.flex2 import equations
from arm_sim.compiled import compiled

register_jitable(equations.rates)   # the loops' calls of `rates` compile it with them

substeps = compiled(equations.substeps)
jacobian = compiled(equations.jacobian)
