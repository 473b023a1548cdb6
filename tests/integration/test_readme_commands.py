"""Every command block of the README runs as written, each block through a fresh `bash` that first loads the
README's environment line, from the repository's root, with the bags and the rrr cache in a folder of the test.

As written, with these substitutions, each said here and applied by `as_run`:
- every `arm run` gets `--set duration=0.2` (0.2 s of simulated time; a command that sets its own duration of
  at most 2 s keeps it): the README's runs take 20 s, CI runs the same commands shorter;
- `./arm test` collects one test file instead of running the suite (this test is part of that suite);
- rrr's optimising case gets 2 DE generations of 8 members and 2 SLSQP iterations (`opt_*`), not 40 of 60;
- commands that write into the repository (`params_export`, `params_doc`) write into the test's folder;
- `middleware_floor.py` runs 1 s of its smallest topology instead of 5 topologies of 10 s.
The sweeps of the README run only with `-m slow` (each is minutes: rrr-table4 21 runs, flex2-drive 15, ...),
shortened in the same way. Blocks that need what this machine lacks (Docker, other machines, ros2cli) skip, and
so do those that act on a stack started beside them (`ros2 param set`, `ros2 node list`, nodes by hand).
"""
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import REPO

README = (REPO / "README.md").read_text()
ENV_LINE = 'eval "$(./arm env)"'
SHORT = "0.2"
FEW_GENERATIONS = "--set opt_generations=2 --set opt_population=8 --set opt_polish_iterations=2"


def bash_blocks() -> list[tuple[int, list[str]]]:
    """(line of the fence, its commands) of every ```bash block: comments dropped, continuations joined."""
    blocks, lines = [], README.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() == "```bash":
            start, body, i = i + 1, [], i + 1
            while lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            text = "\n".join(body).replace("\\\n", " ")
            commands = [re.sub(r"\s+#\s.*$", "", c).strip() for c in text.splitlines() if not c.startswith("#")]
            blocks.append((start, [re.sub(r"\s+", " ", c) for c in commands if c]))
        i += 1
    return blocks


def as_run(command: str, tmp: Path) -> str:
    """The README's command as this test runs it (the substitutions of the module's docstring)."""
    if command.startswith("./arm run "):
        setting = re.search(r"--set duration=([0-9.]+)", command)
        if setting is None:
            command += f" --set duration={SHORT}"
        elif float(setting.group(1)) > 2:
            command = command.replace(setting.group(0), f"--set duration={SHORT}")
        if "rrr-square" in command and "case=1h" in command:
            command += " " + FEW_GENERATIONS
    elif command.startswith(("./arm sweep ", "arm sweep ")):
        command += f" --set duration={SHORT} --no-plots"
        if "rrr-table4" in command:
            command += " " + FEW_GENERATIONS.replace("opt_polish_iterations=2", "opt_polish_iterations=0")
    elif command == "./arm test":
        command = "./arm test -q --collect-only tests/core/test_commands.py"
    return command


def fresh_environment() -> dict:
    """A new user's login shell: none of this project's variables (the environment line must bring them all);
    no ROS_DOMAIN_ID, so `arm run` picks a free one."""
    keep = ("HOME", "USER", "LOGNAME", "LANG", "LC_ALL", "TMPDIR", "TERM")
    return {**{k: os.environ[k] for k in keep if k in os.environ}, "PATH": "/usr/local/bin:/usr/bin:/bin"}


