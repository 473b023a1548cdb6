"""arm_sim.phi compiled by numba (arm_sim.phi_compiled): the doubles of the Python it is compiled from."""
import numpy as np

from arm_sim import phi
from arm_sim.phi_compiled import phi_functions


def test_the_compiled_code_gives_the_doubles_of_the_python_it_is_compiled_from(stiff_badly_scaled,
                                                                                flex2_closed_loops):
    for A in [stiff_badly_scaled(11), *flex2_closed_loops]:
        compiled, python = phi_functions(A), phi.phi_functions(A)
        assert all(np.array_equal(c, p) for c, p in zip(compiled, python))


def test_it_is_compiled_cached_and_releases_the_interpreter_lock():
    assert phi_functions.py_func is phi.phi_functions
    assert phi_functions.targetoptions["nogil"] and phi_functions._cache.__class__.__name__ == "FunctionCache"


def test_the_results_are_new_contiguous_arrays():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    p1, p2 = phi_functions(A)
    assert p1.flags.c_contiguous and p2.flags.c_contiguous and not np.shares_memory(p1, A)
    assert A.tolist() == [[-1.0, 2.0], [0.0, -3.0]]          # the input is left as it was
    # an upper-triangular A: φ1's diagonal is (e^a − 1)/a of its diagonal
    assert np.allclose(np.diag(p1), [np.expm1(-1.0) / -1.0, np.expm1(-3.0) / -3.0], rtol=1e-14, atol=0)
