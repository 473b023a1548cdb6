"""Every command block of the README runs as written, each block through a fresh `bash` that first loads the
README's environment line, from the repository's root, with the bags, the caches and the logs in a folder of
the test; and the command line it lists is the one `arm --help` gives.

As written, with these substitutions, each said here and applied by `as_run`:
- every `arm run` gets `--set duration=0.2` (0.2 s of simulated time; a command that sets its own duration of
  at most 2 s keeps it), and the notebook's `arm_bringup.run` a duration of 0.2: CI runs the README's commands
  shorter;
- `./arm test` collects one test file instead of running the suite (this test is part of that suite), and
  `./arm test src/arm_flex1/test` collects flex1's tests (CI runs them anyway);
- `path/to/my_arm.urdf` is this repository's URDF of rrr (`src/arm_urdf/urdf/rrr.urdf`), an arm of three
  joints like the README's;
- `bags/flex2-point_<time>` is the bag of the README's first run, and `--window 15 20` (inside the README's
  20 s, outside the test's 0.2 s) is `--window 0.1 0.2`.
The sweeps run only with `-m slow` (each is minutes), shortened in the same way. Blocks that act on a run
started beside them (`arm watch`, `ros2 topic echo`) skip, and so does the one that needs the controller
tutorial's package: test_watch_ends.py and test_tutorials.py run those.
"""
import re

import pytest

from stack_helpers import REPO
from user_shell import ENV_LINE, bash_blocks, run_block, shortened_run

README = (REPO / "README.md").read_text()
SHORT = "0.2"
ONE_TEST_FILE = "src/arm_bringup/test/test_cli.py"


def as_run(command: str, tmp, bag=None) -> str:
    """The README's command as this test runs it (the substitutions of the module's docstring)."""
    if command.startswith("./arm run "):
        command = shortened_run(command, SHORT)
    elif command.startswith(("./arm sweep ", "arm sweep ")):
        command += f" --set duration={SHORT} --no-plots"
    elif command == "./arm test":
        command = f"./arm test -q --collect-only {ONE_TEST_FILE}"
    elif command.startswith("./arm test "):
        command = command.replace("./arm test ", "./arm test -q --collect-only ", 1)
    command = command.replace("path/to/my_arm.urdf", str(REPO / "src/arm_urdf/urdf/rrr.urdf"))
    if bag is not None:
        command = command.replace("bags/flex2-point_<time>", str(bag)).replace("--window 15 20", "--window 0.1 0.2")
    return command


BLOCKS = dict(bash_blocks(README))
FIRST = "./arm run flex2-point"
# Blocks by what they start with: a README edit that moves a block keeps its test, one that changes it shows here.
SETTINGS = "./arm run flex2-point --set controller=pd"
ANALYZE = "arm analyze bags/flex2-point_<time>"
OWN_ARM = "./arm run flex1-step"
URDF_ARM = "./arm run urdf-hold --set urdf=path/to/my_arm.urdf"
SWEEPS = "./arm sweep flex1-weights"
SKIPPED = {
    "arm watch --domain 7": "acts on a run started beside it: test_watch_ends.py runs `arm watch` so, and "
                            "`ros2 topic echo` needs ros2cli",
    "./arm run flex2-point --set controller_node=my_controllers/link_pd":
        "needs the controller tutorial's package: test_tutorials.py builds it and runs this command",
}


def _block(prefix: str, exact: bool = False) -> list[str]:
    found = [commands for commands in BLOCKS.values()
             if (commands[0] == prefix if exact else commands[0].startswith(prefix))]
    assert len(found) == 1, f"no single README bash block starts with {prefix!r}"
    return found[0]


def test_every_bash_block_of_the_readme_has_a_test():
    known = (SETTINGS, ANALYZE, OWN_ARM, URDF_ARM, SWEEPS, *SKIPPED)
    for line, commands in BLOCKS.items():
        assert commands[0] == FIRST or any(commands[0].startswith(prefix) for prefix in known), \
            f"README line {line}: {commands[0]}"
    assert ENV_LINE in README


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """The README's first block (the two commands), as written but shorter: its bag serves the later blocks."""
    tmp = tmp_path_factory.mktemp("readme")
    commands = _block(FIRST, exact=True)
    assert commands == [FIRST, "./arm test"]
    proc = run_block([as_run(c, tmp) for c in commands], tmp)
    bags = sorted((tmp / "bags").glob("flex2-point_*"))
    return tmp, proc, bags


def test_the_two_commands(first_run):
    tmp, proc, bags = first_run
    assert len(bags) == 1 and (bags[0] / "report.json").is_file() and (bags[0] / "errors_position.png").is_file()
    assert "| e1 |" in proc.stdout and f"{ONE_TEST_FILE}::" in proc.stdout
    # On a pipe: progress as lines, the last at 100 %, and a word before the analysis.
    assert "progress: step 200/200 (100.0 %)" in proc.stderr and "analysing the recording" in proc.stderr


