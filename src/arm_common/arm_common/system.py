"""The System interface: one object per arm, found through the `arm.systems` entry-point group.

A system declares everything the framework needs to run, simulate, recognise and analyse it. Its fields are
import paths ("module:attr", or "module" for a module) loaded on first use, so that listing the systems or
telling a recording's system imports no system's code. Register one in the `setup.py` of the package that
holds it:

    entry_points={"arm.systems": ["flex1 = arm_flex1.system:SYSTEM"]}

and every part of the framework (the sim's plant, the `system` parameter's choices, the launcher, the composed
layout, `arm list`, `arm sweep`, `arm analyze`, the conformance tests) finds it. Nothing else lists systems.

Fields (all but `name`, `description` and `joint_names` are import paths, or the objects themselves):
  plant           config dict -> plant (the simulator's plant protocol: `joint_names`, `motor_names`,
                  `supports_policy`, `initial_state()`, `step(x, law)`, `measure(x, current)`)
  sim_parameters  tuple of Param: the plant's own parameters, added to the sim's common ones
  nodes           settings dict -> list[NodeSpec]: the nodes of a run (the sim last), parameters unvalidated;
                  raises ParameterError for a bad setting
  twin            list[NodeSpec] (validated) -> arm_sim.twin.TwinRun: the same loop without middleware
  report          module with `analyse_recording(path, window=None, plots=True, out=None) -> dict` and
                  `markdown(report) -> str`
  scenarios       the (ament) package whose `scenarios/` folder holds the system's scenario files
  sweeps          {sweep name: import path of a study object (arm_analysis.study)}
  conformance     the settings of the short scenario that the conformance suite runs in every layout
  control         optional: an `arm_control.control_design.ControlDesign`, the arm's parts of arm_control's
                  generic reference, lqr_pid and feedforward nodes (their `system` parameter names the arm)
  robot_description  optional: config dict -> the URDF text of the simulated arm, published latched on
                  /robot_description (an arm from a URDF has one; a hand-written model has none)
  geometry        optional: config dict -> figure_of(positions) -> arm_common.arm_figure.ArmFigure, how the arm
                  looks at the /joint_states positions (the sim's 3D markers, the report's animation); a
                  system without one publishes no markers
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field, replace
from functools import lru_cache
from importlib.metadata import distribution, entry_points

from arm_common.parameters import validate

ENTRY_POINT_GROUP = "arm.systems"
URDF_SYSTEM = "urdf"   # the system that builds a plant from any URDF (arm_urdf)
# Settings that choose how a run is placed and launched, not what a node does: no node gets them.
LAUNCH_SETTINGS = ("compose", "layout", "foxglove", "foxglove_host", "foxglove_port",
                   "max_bag_size", "max_bag_duration")   # the last two: the recorder's (arm_recording.parameters)


@dataclass(frozen=True)
class NodeSpec:
    """One node of a run: the executable `ros2 run <package> <executable>` starts, its name and parameters."""
    package: str
    executable: str
    name: str
    params: dict
    schema: tuple = ()


@dataclass(frozen=True)
class Conformance:
    """The short run every layout and clock of the conformance suite makes of a system."""
    scenario: str
    settings: dict = field(default_factory=dict)
    realtime_settings: dict = field(default_factory=dict)   # added for clock=realtime (e.g. a longer Ts)


@dataclass(frozen=True)
class System:
    name: str
    description: str
    joint_names: tuple
    plant: str
    sim_parameters: str
    nodes: str
    twin: str
    report: str
    scenarios: str
    sweeps: dict = field(default_factory=dict)
    conformance: Conformance | None = None
    geometry: str = ""
    control: str = ""
    robot_description: str = ""

    def load(self, what: str):
        """The object behind one of the fields (`plant`, `nodes`, `twin`, `report`...): an import path, loaded
        now, or the object itself (a system made by a factory, such as arm_urdf's for a user's URDF)."""
        value = getattr(self, what)
        return load_path(value) if isinstance(value, str) else value

    def make_plant(self, config: dict):
        """The simulator's plant: the system's own, or, with a `urdf` given, the arm of that file (the `urdf`
        system's plant: a URDF of this arm in place of its hand-written model)."""
        if config.get("urdf") and self.name != URDF_SYSTEM:
            return get(URDF_SYSTEM).make_plant(config)
        return self.load("plant")(config)

    def resolve(self, settings: dict) -> list[NodeSpec]:
        """The nodes of a run with validated parameters (ParameterError names the first bad one)."""
        nodes = self.load("nodes")({k: v for k, v in settings.items() if k not in LAUNCH_SETTINGS})
        return [replace(n, params=validate(n.schema, n.params)) for n in nodes]

    def description_text(self, config: dict) -> str | None:
        """The URDF of the arm the sim runs for this configuration (None: a hand-written model, no file)."""
        if config.get("urdf") and self.name != URDF_SYSTEM:
            return get(URDF_SYSTEM).description_text(config)
        return self.load("robot_description")(config) if self.robot_description else None

    def figure_function(self, config: dict):
        """positions -> ArmFigure for this configuration (the `geometry` field), or None without one."""
        return self.load("geometry")(config) if self.geometry else None

    def simulate(self, settings: dict):
        """The run of these settings without middleware (the twin): an arm_sim.twin.TwinRun."""
        return self.load("twin")(self.resolve(settings))


def load_path(path: str):
    module, _, attr = path.partition(":")
    mod = importlib.import_module(module)
    return getattr(mod, attr) if attr else mod


class UnknownSystem(ValueError):
    pass


class BrokenSystem(ValueError):
    """A registered system whose package does not load: names the entry point, its target and its package."""


@lru_cache(maxsize=1)
def _entry_points() -> dict:
    """The `arm.systems` entry points by name, not loaded: naming the systems imports none of them."""
    return {ep.name: ep for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name)}


