"""flex2 implementability: can the published controller run as a plain sampled loop, and what a sampled design
achieves. `study` runs the whole study and writes it; its parts:

- `linear_limit`: the largest Ts at which the zoh closed loop of the published K is Schur-stable along the
  reference, from the model's linearisations;
- `measured_limit`: the same limit measured on the stack's twin, by bisection;
- `dlqr_sweep`: the dlqr design in zoh mode, one run per Ts;
- `report`, `summary`, `plot`: implementability.md, its conclusions, implementability.png.
"""
