"""The two tutorials as a new user follows them: docs/adding-a-system.md's geared pendulum and
docs/adding-a-controller.md's link PD are built from the pages' own code blocks, in a workspace of the test's
own overlaid on ours, registered, and run through `./arm run` with the pages' commands.

As written, with these substitutions, each applied here:
- `~/arm_ws` is a folder of the test (the tutorials' workspace);
- every `./arm run` gets `--set duration=0.2` (a duration of at most 2 s is kept), as in the README's test;
- the parameter reference is written into the test's folder, not over docs/parameters.md.
A file a page gives in full (a fenced block under its **`path`**) is written where the page says, under
`~/arm_ws/src/`; a wrong snippet (a QoS, an import, a schema) fails the build or the run here. The conformance
suite over the new system, and the divergence the controller page warns of, run with `-m slow`.
"""
import json
import re

import pytest

from stack_helpers import REPO
from user_shell import bash_blocks, files_of, run_block, shortened_run

SYSTEM_PAGE = (REPO / "docs" / "adding-a-system.md").read_text()
CONTROLLER_PAGE = (REPO / "docs" / "adding-a-controller.md").read_text()
EXAMPLE = REPO / "docs" / "examples" / "link_pd_node.py"


def as_run(command: str, ws) -> str:
    command = command.replace("~/arm_ws", str(ws))
    if command.startswith("./arm run "):
        command = shortened_run(command)
    return command


def block(page: str, first: str) -> list[str]:
    found = [commands for _, commands in bash_blocks(page) if commands[0].startswith(first)]
    assert len(found) == 1, f"no single bash block starts with {first!r}"
    return found[0]


def write_files(page: str, ws) -> list[str]:
    files = files_of(page)
    assert files, "the page gives no file in full"
    for path, text in files.items():
        target = ws / "src" / path
        assert target.parent.is_dir(), f"{path}: the page's own commands did not make its folder"
        target.write_text(text)
    return sorted(files)


RUN = {SYSTEM_PAGE: ('eval "$(./arm env)"', "(cd ~/arm_ws && colcon build", "python -m arm_bringup.params_doc",
                     "./arm test tests/integration/test_conformance.py"),
       CONTROLLER_PAGE: ('eval "$(./arm env)"', "(cd ~/arm_ws && colcon build")}


def test_every_bash_block_of_the_tutorials_is_run_here():
    for page, prefixes in RUN.items():
        for line, commands in bash_blocks(page):
            assert any(commands[0].startswith(p) for p in prefixes), f"line {line}: {commands[0]}"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """~/arm_ws with both tutorials' packages, made by the pages' commands and code blocks, built and sourced."""
    tmp = tmp_path_factory.mktemp("tutorials")
    ws = tmp / "arm_ws"
    # adding-a-system.md: the folders, then every file the page gives
    run_block([as_run(c, ws) for c in block(SYSTEM_PAGE, 'eval "$(./arm env)"')], tmp)
    system_files = write_files(SYSTEM_PAGE, ws)
    # adding-a-controller.md: the folders and the example file copied in, then the package files
    run_block([as_run(c, ws) for c in block(CONTROLLER_PAGE, 'eval "$(./arm env)"')], tmp)
    controller_files = write_files(CONTROLLER_PAGE, ws)
    return tmp, ws, system_files, controller_files


def test_the_system_page_gives_every_file_of_its_tree(workspace):
    _, ws, system_files, _ = workspace
    tree = SYSTEM_PAGE.split("```\n~/arm_ws/src/arm_pendulum/\n", 1)[1].split("```", 1)[0]
    named = set(re.findall(r"([a-z_-]+\.(?:py|yaml|xml|cfg))", tree))
    written = {path.rsplit("/", 1)[-1] for path in system_files}
    assert named - {"__init__.py"} <= written, named - written
    assert (ws / "src" / "arm_pendulum" / "arm_pendulum" / "__init__.py").is_file()


