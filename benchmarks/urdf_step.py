"""Per-step cost of the URDF arm (arm_urdf.plant) and of the laws designed from its model, in one process.

    eval "$(./arm env)"; python benchmarks/urdf_step.py [--rounds 5] [--steps 200] [--json]
    python benchmarks/urdf_step.py --base /tmp/base     # this tree against another checkout (git clone it)
    python benchmarks/urdf_step.py --profile panda/rk4  # where one case's step spends its time (cProfile)

Plants, one control period Ts = 1 ms from the same start (the arm released 0.1 rad off its initial pose, the
currents held at zero, so it moves): flex1, flex2 (its `physical` variant) and rrr (the textbook inertia)
hand-written and through their URDFs, and the Panda rigid and series-elastic; each URDF plant with RK4 and with
exponential sub-steps (flex2 exponential only: its rotor mode is beyond RK4's reach), 10 sub-steps (rrr: 4, its
`max_substep`). Beside each URDF plant its numerics floor: the Pinocchio ABA calls of its step alone (4 a
sub-step for RK4, 1 for exponential), at a fixed state. Laws, one call each on the Panda 0.05 rad off its
reference: lqr (discrete, at Ts), pd_gravity, computed_torque, the feedforward node's gravity current, and the
reference node's x̃ and its rate (panda-move's quintic, mid-move).

Every round times every case once, in turn, so that a change of the machine's load touches them all: the table
gives each case's median CPU µs per step and its ratio to its reference (the hand-written plant, or the floor),
the ratio taken within each round, then the median. With --base, each round runs this tree and the base
checkout alternately, each in a child process importing its own code, and compares the two: the ratio this/base
per case, and a 2000-step closed-loop trajectory of each URDF twin (panda-move rigid and elastic under lqr, the
rigid Panda under pd_gravity and computed_torque, flex2-point through flex2's URDF, urdf-point on rrr's) with
its largest difference, which is 0 when the two compute the same doubles. Figures only, never pass/fail.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

PERIOD = 1e-3
OFFSET = 0.1       # rad: the plants' start off their initial pose
LAW_OFFSET = 0.05  # rad: the laws' state off their reference
PANDA_START = (0.0, -0.785398163, 0.0, -2.35619449, 0.0, 1.57079632679, 0.785398163)   # panda-move's
PANDA_GOAL = (0.5, -0.3, 0.2, -2.0, 0.1, 1.8, 0.6)
TRAJECTORIES = {   # name: (system, scenario, settings), 2000 steps each
    "panda-move rigid lqr": ("urdf", "panda-move", {}),
    "panda-move elastic lqr": ("urdf", "panda-move", {"urdf": "panda-elastic"}),
    "panda-move rigid pd_gravity": ("urdf", "panda-move", {"controller": "pd_gravity"}),
    "panda-move rigid computed_torque": ("urdf", "panda-move", {"controller": "computed_torque"}),
    "flex2-point physical urdf=flex2": ("flex2", "flex2-point", {"variant": "physical", "feedforward": "physical",
                                                                 "urdf": "flex2", "duration": 2.0}),
    "urdf-point rrr": ("urdf", "urdf-point", {"urdf": "rrr", "q0": [0.0, 0.0, 0.0], "set_point": [0.6, -0.4, 0.8],
                                              "duration": 2.0}),
}


class Plant:
    """One control period of a sim's plant per tick, from the same start each round."""

    def __init__(self, system_name: str, settings: dict, shift: bool = False):
        from arm_common import system
        from arm_common.motor_law import MotorLaw
        from arm_common.parameters import validate
        from arm_sim.parameters import sim_schema
        settings = dict(settings)
        integrator = settings.pop("integrator", None)   # a hand-written arm's sim has no setting for it
        config = validate(sim_schema(system_name), {"command": "zoh", "Ts": PERIOD, **settings})
        if integrator is not None:
            config["integrator"] = integrator
        self.plant = system.get(system_name).make_plant(config)
        self.x0 = np.array(self.plant.initial_state(), dtype=float)
        if shift:   # a plant whose start no setting moves: its positions, x[0::2]
            self.x0[0::2] += OFFSET
        self.law = MotorLaw(current=np.zeros(len(self.plant.motor_names)))
        self.reset()

    def reset(self) -> None:
        self.x = self.x0.copy()

    def tick(self) -> None:
        self.x = self.plant.step(self.x, self.law)


