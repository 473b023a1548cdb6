"""The sim node's parameter schemas (defaults, units, bounds): the single source for the node, docs, launcher."""
import json

from arm_common.parameters import Param, ParameterError, control_period

# What every simulated system shares; `sim_schema(system)` adds the system parameter and the plant's own.
SIM_COMMON_PARAMETERS = (
    Param("command", "str", "policy", "command mode: zoh = a current per step; policy = the per-step law",
          choices=("zoh", "policy")),
    control_period(),
    Param("clock", "str", "lockstep", "lockstep: each step waits for its command (deterministic); realtime: "
          "the sim ticks on the wall clock every Ts and a command that misses its tick is not applied",
          choices=("lockstep", "realtime")),
    Param("realtime_thread", "bool", True, "clock=realtime: tick on a thread of its own that sleeps to absolute "
          "deadlines and takes the interpreter's lock at once (false: on an rclpy timer, queued behind the "
          "process's other callbacks)"),
    Param("realtime_priority", "int", 0, "clock=realtime with realtime_thread: the clock thread's SCHED_FIFO "
          "priority (0: normal scheduling; refused without CAP_SYS_NICE or an rtprio limit, said in the log)",
          min=0, max=99),
    Param("realtime_cpu", "int", -1, "clock=realtime with realtime_thread: the CPU the clock thread is pinned "
          "to (-1: any)", min=-1, max=1023),
    Param("realtime_gc", "str", "frozen", "clock=realtime: the garbage collector of the sim's process once the "
          "wall clock starts: normal, frozen (gc.freeze: what start-up made is never scanned again), "
          "disabled (frozen, and no collection until the run ends)", choices=("normal", "frozen", "disabled")),
    Param("duration", "float", 20.0, "simulated time of the run", "s", min=1e-6, max=1e5),
    Param("divergence_limit", "float", 1e4, "largest |state| before the run is declared diverged",
          "rad, rad/s", min=1.0, max=1e12),
    Param("wait_for_nodes", "str", "auto", "comma-separated node names that must announce themselves ready on "
          "/arm/ready before step 0; auto (nodes started by hand): every node that announces itself, once they "
          "close the loop (each topic one of them reads has a writer among them) and a recorder is among them; "
          "'': none"),
    Param("start_timeout_s", "float", 60.0, "longest wait for those nodes", "s", min=0.1, max=3600.0),
    Param("start_settle_s", "float", 0.0, "once they are ready, and every writer and reader of theirs and of the "
          "sim has matched what they declare (both sides of DDS matching), wait this long more before step 0",
          "s", min=0.0, max=60.0),
    Param("retransmit_s", "float", 0.5, "re-send the current state when no command came for this long",
          "s", min=0.01, max=60.0),
    Param("answer_timeout_s", "float", 10.0, "end the run when no command came for this long", "s",
          min=0.1, max=3600.0),
    Param("progress_every_s", "float", 5.0, "print a `progress k/N` line this often (`arm run` asks 0.5 s for "
          "its progress bar)", "s", min=0.05, max=3600.0),
    # What describes the run, for its recording (arm_common.run_description): only the launcher knew it.
    Param("scenario", "str", "", "the scenario this run is (for the analysis; '' when started by hand)"),
    Param("run_settings", "str", "{}", "the scenario's settings as JSON (for the analysis)"),
    Param("window", "float_array", [0.0, float("inf")], "the analysis window in simulated time ([0, inf]: the "
          "whole run)", "s", min=0.0, length=2, allow_inf=True),
    Param("urdf", "str", "", "simulate the arm of this URDF (a file, package://PACKAGE/PATH, or a built-in arm: "
          "docs/urdf.md) in place of the system's own model ('': the system's own); the urdf system always "
          "needs one"),
    Param("display_hz", "float", 30.0, "rate of the 3D view (/arm/markers, /arm/tracking_error, "
          "/arm/applied_current) in simulated time: a frame every round(1/(display_hz·Ts)) steps; 0: none", "Hz",
          min=0.0, max=1e4),
)


def system_parameter() -> Param:
    """The sim's `system` parameter: its choices are the registered systems (arm_common.system)."""
    from arm_common import system
    return Param("system", "str", "flex2", "plant model: a registered system", choices=system.names())


def sim_schema(system_name: str) -> tuple:
    """The sim's full schema for a system: the common parameters and the plant's own (ValueError: unknown)."""
    from arm_common import system
    return (system_parameter(),) + SIM_COMMON_PARAMETERS + system.get(system_name).load("sim_parameters")


def check_run_settings(c: dict) -> None:
    """ParameterError unless `run_settings` is a JSON object (the scenario's settings, for the recording)."""
    try:
        settings = json.loads(c["run_settings"])
    except ValueError:
        settings = None
    if not isinstance(settings, dict):
        raise ParameterError("run_settings", c["run_settings"], "a JSON object (the scenario's settings)")
