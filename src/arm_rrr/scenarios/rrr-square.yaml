# rrr (docs/sources.md): the 3-DOF planar arm draws the 0.5 m square in 2 s; a Table 4 case resolves the redundancy.
name: rrr-square
system: rrr
description: "rrr square path, one case of Table 4 (1a-1h, 2a-2h, 3, 4, 5a-5c); computed torque + PD, zoh, 1 ms"
settings:
  case: 1a                   # 1a..1h, 2a..2h (local), 3, 4 (global), 5a..5c (non-redundant)
  k: null                    # gravity weight; null: the case's (0, or optimised)
  alpha_1a_deg: null         # initial orientation [deg]; null: the case's (0/15/30, or optimised)
  mass_matrix: textbook      # the planner's inertia: textbook | published (appendix F's M11, for Table 4)
  Ts: 0.001                  # planning step = control period [s]
  duration: 2.0              # planned time [s] (the square takes 2 s)
  omega_n: 30.0              # computed-torque PD: error natural frequency [rad/s]
  zeta: 1.0                  #   and damping
  k_t: 1.0                   # motor torque constant [N m/A]
  current_limit: .inf        # drive current limit [A]
  opt_generations: 40        # optimising cases: differential-evolution generations,
  opt_population: 60         #   about this many members per generation,
  opt_polish_iterations: 30  #   SLSQP iterations afterwards (0: none),
  opt_seed: 0                #   and the DE seed
window: [0.0, 2.0]
