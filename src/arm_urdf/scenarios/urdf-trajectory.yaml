# An arm from a URDF follows a joint-space trajectory given as a file (one row per time: t, then the positions).
name: urdf-trajectory
system: urdf
description: "any URDF arm follows a joint-space trajectory from a CSV or YAML file"
settings:
  urdf: rrr
  controller: computed_torque
  reference: trajectory
  trajectory: package://arm_urdf/scenarios/rrr-wave.csv
  Ts: 0.001
  duration: 3.0
window: [0.0, .inf]
