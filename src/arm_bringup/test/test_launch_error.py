"""The launcher's refusal carries its message and the exit code `arm run` gives it (arm_bringup.launch_error)."""
from arm_bringup.launch_error import LaunchError


def test_a_refusal_is_exit_1_unless_it_says_otherwise():
    err = LaunchError("executable a/b not found")
    assert str(err) == "executable a/b not found" and err.exit_code == 1
    assert LaunchError("bad layout", 2).exit_code == 2
    assert isinstance(err, RuntimeError)
