"""Joint-space references: the quintic point to point and the trajectory read from a CSV or YAML file."""
import math

import numpy as np
import pytest

from arm_control.trajectories import FileTrajectory, Quintic, TrajectoryError, load_trajectory, quintic_duration


def test_the_quintic_at_rest_at_both_ends_and_held_outside():
    path = Quintic([0.0, 1.0], [2.0, -1.0], t0=1.0, duration=2.0)
    for t in (0.0, 1.0):
        q, v, a = path.sample(t)
        np.testing.assert_array_equal(q, [0.0, 1.0])
        np.testing.assert_array_equal(v, [0, 0])
        np.testing.assert_array_equal(a, [0, 0])
    for t in (3.0, 5.0):
        q, v, a = path.sample(t)
        np.testing.assert_array_equal(q, [2.0, -1.0])
        np.testing.assert_array_equal(v, [0, 0])
        np.testing.assert_array_equal(a, [0, 0])
    q, v, a = path.sample(2.0)                                   # s = 1/2
    np.testing.assert_allclose(q, [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(v, np.array([2.0, -2.0]) * 15.0 / 8.0 / 2.0, rtol=1e-15)
    np.testing.assert_allclose(a, [0.0, 0.0], atol=1e-15)


def test_the_quintic_against_its_polynomial():
    path = Quintic([0.5], [1.5], t0=0.0, duration=4.0)
    for t in (0.3, 1.1, 2.9, 3.7):
        s = t / 4.0
        q, v, a = path.sample(t)
        assert q[0] == pytest.approx(0.5 + 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, rel=1e-14)
        assert v[0] == pytest.approx((30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / 4.0, rel=1e-13)
        assert a[0] == pytest.approx((60 * s - 180 * s ** 2 + 120 * s ** 3) / 16.0, rel=1e-12)
    h = 1e-6
    assert path.sample(1.0)[1][0] == pytest.approx((path.sample(1.0 + h)[0][0] - path.sample(1.0 - h)[0][0]) / (2 * h),
                                                   rel=1e-8)


def test_a_quintic_needs_time():
    with pytest.raises(ValueError, match=r"^a quintic needs a duration > 0 s, got 0.0$"):
        Quintic([0.0], [1.0], 0.0, 0.0)
    assert isinstance(Quintic([0], [1], 0.0, 1.0).start, np.ndarray)


def test_the_shortest_duration_within_the_limits():
    T = quintic_duration([0.0, 0.0], [1.0, -3.0], [2.0, 2.0])
    assert T == pytest.approx(15.0 / 8.0 * 3.0 / 2.0, rel=1e-15)
    T = quintic_duration([0.0], [1.0], [100.0], [1.0])
    assert T == pytest.approx(math.sqrt(10.0 / math.sqrt(3.0)), rel=1e-15)
    path = Quintic([0.0], [1.0], 0.0, T)
    peak = max(abs(path.sample(t)[2][0]) for t in np.linspace(0.0, T, 2001))
    assert peak == pytest.approx(1.0, rel=1e-4)
    assert quintic_duration([0.0], [1.0], [1.0], [100.0]) == pytest.approx(15.0 / 8.0, rel=1e-15)


def test_a_file_trajectory_passes_through_its_rows_at_rest_at_the_ends():
    times, rows = [0.0, 1.0, 2.5, 4.0], [[0.0, 1.0], [0.5, 0.0], [1.5, -1.0], [1.0, 0.5]]
    path = FileTrajectory(times, rows, ("a", "b"))
    for t, row in zip(times, rows):
        np.testing.assert_allclose(path.sample(t)[0], row, atol=1e-15)
    for t in (0.0, 4.0):
        np.testing.assert_array_equal(path.sample(t)[1], [0.0, 0.0])
        np.testing.assert_array_equal(path.sample(t)[2], [0.0, 0.0])
    np.testing.assert_allclose(path.sample(1e-9)[1], [0.0, 0.0], atol=1e-6)
    np.testing.assert_array_equal(path.sample(-1.0)[0], rows[0])
    np.testing.assert_array_equal(path.sample(9)[0], rows[-1])
    q, v, a = path.sample(1.7)
    h = 1e-6
    np.testing.assert_allclose(v, (path.sample(1.7 + h)[0] - path.sample(1.7 - h)[0]) / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(a, (path.sample(1.7 + h)[1] - path.sample(1.7 - h)[1]) / (2 * h), rtol=1e-5)
    assert path.joint_names == ("a", "b") and path.source == "<rows>"


def test_the_spline_is_twice_differentiable_at_the_rows():
    path = FileTrajectory([0.0, 1.0, 2.0, 3.0], [[0.0], [1.0], [0.0], [2.0]])
    for t in (1.0, 2.0):
        before, after = path.sample(t - 1e-9), path.sample(t + 1e-9)
        assert before[1][0] == pytest.approx(after[1][0], abs=1e-6)
        assert before[2][0] == pytest.approx(after[2][0], abs=1e-6)


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_csv_with_a_header_is_put_in_the_joints_order(tmp_path):
    path = write(tmp_path, "p.csv", "t, b, a\n0, 1, 2\n\n1, 3, 4\n2.0,5,6\n")
    loaded = load_trajectory(path, ["a", "b"])
    np.testing.assert_array_equal(loaded.times, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(loaded.positions, [[2, 1], [4, 3], [6, 5]])
    assert loaded.joint_names == ("a", "b") and loaded.source == str(path)
    assert load_trajectory(path).joint_names == ("b", "a")
    assert load_trajectory(write(tmp_path, "q.csv", "time,x\n0,1\n1,2\n")).joint_names == ("x",)


def test_csv_without_a_header(tmp_path):
    loaded = load_trajectory(write(tmp_path, "p.csv", "0,1,2\n1,3,4\n"), ["a", "b"])
    np.testing.assert_array_equal(loaded.positions, [[1, 2], [3, 4]])
    assert load_trajectory(write(tmp_path, "q.csv", "0,1\n1,3\n")).joint_names is None


def test_yaml_rows_or_joints_and_points(tmp_path):
    rows = load_trajectory(write(tmp_path, "p.yaml", "- [0, 1.0]\n- [2, 3.0]\n"))
    np.testing.assert_array_equal(rows.times, [0.0, 2.0])
    np.testing.assert_array_equal(rows.positions, [[1], [3]])
    named = load_trajectory(write(tmp_path, "p.yml", "joints: [b, a]\npoints:\n  - [0, 1, 2]\n  - [1, 3, 4]\n"),
                            ["a", "b"])
    np.testing.assert_array_equal(named.positions, [[2, 1], [4, 3]])
    bare = load_trajectory(write(tmp_path, "q.yaml", "points:\n  - [0, 1]\n  - [1, 3]\n"))
    assert bare.joint_names is None


@pytest.mark.parametrize("name, text, names, message", [
    ("p.txt", "0,1\n1,2\n", None, "suffix '.txt' (allowed: .csv, .yaml, .yml)"),
    ("p.csv", "x,a\n0,1\n1,2\n", None, "header 'x' (allowed: a first column named t or time)"),
    ("p.csv", "0,1\n1,a\n", None, "row 2: 'a' is not a number (allowed: numbers)"),
    ("p.csv", "0,1,2\n1,,3\n", None, "row 2: '' is not a number (allowed: numbers)"),
    ("p.csv", "0,1\n1,2,3\n", None, "row 2: ['1', '2', '3'] (allowed: rows of equal length, t then positions)"),
    ("p.csv", "", None, "no rows (allowed: at least 2 rows of t and positions)"),
    ("p.csv", "0,1\n", None, "1 rows (allowed: at least 2 rows of t and positions)"),
    ("p.csv", "0\n1\n", None, "no position columns (allowed: t, then one position per joint)"),
    ("p.csv", "0,1\n1,nan\n", None, "row 2: a value is not finite (allowed: finite numbers)"),
    ("p.csv", "0,1\n1,2\n1,3\n", None, "row 3: t = 1 does not increase (allowed: strictly increasing times)"),
    ("p.csv", "0,1\n1,2\n", ["a", "b"], "1 position columns (allowed: 2, one per joint: a, b)"),
    ("p.csv", "t,a\n0,1\n1,2\n", ["a", "b"], "no column for joint 'b' (allowed: columns named a, b)"),
    ("p.csv", "t,a\n0,1,2\n1,2,3\n", ["a"], "1 joint names for 2 position columns (allowed: one name per column)"),
    ("p.yaml", "a: [1\n", None, "not YAML ("),
    ("p.yaml", "rows: []\n", None, "keys ['rows'] (allowed: points, and optionally joints)"),
    ("p.yaml", "joints: [a]\n", None, "keys ['joints'] (allowed: points, and optionally joints)"),
    ("p.yaml", "3\n", None, "a int (allowed: a YAML list of rows or {joints, points})"),
    ("p.yaml", "- [0, true]\n- [1, 2]\n", None, "row 1: True is not a number"),
    ("p.yaml", "- 0\n- 1\n", None, "row 1: 0 (allowed: rows of equal length"),
])
def test_bad_files_are_one_line_each(tmp_path, name, text, names, message):
    path = write(tmp_path, name, text)
    with pytest.raises(TrajectoryError) as caught:
        load_trajectory(path, names)
    assert str(caught.value).startswith(f"{path}: {message}") and "\n" not in str(caught.value)
    assert isinstance(caught.value, ValueError)


def test_an_unreadable_file(tmp_path):
    with pytest.raises(TrajectoryError, match=r"none.csv: cannot be read \(No such file or directory\) \(allowed: a "
                                              r"readable .csv or .yaml file\)$"):
        load_trajectory(tmp_path / "none.csv")


def test_positions_outside_the_limits_name_the_row_and_joint():
    path = FileTrajectory([0.0, 1.0, 2.0], [[0.0, 0.0], [0.5, 1.2], [0.0, 0.0]], ("a", "b"), source="p.csv")
    path.check_limits([-1.0, -1.2], [1.0, 1.2])
    with pytest.raises(TrajectoryError) as caught:
        path.check_limits([-1.0, -1.0], [1.0, 1.0])
    assert str(caught.value) == "p.csv: row 2, b: 1.2 is outside the joint's limits (allowed: [-1, 1])"
    unnamed = FileTrajectory([0.0, 1.0], [[0.0], [-2.0]])
    with pytest.raises(TrajectoryError, match=r"^<rows>: row 2, column 2: -2 is outside"):
        unnamed.check_limits([-1.0], [1.0])