def test_the_controller_page_shows_the_example_file_itself(workspace):
    _, ws, _, controller_files = workspace
    assert "my_controllers/my_controllers/link_pd_node.py" in controller_files
    assert (ws / "src" / "my_controllers" / "my_controllers" / "link_pd_node.py").read_text() == EXAMPLE.read_text()


@pytest.fixture(scope="module")
def pendulum_runs(workspace):
    """adding-a-system.md's "Build, register, run" block, as written (its runs shorter)."""
    tmp, ws, _, _ = workspace
    commands = block(SYSTEM_PAGE, "(cd ~/arm_ws && colcon build")
    proc = run_block([as_run(c, ws) for c in commands], tmp)
    return tmp, proc, sorted((tmp / "bags").glob("pendulum-step_*"))


def test_the_pendulum_is_registered_and_runs(pendulum_runs):
    _, proc, bags = pendulum_runs
    assert "pendulum-step" in proc.stdout and "a geared pendulum" in proc.stdout      # ./arm list
    assert len(bags) == 2, bags                                                        # both runs
    for bag in bags:
        report = json.loads((bag / "report.json").read_text())
        assert report["system"] == "pendulum" and report["setpoint_rad"] == 1.0
        assert "run complete" in report["sim_message"]
    assert (bags[0] / "step.png").is_file()
    assert "| overshoot % | rise 10-90 % [s] |" in proc.stdout
    assert any("kp-8" in bag.name for bag in bags)


def test_the_registered_system_joins_the_parameter_reference(pendulum_runs, workspace):
    tmp, ws, _, _ = workspace
    commands = block(SYSTEM_PAGE, "python -m arm_bringup.params_doc")
    out = tmp / "parameters.md"
    run_block([f". {ws}/install/setup.sh"] + [c.replace("docs/parameters.md", str(out)) for c in commands], tmp)
    assert "\n## pendulum\n" in out.read_text()


@pytest.mark.slow
def test_the_conformance_suite_runs_the_new_system(pendulum_runs, workspace):
    tmp, ws, _, _ = workspace
    commands = block(SYSTEM_PAGE, "./arm test tests/integration/test_conformance.py")
    proc = run_block([f". {ws}/install/setup.sh"] + commands, tmp, timeout=1800)
    assert " passed" in proc.stdout and " failed" not in proc.stdout, proc.stdout[-2000:]


def test_the_link_pd_runs_in_place_of_lqr_pid(pendulum_runs, workspace):
    """adding-a-controller.md's "Build it, source it, run it" block, as written (its runs shorter)."""
    tmp, ws, _, _ = workspace
    commands = block(CONTROLLER_PAGE, "(cd ~/arm_ws && colcon build")
    before = set((tmp / "bags").glob("flex2-point_*"))
    proc = run_block([as_run(c, ws) for c in commands], tmp)
    bags = sorted(set((tmp / "bags").glob("flex2-point_*")) - before)
    assert len(bags) == 2, bags
    for bag in bags:
        report = json.loads((bag / "report.json").read_text())
        assert report["settings"]["controller_node"] == "my_controllers/link_pd"
        assert json.loads((bag / "run" / "run_info.json").read_text())["nodes"]["lqr_pid"]["variant"] == "physical"
    assert "| e1 |" in proc.stdout


@pytest.mark.slow
def test_the_link_pd_diverges_on_the_published_variant_as_the_page_says(pendulum_runs, workspace):
    tmp, ws, _, _ = workspace
    assert "diverges within 0.2 s and the run ends with exit 3" in CONTROLLER_PAGE
    proc = run_block([f". {ws}/install/setup.sh",
                      "./arm run flex2-point --set controller_node=my_controllers/link_pd --set duration=0.2 "
                      "--no-plots"], tmp, check=False)
    assert proc.returncode == 3 and "diverged" in proc.stdout + proc.stderr, proc.stderr[-2000:]
