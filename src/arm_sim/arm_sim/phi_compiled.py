"""`arm_sim.phi` compiled by numba, its helpers with it."""
from numba.extending import register_jitable

from arm_sim import phi
from arm_sim.compiled import compiled

for helper in (phi.product, phi.balancing, phi.phi_functions_balanced):
    register_jitable(helper)

phi_functions = compiled(phi.phi_functions)
