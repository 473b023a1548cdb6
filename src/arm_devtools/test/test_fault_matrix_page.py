"""docs/fault-matrix.md is what the fault-matrix test's and the launcher-death test's own rows and expected
outcomes give."""
from pathlib import Path

import pytest

from arm_devtools import fault_matrix_page

REPO = Path(__file__).resolve().parents[3]
PAGE = REPO / "docs" / "fault-matrix.md"


@pytest.fixture(scope="module")
def test_module():
    return fault_matrix_page.load_test(REPO)


@pytest.fixture(scope="module")
def launcher_module():
    return fault_matrix_page.load_test(REPO, fault_matrix_page.LAUNCHER_TEST)


@pytest.fixture(scope="module")
def written(test_module, launcher_module):
    return fault_matrix_page.render(test_module, launcher_module)


def test_the_committed_page_is_what_the_test_gives(written):
    assert PAGE.is_file(), f"docs/fault-matrix.md is missing: run `{fault_matrix_page.COMMAND}`"
    assert PAGE.read_text() == written, f"docs/fault-matrix.md is stale: run `{fault_matrix_page.COMMAND}`"


def test_every_row_of_the_matrix_is_on_the_page_with_its_outcome(test_module, launcher_module, written):
    rows = list(test_module.all_rows())
    body = written.split("## Every row", 1)[1].split("## The launcher", 1)[0]
    assert body.count("\n| ") - len({r[0] for r in rows}) == len(rows)   # less each table's header line
    system, node, phase, sig = next(r for r in rows if r[1] == "recorder" and r[2] == "stepping" and r[3] == "SIGTERM")
    assert f"| recorder | stepping | SIGTERM | 4 or 5, or 0 (completes) | {test_module.BASE_BOUND_S:g} |" in body
    assert written.count("| yes |") == len(test_module.CI_ROWS) + len(launcher_module.CI_ROWS)


def test_every_launcher_row_is_on_the_page_with_its_exit_and_bound(launcher_module, written):
    section = written.split("## The launcher", 1)[1]
    rows = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| layout")]
    assert len(rows) == len(launcher_module.ROWS) == 16                 # 4 layouts x 2 phases x 2 signals
    assert "| warm | stepping | SIGKILL | killed (-9) | 5 | yes |" in rows   # in CI
    assert "| composed | stepping | SIGHUP | 130 | 5 |  |" in rows           # with -m slow
    assert sum(row.endswith("| yes |") for row in rows) == len(launcher_module.CI_ROWS)


def test_check_exits_1_when_stale_and_0_when_current(tmp_path, written):
    page = tmp_path / "fault-matrix.md"
    page.write_text(written + "edited by hand\n")
    assert fault_matrix_page.main(["--root", str(REPO), "--out", str(page), "--check"]) == 1
    page.write_text(written)
    assert fault_matrix_page.main(["--root", str(REPO), "--out", str(page), "--check"]) == 0


def test_a_folder_without_the_test_is_refused_in_one_line(tmp_path, capsys):
    assert fault_matrix_page.main(["--root", str(tmp_path), "--out", str(tmp_path / "page.md")]) == 2
    assert "no tests/integration/test_fault_matrix.py under" in capsys.readouterr().err
