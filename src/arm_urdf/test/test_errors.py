"""The error of a bad robot file: one line, FILE: FIELD: PROBLEM (allowed: ALLOWED), its parts kept."""
import pytest

from arm_urdf.errors import UrdfError, one_line


def test_the_message_names_the_file_the_field_the_problem_and_what_is_allowed():
    error = UrdfError("dir/a.urdf", "joint 'elbow' <limit lower>", "'x' is not a number", "a finite number")
    assert str(error) == "dir/a.urdf: joint 'elbow' <limit lower>: 'x' is not a number (allowed: a finite number)"
    assert error.path == "dir/a.urdf" and error.field == "joint 'elbow' <limit lower>"


def test_the_error_is_one_line_whatever_it_quotes():
    error = UrdfError("dir/a.urdf", "joint 'a\nb'", "bad\n  value", "x\t y")
    assert str(error) == "dir/a.urdf: joint 'a b': bad value (allowed: x y)"


def test_a_text_without_a_file_is_named_string():
    error = UrdfError(None, "f", "p", "a")
    assert error.path is None and str(error) == "<string>: f: p (allowed: a)"


def test_a_path_is_kept_as_text():
    from pathlib import Path
    error = UrdfError(Path("d") / "a.urdf", "f", "p", "a")
    assert error.path == "d/a.urdf" and isinstance(error.path, str)
    assert str(error).startswith("d/a.urdf: f: ")


def test_it_is_a_value_error_so_that_callers_that_refuse_bad_values_catch_it():
    with pytest.raises(ValueError):
        raise UrdfError("a.urdf", "f", "p", "a")


@pytest.mark.parametrize("text, line", [
    (" a \t b\n", "a b"), ("a\n\nb", "a b"), ("", ""), ("one", "one"), (3, "3"), ("x\r\ny", "x y"),
])
def test_one_line_makes_every_run_of_whitespace_one_space(text, line):
    assert one_line(text) == line