def run_block(commands: list[str], tmp: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    """The commands in one fresh bash, after the README's environment line; stops at the first that fails."""
    env = fresh_environment()
    env.update(ARM_BAGS_DIR=str(tmp / "bags"), ARM_CACHE_DIR=str(tmp / "cache"), ARM_LOG_DIR=str(tmp / "logs"))
    script = "set -e\n" + ENV_LINE + "\n" + "\n".join(commands) + "\n"
    proc = subprocess.run(["bash", "-c", script], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)
    said = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{script}\nended {proc.returncode}:\n{said[-4000:]}"
    assert "Traceback" not in said, said[-4000:]
    return proc


BLOCKS = dict(bash_blocks())
# Blocks by what they start with: a README edit that moves a block keeps its test, one that changes it shows here.
SKIPPED = {
    "dask scheduler --host 10.0.0.5": "needs a scheduler and workers on other machines; test_dask_sweep.py runs "
                                      "the same `dask scheduler`, `dask worker` and `arm sweep --scheduler` on "
                                      "127.0.0.1",
}
NEEDS_DOCKER = "ROS_DOMAIN_ID=42 docker compose up"
# "With a full ROS 2 install": the colcon build by hand rebuilds the workspace every other test uses (`./arm
# build`, the first thing CI's `./arm test` does, runs the same colcon build), so it runs with -m slow only.
BUILD_BY_HAND = "colcon build --symlink-install"
# ros2cli and launch are not installable here. The launch block stands alone; the others act on a stack
# started beside them (their section says how), which is the ROS tools' own tests' work.
LAUNCH = "ros2 launch arm_bringup flex2.launch.py"
NEEDS_A_RUNNING_STACK = ("ros2 run arm_recording recorder", "ROS_DOMAIN_ID=33 ros2 node list",
                         "ros2 param set /current_driver current_limit 5.0")


def _block(prefix: str, exact: bool = False) -> list[str]:
    found = [commands for commands in BLOCKS.values()
             if (commands[0] == prefix if exact else commands[0].startswith(prefix))]
    assert len(found) == 1, f"no single README bash block starts with {prefix!r}"
    return found[0]


def _quick(commands: list[str]) -> list[str]:
    return [c for c in commands if "arm sweep " not in c]


def _sweeps(commands: list[str]) -> list[str]:
    return [c for c in commands if "arm sweep " in c]


FIRST = "./arm run flex2-point"
# The other blocks whose runs CI runs (the electrical block's sweep, the rrr block's, are the slow test's).
CI_BLOCKS = ("./arm run flex2-point --set controller=pd", "./arm run flex2-point --set command=zoh --set gains=dlqr",
             "./arm run flex2-point --set clock=realtime", "./arm run flex2-point --set realtime_priority=80",
             "./arm run rrr-square --set case=1a")


def test_every_bash_block_of_the_readme_has_a_test():
    for line, commands in BLOCKS.items():
        known = (*CI_BLOCKS, *SKIPPED, NEEDS_DOCKER, BUILD_BY_HAND, LAUNCH, *NEEDS_A_RUNNING_STACK)
        assert commands[0] == FIRST or any(commands[0].startswith(prefix) for prefix in known), \
            f"README line {line}: {commands[0]}"
    assert ENV_LINE in README


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """The README's first block (the two commands), as written but shorter: its bag serves the notebook block."""
    tmp = tmp_path_factory.mktemp("readme")
    commands = _block(FIRST, exact=True)
    assert commands == [FIRST, "./arm test"]
    proc = run_block([as_run(c, tmp) for c in commands], tmp)
    bags = sorted((tmp / "bags").glob("flex2-point_*"))
    return tmp, proc, bags


def test_the_two_commands(first_run):
    tmp, proc, bags = first_run
    assert len(bags) == 1 and (bags[0] / "report.json").is_file() and (bags[0] / "errors_position.png").is_file()
    assert "| e1 |" in proc.stdout and "tests/core/test_commands.py::" in proc.stdout
    # On a pipe: progress as lines, the last at 100 %, and a word before the analysis.
    assert "progress: step 200/200 (100.0 %)" in proc.stderr and "analysing the recording" in proc.stderr


def test_the_notebook_block_reads_that_run(first_run):
    tmp, _, bags = first_run
    lines = README.split("```python\n", 1)[1].split("```", 1)[0]
    code = re.sub(r'load\("bags/[^"]+"\)', f"load({str(bags[0])!r})", lines)
    assert code != lines   # the README's example path was replaced by the run's
    # Each expression line is printed, as a notebook would show it.
    code = "\n".join(line if line.startswith(("from ", "rec =")) else f"print({line.split('#')[0].strip()})"
                     for line in code.splitlines() if line.strip())
    (tmp / "notebook.py").write_text(code + "\n")
    proc = run_block([f"python {tmp / 'notebook.py'}"], tmp)
    assert "flex2" in proc.stdout and "'errors'" in proc.stdout


@pytest.mark.parametrize("prefix", CI_BLOCKS)
def test_a_block_runs_as_written(prefix, tmp_path):
    """Each block's runs (its sweep, if it has one, is the slow test below)."""
    commands = _block(prefix)
    run_block([as_run(c, tmp_path) for c in _quick(commands)], tmp_path)
    assert len(list((tmp_path / "bags").glob("*/report.json"))) == len(_quick(commands))


@pytest.mark.slow
@pytest.mark.parametrize("command", [c for commands in BLOCKS.values() for c in _sweeps(commands)
                                     if "--scheduler" not in c])
def test_a_sweep_of_the_readme_runs(command, tmp_path):
    run_block([as_run(command, tmp_path) + f" --out {tmp_path / 'sweep'}"], tmp_path, timeout=3600)
    assert (tmp_path / "sweep" / "summary.md").is_file()


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("docker") is None, reason="Docker is not installed here")
def test_the_compose_block(tmp_path):
    run_block(_block(NEEDS_DOCKER), tmp_path, timeout=3600)


