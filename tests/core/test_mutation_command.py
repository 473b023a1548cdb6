"""`arm test --mutation`: the module table points at real files, and a bad module name is one line, exit 2.
(A mutation run itself takes minutes per module: docs/testing.md has the scores.)"""
from pathlib import Path

from arm_bringup import mutation

REPO = Path(__file__).resolve().parents[2]


def test_every_module_and_its_tests_exist():
    for name, (source, tests) in mutation.MODULES.items():
        assert (REPO / source).is_file(), name
        assert tests and all((REPO / t).is_file() for t in tests), name


def test_an_unknown_module_is_refused_in_one_line(capsys):
    assert mutation.main(["no_such_module"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'no_such_module'" in err and "lockstep" in err
