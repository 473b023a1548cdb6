"""Where a newcomer guesses a module's tests, they are: every module under src/ has its test file,
src/<package>/test/<subpackage>/test_<module>.py (or test_<module>_<behaviour>.py beside it)."""
from pathlib import Path

from arm_devtools import module_map

REPO = Path(__file__).resolve().parents[2]


def test_the_map_finds_a_modules_mirrored_tests():
    assert module_map.mirrored_tests(REPO, "arm_common.cdr") == [REPO / "src/arm_common/test/test_cdr.py"]
    assert REPO / "src/arm_bringup/test/sweep/test_identity.py" in module_map.mirrored_tests(
        REPO, "arm_bringup.sweep.identity")


def test_every_module_has_a_test_file_named_after_it():
    assert module_map.modules_without_tests(REPO) == []
