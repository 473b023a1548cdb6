"""flex2's control step compiled by numba: `arm_flex2.equations`' sub-step loop and Jacobian, with the
model's own `rates`, and the refresh of φ1 and φ2 (`arm_sim.phi`) where the state drifts, in one call that
holds no interpreter lock (`ExponentialStepper` for unlimited laws).

One call a step matters in real time: a step whose transient refreshes φ ten times went back to Python for
each refresh, and each return waited for the lock behind the executor thread's callbacks.

Without fastmath the scalar arithmetic keeps CPython's IEEE operations and the matrix-vector products go to
BLAS as numpy's do: the same doubles as the Python path. The compiled code is cached in the __pycache__ beside
each source, or where numba falls back to when that is read-only (~/.cache/numba, or NUMBA_CACHE_DIR).
"""
from numba.extending import register_jitable

from arm_flex2 import equations
from arm_sim import phi, phi_compiled
from arm_sim.compiled import compiled

register_jitable(equations.rates)   # the loops' calls of `rates` compile it with them

substeps = compiled(equations.substeps)
jacobian = compiled(equations.jacobian)
_phi_functions = phi_compiled.phi_functions


def step(c, eps, z, taus, h, phi1, phi2, point, tolerance, current, gain, reference, rate, feedback, ramp_direction):
    """The sub-steps of one control step on z in place, φ refreshed at each drifted state as
    `ExponentialStepper._refresh` does: W = ∂f/∂x − B K (`feedback`, None for a zoh law), φ of hW, the
    operating point moved to z in place. `ramp_direction` is B K ṙ (None: no ramp), whose h² φ2 product is
    the sub-steps' ramp. Returns (φ1, φ2, refreshes)."""
    ramp = None if ramp_direction is None else h * h * (phi2 @ ramp_direction)
    refreshes = 0
    j = substeps(c, z, 0, taus, h, phi1, ramp, point, tolerance, current, gain, reference, rate)
    while j < taus.shape[0]:
        W = jacobian(c, z, eps)
        if feedback is not None:
            W = W - feedback
        phi1, phi2 = _phi_functions(h * W)
        point[:] = z
        refreshes += 1
        if ramp_direction is not None:
            ramp = h * h * (phi2 @ ramp_direction)
        j = substeps(c, z, j, taus, h, phi1, ramp, point, tolerance, current, gain, reference, rate)
    return phi1, phi2, refreshes


step = compiled(step, depends_on=(equations, phi))
