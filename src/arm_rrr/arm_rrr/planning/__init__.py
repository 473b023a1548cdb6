"""The square-path task and its redundancy resolution for the planar RRR arm (system ``rrr``), pure numpy/scipy.

Source: G. C. de Oliveira's final project (UFSCar 2022; docs/sources.md), sections 2.5, 3 and 4, appendices F-I;
see docs/rrr.md. One module a job:

- ``square_task``: the square and the orientation profile in time (eqs 36-40), the source's time grid;
- ``redundancy_resolution``: the joint accelerations at one instant, local (eqs 41-56) or with the orientation
  prescribed (eqs 23-29);
- ``rollouts``: those integrated along the path as the source does, in batches;
- ``trajectory`` and ``torque_metrics``: a planned trajectory and Table 4's metrics (eq 60);
- ``planner``: the trajectory of one resolution with every input given (what the reference node plans);
- ``table4_cases``, ``objectives``, ``optimiser``, ``optimum_cache``: the cases, what their optimiser
  minimises, how, and where the optima are kept;
- ``case_runner``: one case from its definition to its trajectory.

``run_case`` and ``plan`` are the planner's entry points, importable from here.
"""
from arm_rrr.planning.case_runner import run_case
from arm_rrr.planning.planner import plan

__all__ = ["run_case", "plan"]
