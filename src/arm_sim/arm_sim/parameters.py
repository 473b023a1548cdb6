"""The sim node's parameter schemas (defaults, units, bounds): the single source for the node, docs, launcher."""
from arm_common.parameters import Param

# Table 2 of seed 000: the flex2 model, declared once for every node that holds a model (sim, controllers).
FLEX2_MODEL_PARAMETERS = (
    Param("variant", "str", "published", "flex2 model variant (docs/flex2-model.md)",
          choices=("published", "physical")),
    Param("m1", "float", 1.0, "mass at the end of link 1", "kg", min=1e-6, max=1e3),
    Param("m2", "float", 1.0, "mass at the end of link 2", "kg", min=1e-6, max=1e3),
    Param("L1", "float", 0.8, "length of link 1", "m", min=1e-4, max=10.0),
    Param("L2", "float", 0.8, "length of link 2", "m", min=1e-4, max=10.0),
    Param("k_s", "float", 450.0, "joint stiffness", "N·m/rad", min=0.0, max=1e8),
    Param("b_s", "float", 510.0, "joint damping", "N·m·s/rad", min=0.0, max=1e8),
    Param("k_a", "float", 6.0, "link viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("b_v", "float", 0.02, "motor viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("J", "float", 0.0002, "motor inertia", "kg·m²", min=1e-9, max=1e3),
    Param("k_t", "float", 0.8, "motor torque constant", "N·m/A", min=1e-6, max=1e3),
    Param("g", "float", 9.8, "gravity", "m/s²", min=0.0, max=100.0),
)

FLEX2_SIM_PARAMETERS = FLEX2_MODEL_PARAMETERS + (
    Param("substeps", "int", 10, "exponential-Euler sub-steps per control period", min=1, max=10000),
)

# What every simulated system shares; `plants.sim_schema(system)` adds the plant's own parameters.
SIM_COMMON_PARAMETERS = (
    Param("system", "str", "flex2", "plant model", choices=("flex2", "rpp", "rrr")),
    Param("command", "str", "policy", "command mode: zoh = a current per step; policy = the per-step law",
          choices=("zoh", "policy")),
    Param("Ts", "float", 1e-3, "control period", "s", min=1e-7, max=0.1),
    Param("clock", "str", "lockstep", "lockstep: each step waits for its command (deterministic); realtime: "
          "the sim ticks on the wall clock every Ts and a command that misses its tick is not applied",
          choices=("lockstep", "realtime")),
    Param("duration", "float", 20.0, "simulated time of the run", "s", min=1e-6, max=1e5),
    Param("divergence_limit", "float", 1e4, "largest |state| before the run is declared diverged",
          "rad, rad/s", min=1.0, max=1e12),
    Param("wait_for_nodes", "str", "", "comma-separated node names that must announce themselves ready on "
          "/arm/ready before step 0"),
    Param("start_timeout_s", "float", 60.0, "longest wait for those nodes", "s", min=0.1, max=3600.0),
    Param("start_settle_s", "float", 0.5, "once they are ready, wait this long before step 0 so that the writers "
          "have matched the readers that matched them (a late-joining reader can miss samples: Fast-DDS#3822)",
          "s", min=0.0, max=60.0),
    Param("retransmit_s", "float", 0.5, "re-send the current state when no command came for this long",
          "s", min=0.01, max=60.0),
    Param("answer_timeout_s", "float", 10.0, "end the run when no command came for this long", "s",
          min=0.1, max=3600.0),
)
SIM_PARAMETERS = SIM_COMMON_PARAMETERS + FLEX2_SIM_PARAMETERS   # the default system's full schema