def test_the_settings_block_runs_as_written(tmp_path):
    commands = _block(SETTINGS)
    run_block([as_run(c, tmp_path) for c in commands], tmp_path)
    reports = sorted((tmp_path / "bags").glob("*/report.json"))
    assert len(reports) == len(commands)


def test_the_analyze_block_reads_the_first_run(first_run):
    tmp, _, bags = first_run
    proc = run_block([as_run(c, tmp, bags[0]) for c in _block(ANALYZE)], tmp)
    assert "| e1 |" in proc.stdout and '"errors"' in proc.stdout
    assert len(list(bags[0].glob("analysis_*"))) >= 1


def test_the_notebook_block_reads_that_run_and_runs_another(first_run):
    tmp, _, bags = first_run
    lines = README.split("```python\n", 1)[1].split("```", 1)[0]
    code = lines.replace('"bags/flex2-point_<time>"', repr(str(bags[0]))).replace('"duration": 5.0', f'"duration": {SHORT}')
    assert code.count(str(bags[0])) == 1 and f'"duration": {SHORT}' in code   # both substitutions were made
    # Each expression line is printed, as a notebook would show it.
    code = "\n".join(line if line.startswith(("from ", "import ")) or re.match(r"^\w[\w, ]* = ", line)
                     else f"print({line.split('#')[0].strip()})" for line in code.splitlines() if line.strip())
    (tmp / "notebook.py").write_text(code + "\n")
    proc = run_block([f"python {tmp / 'notebook.py'}"], tmp)
    assert "flex2" in proc.stdout and "'signed'" in proc.stdout
    assert re.search(r"^0 \S*/flex2-point_\S* \{'max_abs'", proc.stdout, flags=re.M), proc.stdout  # run.exit_code, ...


def test_the_own_arm_block_runs_as_written(tmp_path):
    proc = run_block([as_run(c, tmp_path) for c in _block(OWN_ARM)], tmp_path)
    assert len(list((tmp_path / "bags").glob("flex1-step_*/report.json"))) == 1
    assert "src/arm_flex1/test/test_model.py::" in proc.stdout


def test_the_urdf_block_runs_as_written(tmp_path):
    commands = _block(URDF_ARM)
    assert len(commands) == 2
    run_block([as_run(c, tmp_path) for c in commands], tmp_path)
    reports = {p.parent.name.split("_")[0]: p for p in (tmp_path / "bags").glob("*/report.json")}
    assert sorted(reports) == ["urdf-hold", "urdf-point"]


@pytest.mark.slow
def test_the_sweeps_block_runs_as_written(tmp_path):
    commands = _block(SWEEPS)
    run_block([as_run(c, tmp_path) + f" --out {tmp_path / f'sweep{i}'}" for i, c in enumerate(commands)], tmp_path,
              timeout=3600)
    assert all((tmp_path / f"sweep{i}" / "summary.md").is_file() for i in range(len(commands)))


@pytest.mark.parametrize("prefix", sorted(SKIPPED))
def test_a_block_that_another_test_runs(prefix):
    _block(prefix)
    pytest.skip(SKIPPED[prefix])


def command_line() -> list[str]:
    """The `arm ...` lines of the README's command-line synopsis."""
    block = README.split("## Command line\n```\n", 1)[1].split("```", 1)[0]
    return [line.split("#")[0].strip() for line in block.splitlines() if line.startswith("arm ")]


def test_the_command_line_synopsis_is_what_arm_help_gives(tmp_path):
    """Every subcommand the README lists exists, with every option it shows, and nothing `arm --help` lists is
    left out of the README."""
    lines = command_line()
    commands = [line.split()[1] for line in lines]
    helps = run_block([f"arm {name} --help; echo '=== {name}'" for name in commands] + ["arm --help"], tmp_path)
    said = dict(zip(commands, helps.stdout.split("=== ")))
    for line, name in zip(lines, commands):
        for option in re.findall(r"--[a-z][a-z-]*", line):
            assert option in said[name], f"`arm {name}` has no {option} (README: {line})"
    listed = re.search(r"\{([a-z,]+)\}", helps.stdout.rsplit("=== ", 1)[-1]).group(1).split(",")
    assert sorted(listed) == sorted(commands), (listed, commands)


def test_the_environment_line_then_the_commands_of_the_readme_prose(tmp_path):
    """`eval "$(./arm env)"` then `arm list` in a fresh shell, as the README's prose says."""
    for command in ("arm list", ENV_LINE):
        assert f"`{command}`" in README, command
    proc = run_block(["arm list"], tmp_path)
    assert "flex2-point" in proc.stdout and "flex1-weights" in proc.stdout
