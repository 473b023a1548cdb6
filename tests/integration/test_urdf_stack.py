"""An arm from its URDF through the real stack, as a user runs it: flex2 written as a URDF gives the hand-written
flex2's recording, a bad file is one line and exit 2 before anything starts, and the Panda (the optional extra)
runs when its wheel is installed."""
from importlib.metadata import PackageNotFoundError, distribution

import numpy as np
import pytest

from stack_helpers import arm, assert_refused_before_start, recorded_joint_states, validate_bag

pytest.importorskip("pinocchio")

# flex2's physically consistent variant with its gravity current, 2 s of the point case.
PHYSICAL = ("--set", "variant=physical", "--set", "feedforward=physical", "--set", "duration=2", "--no-plots")


def relative(ours, theirs) -> float:
    return float(np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs)))


def test_flex2_as_a_urdf_records_what_the_hand_written_flex2_records(tmp_path):
    hand, ours = tmp_path / "hand", tmp_path / "urdf"
    arm("run", "flex2-point", *PHYSICAL, "--out", str(hand))
    arm("run", "flex2-point", *PHYSICAL, "--set", "urdf=flex2", "--out", str(ours))
    for bag in (hand, ours):
        validate_bag(bag)
    a, b = recorded_joint_states(hand), recorded_joint_states(ours)
    assert a.names == b.names and np.array_equal(a.stamps_s, b.stamps_s) and len(a.stamps_s) == 2001
    # The tolerance of the twins' comparison (src/arm_urdf/test/test_builtin.py): the exponential stepper's
    # Jacobian is a central difference in the hand-written model and Pinocchio's derivative in the URDF's.
    for field in ("position", "velocity", "effort"):
        assert relative(getattr(b, field), getattr(a, field)) < 1e-8, field


@pytest.mark.parametrize("text, says", [
    ("<robot name='x'><link name='a'/>", "not well-formed XML"),
    ("<robot name='x'><link name='a'/><joint name='j' type='floating'><parent link='a'/><child link='b'/></joint>"
     "<link name='b'/></robot>", "floating"),
])
def test_a_bad_urdf_is_one_line_naming_the_file_and_nothing_starts(tmp_path, text, says):
    path = tmp_path / "my_arm.urdf"
    path.write_text(text)
    out = tmp_path / "run"
    proc = arm("run", "urdf-hold", "--set", f"urdf={path}", "--out", str(out), check=False)
    assert_refused_before_start(proc, out)
    (line,) = proc.stderr.strip().splitlines()
    assert str(path) in line and says in line and "Traceback" not in proc.stderr


def has_the_panda() -> bool:
    try:
        return distribution("example-robot-data") is not None
    except PackageNotFoundError:
        return False


@pytest.mark.skipif(not has_the_panda(), reason="the Panda is the optional extra: ./arm install panda")
def test_the_panda_moves_its_payload_through_the_stack(tmp_path):
    out = tmp_path / "panda"
    proc = arm("run", "panda-move", "--set", "duration=0.2", "--no-plots", "--out", str(out))
    validate_bag(out)
    states = recorded_joint_states(out)
    assert len(states.names) == 7 and len(states.stamps_s) == 201
    assert np.all(np.isfinite(states.position)) and "| panda_joint1 |" in proc.stdout   # its report