class AbaFloor:
    """A URDF plant's step with everything but Pinocchio taken out: its ABA calls, at its start."""

    def __init__(self, plant: Plant):
        import pinocchio as pin
        arm = plant.plant.arm
        self.aba = pin.aba
        self.model = pin.buildModelFromXML(arm.description.rigid_body_xml())
        self.data = self.model.createData()
        n = arm.link_count
        self.q, self.v = plant.x0[0:2 * n:2].copy(), plant.x0[1:2 * n:2].copy()
        self.tau = np.zeros(n)
        self.calls = plant.plant.substeps * (4 if plant.plant.integrator == "rk4" else 1)

    def reset(self) -> None:
        pass

    def tick(self) -> None:
        for _ in range(self.calls):
            self.aba(self.model, self.data, self.q, self.v, self.tau)


class Law:
    """One call of a law designed for the Panda (the currents of one step), 0.05 rad off its reference."""

    def __init__(self, urdf: str, controller: str):
        from arm_control.model_based.computed_torque import ComputedTorque
        from arm_control.model_based.lqr import Lqr
        from arm_control.model_based.pd_gravity import PdGravity
        from arm_control.model_based.protocol import gravity_current, link_positions, reference_state
        from arm_urdf.configured_arm import arm_from_config
        arm = arm_from_config({"urdf": urdf, "payload_mass": 2.0})
        self.x_ref = reference_state(arm, PANDA_GOAL, np.full(arm.link_count, 0.1))
        self.x = self.x_ref + np.where(np.arange(arm.state_size) % 2 == 0, LAW_OFFSET, 0.0)
        acceleration = np.full(arm.link_count, 0.2)
        if controller == "lqr":
            law = Lqr(arm, PANDA_GOAL, feedforward="none", Ts=PERIOD)
            self.call = lambda: law.current(self.x, self.x_ref)
        elif controller == "pd_gravity":
            law = PdGravity(arm, PANDA_GOAL)
            self.call = lambda: law.current(self.x, self.x_ref)
        elif controller == "computed_torque":
            law = ComputedTorque(arm, PANDA_GOAL)
            self.call = lambda: law.current(self.x, self.x_ref, acceleration)
        elif controller == "feedforward":   # the feedforward node's law (arm_urdf.control.feedforward)
            self.call = lambda: gravity_current(arm, link_positions(self.x_ref, arm))
        else:   # the reference node's: panda-move's quintic, mid-move
            from arm_urdf import control
            move = {"urdf": urdf, "payload_mass": 2.0, "reference": "point", "q0": list(PANDA_START),
                    "set_point": list(PANDA_GOAL), "move_start": 0.2, "move_time": 1.0, "trajectory": ""}
            self.call = lambda: control.CONTROL.reference(move, 0.7)

    def reset(self) -> None:
        pass

    def tick(self) -> None:
        self.call()


def cases() -> dict:
    """name -> (object with reset() and tick(), the name of the case its ratio is to, or None)."""
    out = {}
    for arm, system_name, settings in (("flex1", "flex1", {"x0": [OFFSET, 0.0, OFFSET, 0.0], "substeps": 10}),
                                       ("flex2", "flex2", {"variant": "physical", "substeps": 10}),
                                       ("rrr", "rrr", {"q0": [OFFSET, OFFSET, OFFSET]})):
        shift = arm == "flex2"
        out[f"{arm}/hand-written"] = (Plant(system_name, settings, shift), None)
        for integrator in ("rk4", "exponential") if arm != "flex2" else ("exponential",):
            plant = Plant(system_name, {**settings, "urdf": arm, "integrator": integrator}, shift)
            out[f"{arm}/{integrator}"] = (plant, f"{arm}/hand-written")
            out[f"{arm}/{integrator} floor"] = (AbaFloor(plant), None)
    for urdf in ("panda", "panda-elastic"):
        for integrator in ("rk4", "exponential"):
            plant = Plant("urdf", {"urdf": urdf, "q0": list(PANDA_START), "integrator": integrator, "substeps": 10,
                                   "payload_mass": 2.0}, shift=True)
            out[f"{urdf}/{integrator}"] = (plant, f"{urdf}/{integrator} floor")
            out[f"{urdf}/{integrator} floor"] = (AbaFloor(plant), None)
        for controller in ("lqr", "pd_gravity", "computed_torque", "feedforward", "reference"):
            out[f"{urdf} law/{controller}"] = (Law(urdf, controller), None)
    return out


