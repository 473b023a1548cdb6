"""Where the stack writes its recordings (arm_common.paths)."""
from pathlib import Path

from arm_common.paths import bags_dir


def test_the_bags_folder_is_arm_bags_dir_else_bags_in_the_working_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path / "elsewhere"))
    assert bags_dir() == tmp_path / "elsewhere"
    monkeypatch.delenv("ARM_BAGS_DIR")
    monkeypatch.chdir(tmp_path)
    assert bags_dir() == Path(tmp_path) / "bags"