@pytest.mark.slow
def test_the_build_by_hand(tmp_path):
    run_block(_block(BUILD_BY_HAND), tmp_path)


@pytest.mark.skipif(shutil.which("ros2") is None, reason="ros2cli and launch are not installed here")
def test_the_launch_block(tmp_path):
    commands = _block(LAUNCH)
    run_block([f"cd {tmp_path}"] + [c.replace("arm analyze ", f"{REPO}/arm analyze ") for c in commands], tmp_path)


@pytest.mark.parametrize("prefix", NEEDS_A_RUNNING_STACK)
def test_a_block_that_acts_on_a_running_stack(prefix):
    _block(prefix)
    pytest.skip("acts on a stack started beside it (ros2cli; not installed here)" if shutil.which("ros2") is None
                else "acts on a stack started beside it: the ROS tools' tests run it that way")


@pytest.mark.parametrize("prefix", sorted(SKIPPED))
def test_a_block_that_needs_other_machines(prefix):
    _block(prefix)
    pytest.skip(SKIPPED[prefix])


def test_the_environment_line_then_the_python_commands_of_the_readme(tmp_path):
    """`eval "$(./arm env)"` then `arm list`, and the README's Python commands, in a fresh shell."""
    written = ["arm list", "python benchmarks/middleware_floor.py", "python benchmarks/realtime_floor.py",
               "python -m arm_bringup.params_export flex2-point src/arm_bringup/params/flex2-point",
               "python -m arm_bringup.params_doc docs/parameters.md"]
    for command in written:
        assert f"`{command}`" in README or f"{command}`" in README, command
    export = tmp_path / "params"
    proc = run_block(["arm list",
                      "python benchmarks/middleware_floor.py --seconds 1 --variants chain_only",
                      "python benchmarks/realtime_floor.py --seconds 0.5 --rounds 1",
                      f"python -m arm_bringup.params_export flex2-point {export}",
                      f"python -m arm_bringup.params_doc {tmp_path / 'parameters.md'}"], tmp_path)
    assert "flex2-point" in proc.stdout and "chain_only" in proc.stdout
    assert "alone" in proc.stdout and "beside Python" in proc.stdout and "(of 500)" in proc.stdout
    # What they wrote (that the committed files equal it is test_parameters_doc's and the launch tests' check).
    assert {p.name for p in export.glob("*.yaml")} >= {"sim.yaml", "lqr_pid.yaml", "current_driver.yaml"}
    assert "| `Ts` |" in (tmp_path / "parameters.md").read_text()