def cpu_us_per_tick(case, steps: int) -> float:
    case.reset()
    case.tick()                       # the first call apart (a cache, a compiled kernel)
    t0 = time.process_time()
    for _ in range(steps):
        case.tick()
    return (time.process_time() - t0) / steps * 1e6


def measure_rounds(named: dict, rounds: int, steps: int) -> list[dict]:
    """Per round, every case's CPU µs per tick, the cases in turn."""
    return [{name: cpu_us_per_tick(case, steps) for name, (case, _) in named.items()} for _ in range(rounds)]


def summary(named_refs: dict, per_round: list[dict]) -> dict:
    """Per case: the median µs, and the median of its per-round ratio to its reference."""
    out = {}
    for name, ref in named_refs.items():
        values = [r[name] for r in per_round]
        row = {"us": statistics.median(values), "runs": values}
        if ref is not None:
            row["reference"] = ref
            row["ratio"] = statistics.median(r[name] / r[ref] for r in per_round)
        out[name] = row
    return out


def report_lines(table: dict, title: str) -> list[str]:
    lines = [title, f"  {'case':34s} {'µs/step':>10s}   ratio to"]
    for name, row in table.items():
        ratio = f"{row['ratio']:6.2f} × {row['reference']}" if "ratio" in row else ""
        lines.append(f"  {name:34s} {row['us']:10.1f}   {ratio}")
    return lines


# --- this tree against a base checkout ------------------------------------------------------------------------

def trajectories(out: Path) -> None:
    """Each URDF twin's 2000-step run, its arrays saved for the comparison."""
    from arm_common.scenarios import load
    from arm_common.system import simulate
    arrays = {}
    for k, (name, (system_name, scenario, settings)) in enumerate(TRAJECTORIES.items()):
        run = simulate(system_name, load(scenario).with_overrides(settings).settings)
        for field, value in (("t", run.t), ("x", run.x), ("current", run.current),
                             ("x_ref", run.extra.get("x_ref", np.zeros(0)))):
            arrays[f"{k}:{field}"] = np.asarray(value, dtype=float)
    np.savez(out, **arrays)


def child_env(base: Path | None) -> dict:
    """This tree's environment, or the same with the base checkout's packages ahead on sys.path."""
    env = dict(os.environ)
    if base is not None:
        packages = sorted(str(p) for p in (base / "src").iterdir() if (p / p.name).is_dir())
        env["PYTHONPATH"] = os.pathsep.join(packages + [env.get("PYTHONPATH", "")])
    return env