@lru_cache(maxsize=None)
def _loaded(name: str) -> System:
    ep = _entry_points()[name]
    where = f"system {ep.name!r} (entry point {ep.value} of package {ep.dist.name if ep.dist else '?'})"
    try:
        system = ep.load()
    except Exception as err:   # any fault of a user's package: one line naming it, not a traceback
        raise BrokenSystem(f"{where} does not load: {type(err).__name__}: {err}") from err
    if not isinstance(system, System) or system.name != ep.name:
        raise BrokenSystem(f"{where} is not a System named {ep.name!r}")
    return system


def registry() -> dict[str, System]:
    """Every installed system, by name (the `arm.systems` entry points), each loaded."""
    return {name: _loaded(name) for name in _entry_points()}


def loadable(warn=None) -> dict[str, System]:
    """The installed systems that load; `warn(line)` is told of each that does not (one broken package of a
    user's must not stop the others' runs)."""
    found = {}
    for name in _entry_points():
        try:
            found[name] = _loaded(name)
        except BrokenSystem as err:
            if warn is not None:
                warn(str(err))
    return found


def names() -> tuple[str, ...]:
    return tuple(_entry_points())


def get(name: str) -> System:
    """One system, loaded alone: a run of flex2 imports no other system's module."""
    if name not in _entry_points():
        raise UnknownSystem(f"unknown system {name!r}; installed: {', '.join(names()) or 'none'} "
                            f"(a system registers itself in the {ENTRY_POINT_GROUP!r} entry-point group)")
    return _loaded(name)


def sweeps() -> dict[str, str]:
    """Every study of every system: {sweep name: import path}."""
    return {name: path for system in registry().values() for name, path in system.sweeps.items()}


def by_joint_names(joint_names) -> System | None:
    """The system whose joints a /joint_states names (a recording made without our metadata): every one of its
    `joint_names` is there, and no other system's larger set is; None when that does not decide."""
    given = set(joint_names)
    # A system whose joints come from a file (an arm from a URDF) has no fixed set: it is recognised by name only.
    matches = sorted((s for s in registry().values() if s.joint_names and set(s.joint_names) <= given),
                     key=lambda s: -len(s.joint_names))
    if not matches or (len(matches) > 1 and len(matches[0].joint_names) == len(matches[1].joint_names)):
        return None
    return matches[0]


def node_factory(package: str, executable: str):
    """The node class behind `ros2 run <package> <executable>`: its console-script's `main.node_factory`.

    The composed layout builds every node from it, with `factory(cli_args=[...])`, as the process would."""
    scripts = [ep for ep in distribution(package).entry_points
               if ep.group == "console_scripts" and ep.name == executable]
    if not scripts:
        raise LookupError(f"package {package!r} has no executable {executable!r}")
    main = scripts[0].load()
    factory = getattr(main, "node_factory", None)
    if factory is None:
        raise LookupError(f"{package}/{executable}: its main has no node_factory (make it with main_for)")
    return factory


def resolve(name: str, settings: dict) -> list[NodeSpec]:
    """The validated nodes of a run of system `name` (System.resolve)."""
    return get(name).resolve(settings)


def simulate(name: str, settings: dict):
    """The twin's run of system `name` for these settings (System.simulate)."""
    return get(name).simulate(settings)
