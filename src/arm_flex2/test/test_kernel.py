"""The simulator's compiled flex2 sub-steps (arm_flex2.kernel) against the Python path they shortcut: the
same steps and Jacobian refreshes for zoh and policy laws of both variants, and limited laws left to Python."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_flex2 import gains as fg
from arm_flex2 import equations
from arm_flex2 import model as fm
from arm_flex2 import kernel
from arm_flex2.plant import Flex2Plant
from arm_sim.stiff_step import ExponentialStepper

RNG = np.random.default_rng(29)
OPERATING = np.array([np.pi / 3, 0.0, np.pi / 2, 0.0, np.pi / 3, 0.0, np.pi / 2, 0.0])
SCALE = np.array([0.3, 3.0, 0.3, 3.0, 0.3, 3.0, 0.3, 3.0])


def python_stepper(p, Ts=1e-3, substeps=10):
    return ExponentialStepper(fm.derivative_function(p), lambda x: fm.jacobian(p, x), fm.input_matrix(p),
                              Ts, substeps)


def random_law(p, command):
    if command == "zoh":
        return MotorLaw(current=RNG.normal(size=2) * 50)
    K = fg.orient_gain(fg.PUBLISHED_K, *fg.operating_linearisation(p))
    rate = RNG.normal(size=8) * SCALE if RNG.random() < 0.5 else np.zeros(8)   # with and without a ramp
    return MotorLaw(current=RNG.normal(size=2) * 50, gain=K * (1 + 0.1 * RNG.normal(size=K.shape)),
                    reference=OPERATING + RNG.normal(size=8) * SCALE, reference_rate=rate)


@pytest.mark.parametrize("variant", fm.VARIANTS)
@pytest.mark.parametrize("command", ("zoh", "policy"))
def test_the_compiled_path_steps_as_the_python_path(variant, command):
    p = fm.Flex2Params(variant=variant)
    for _ in range(8):
        compiled, python = Flex2Plant(p, 1e-3, 10).stepper, python_stepper(p)
        x_compiled = x_python = OPERATING + RNG.normal(size=8) * SCALE
        law = random_law(p, command)
        for _ in range(5):      # the cache of φ carried from step to step, a new law every other step
            x_compiled, x_python = compiled.step(x_compiled, law), python.step(x_python, law)
            np.testing.assert_allclose(x_compiled, x_python, rtol=1e-12, atol=1e-12)
            law = random_law(p, command) if RNG.random() < 0.5 else law
        assert compiled.jacobian_updates == python.jacobian_updates > 0


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_compiled_equations_and_jacobian_are_the_models_doubles(variant):
    """Scalar code without fastmath keeps CPython's IEEE operations: equal bit for bit, not just close."""
    p = fm.Flex2Params(variant=variant, m2=0.3, L2=0.2)
    c = equations.constants(p)
    for _ in range(50):
        x = RNG.normal(size=8) * np.array([2, 20, 2, 20, 2, 50, 2, 50])
        np.testing.assert_array_equal(kernel.jacobian(c, x, fm.JACOBIAN_EPS), fm.jacobian(p, x))


def test_a_limited_law_takes_the_python_path():
    p = fm.Flex2Params()
    stepper = Flex2Plant(p, 1e-3, 10).stepper
    calls = []
    compiled = stepper._kernel
    stepper._kernel = lambda *args: calls.append(1) or compiled(*args)
    law = random_law(p, "policy")
    limited = MotorLaw(current=law.current, gain=law.gain, reference=law.reference,
                       reference_rate=law.reference_rate, current_limit=40.0)
    x = OPERATING + RNG.normal(size=8) * SCALE
    np.testing.assert_array_equal(stepper.step(x, limited), python_stepper(p).step(x, limited))
    assert calls == []
    stepper.step(x, law)
    assert calls


CHILD = """
import json, numpy as np
from arm_common.motor_law import MotorLaw
from arm_flex2 import model as fm
from arm_flex2 import kernel
from arm_flex2.plant import Flex2Plant
stepper = Flex2Plant(fm.Flex2Params(), 1e-3, 10).stepper
stepper.step(np.zeros(8), MotorLaw(current=np.ones(2)))
print(json.dumps({name: len(getattr(kernel, name).stats.cache_misses) for name in ("step", "jacobian")}))
"""


def test_a_second_process_loads_the_compiled_code_from_the_cache():
    """numba caches nothing it cannot key to a file (a jitted function passed as an argument, a closure):
    the kernel must come from the cache, not from a compilation of seconds in every process."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    for _ in range(2):      # the first may compile (a cold cache), the second must not
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == {"step": 0, "jacobian": 0}


DEPENDENCY = "def helper():\n    return {value}\n"
USER = """
from numba.extending import register_jitable
import dependency
from arm_sim.compiled import compiled
register_jitable(dependency.helper)

def answer():
    return dependency.helper()

answer = compiled(answer, depends_on=(dependency,))
print(answer(), len(answer.stats.cache_misses))
"""


def test_a_change_to_a_compiled_in_module_recompiles_its_caller(tmp_path):
    """numba keys a cache to its function's own file: the kernel's step compiles in the equations and φ from
    other files, and `depends_on` must make a change to them reach the cached machine code (without it the
    third run below loads the stale code and answers 1)."""
    (tmp_path / "user.py").write_text(USER)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}

    def run():
        out = subprocess.run([sys.executable, str(tmp_path / "user.py")], env=env, capture_output=True, text=True,
                             check=True, cwd=tmp_path)
        value, misses = out.stdout.split()
        return int(value), int(misses)

    (tmp_path / "dependency.py").write_text(DEPENDENCY.format(value=1))
    assert run() == (1, 1)     # compiled and cached
    assert run() == (1, 0)     # from the cache
    (tmp_path / "dependency.py").write_text(DEPENDENCY.format(value=2))
    assert run() == (2, 1)     # the dependency changed: compiled again, not the stale cache
    assert run() == (2, 0)