def child(base: Path | None, *args: str) -> dict:
    done = subprocess.run([sys.executable, __file__, "--child", *args], env=child_env(base), capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def compare_trajectories(this: Path, base: Path) -> dict:
    """Per trajectory: its steps, the largest |this − base| over every array, and whether every bit is equal."""
    a, b = np.load(this), np.load(base)
    out = {}
    for k, name in enumerate(TRAJECTORIES):
        fields = [key for key in a.files if key.startswith(f"{k}:")]
        same_shapes = all(a[f].shape == b[f].shape for f in fields)
        out[name] = {"steps": len(a[f"{k}:t"]) - 1, "bitwise_equal": same_shapes and all(
                         a[f].tobytes() == b[f].tobytes() for f in fields),
                     "max_abs_difference": max(float(np.max(np.abs(a[f] - b[f]), initial=0.0)) for f in fields)
                     if same_shapes else float("inf")}
    return out


def against_base(base: Path, rounds: int, steps: int) -> dict:
    this_rounds, base_rounds = [], []
    for _ in range(rounds):
        this_rounds.append(child(None, "--steps", str(steps)))
        base_rounds.append(child(base, "--steps", str(steps)))
    names = list(this_rounds[0]["us"])
    ratios = {n: statistics.median(t["us"][n] / b["us"][n] for t, b in zip(this_rounds, base_rounds)) for n in names}
    with tempfile.TemporaryDirectory() as folder:
        child(None, "--trajectory", f"{folder}/this.npz")
        child(base, "--trajectory", f"{folder}/base.npz")
        compared = compare_trajectories(Path(f"{folder}/this.npz"), Path(f"{folder}/base.npz"))
    return {"this_us": {n: statistics.median(r["us"][n] for r in this_rounds) for n in names},
            "base_us": {n: statistics.median(r["us"][n] for r in base_rounds) for n in names},
            "ratio_this_over_base": ratios, "trajectories": compared,
            "code": {"this": this_rounds[0]["code"], "base": base_rounds[0]["code"]}}


def base_lines(r: dict, rounds: int) -> list[str]:
    lines = [f"this tree against the base, {rounds} interleaved rounds (CPU µs per step, medians)",
             f"  this: {r['code']['this']}", f"  base: {r['code']['base']}",
             f"  {'case':34s} {'base':>10s} {'this':>10s}  this/base"]
    for name, ratio in r["ratio_this_over_base"].items():
        lines.append(f"  {name:34s} {r['base_us'][name]:10.1f} {r['this_us'][name]:10.1f}  {ratio:6.2f}")
    lines.append("2000-step trajectories, this against the base:")
    for name, c in r["trajectories"].items():
        lines.append(f"  {name:34s} {c['steps']} steps, max |difference| {c['max_abs_difference']:.3g}, "
                     f"bitwise equal: {c['bitwise_equal']}")
    return lines


def profile(named: dict, name: str, steps: int) -> None:
    import cProfile
    import pstats
    case = named[name][0]
    case.reset()
    case.tick()
    profiler = cProfile.Profile()
    profiler.runcall(lambda: [case.tick() for _ in range(steps)])
    pstats.Stats(profiler).sort_stats("tottime").print_stats(12)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200, help="steps (or calls) per case and round")
    ap.add_argument("--base", type=Path, help="a checkout of the code to compare against")
    ap.add_argument("--profile", metavar="CASE", help="cProfile one case instead (a name of the table)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--trajectory", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.rounds < 1 or a.steps < 1:
        print(f"urdf_step: --rounds = {a.rounds} and --steps = {a.steps}: allowed integers >= 1", file=sys.stderr)
        return 2
    if a.base is not None and not (a.base / "src" / "arm_urdf").is_dir():
        print(f"urdf_step: --base {a.base} holds no src/arm_urdf: allowed a checkout of this repository",
              file=sys.stderr)
        return 2
    if a.child:
        import arm_urdf.plant as where
        if a.trajectory is not None:
            trajectories(a.trajectory)
            print(json.dumps({"code": where.__file__}))
        else:
            print(json.dumps({"us": measure_rounds(cases(), 1, a.steps)[0], "code": where.__file__}))
        return 0
    if a.base is not None:
        r = against_base(a.base, a.rounds, a.steps)
        print(json.dumps(r) if a.json else "\n".join(base_lines(r, a.rounds)))
        return 0
    named = cases()
    if a.profile is not None:
        if a.profile not in named:
            print(f"urdf_step: --profile {a.profile!r}: allowed one of {', '.join(named)}", file=sys.stderr)
            return 2
        profile(named, a.profile, a.steps)
        return 0
    table = summary({n: ref for n, (_, ref) in named.items()}, measure_rounds(named, a.rounds, a.steps))
    print(json.dumps(table) if a.json else "\n".join(report_lines(
        table, f"per-step cost, {a.rounds} interleaved rounds of {a.steps} steps (CPU µs, medians)")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
