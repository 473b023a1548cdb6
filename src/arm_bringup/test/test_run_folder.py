"""A run's working folder beside its bag, and where its logs are once the run has ended (arm_bringup.run_folder)."""
import json

from arm_bringup.run_folder import RunFolder, logs_of


def test_the_folder_is_hidden_beside_the_bag_and_holds_each_kind_of_file_in_its_place(tmp_path):
    folder = RunFolder(tmp_path / "bags" / "run1")
    assert folder.path == tmp_path / "bags" / ".run1.run" and folder.bag_dir == tmp_path / "bags" / "run1"
    folder.create()
    assert sorted(p.name for p in folder.path.iterdir()) == ["exit_codes", "logs", "params"]
    folder.create()   # again: nothing changes, nothing fails
    assert folder.params_file("sim") == folder.path / "params" / "sim.yaml"
    assert folder.log("lqr_pid+feedforward") == folder.path / "logs" / "lqr_pid+feedforward.log"
    assert folder.exit_file("sim") == folder.path / "exit_codes" / "sim"
    assert not (folder.path / "manifests").exists()
    assert folder.manifest("composed") == folder.path / "manifests" / "composed.json"
    assert (folder.path / "manifests").is_dir()
    assert folder.manifest("other") == folder.path / "manifests" / "other.json"


def test_json_is_written_compact_unless_indented_and_any_value_as_text(tmp_path):
    folder = RunFolder(tmp_path / "run1")
    folder.create()
    folder.write_json("pids.json", {"sim": 12, "path": tmp_path})
    assert (folder.path / "pids.json").read_text() == json.dumps({"sim": 12, "path": str(tmp_path)})
    folder.write_json("resources.json", {"a": [1]}, indent=2)
    assert (folder.path / "resources.json").read_text() == '{\n  "a": [\n    1\n  ]\n}'


def test_the_folder_becomes_the_bags_run_folder_and_the_logs_are_found_there(tmp_path):
    folder = RunFolder(tmp_path / "run1")
    folder.create()
    folder.log("sim").write_text("progress 0/1\n")
    assert logs_of(tmp_path / "run1") == folder.path / "logs"
    (tmp_path / "run1").mkdir()
    folder.move_into_bag()
    assert not folder.path.exists()
    assert (tmp_path / "run1" / "run" / "logs" / "sim.log").read_text() == "progress 0/1\n"
    assert logs_of(tmp_path / "run1") == tmp_path / "run1" / "run" / "logs"


def test_without_a_bag_the_folder_stays_beside_for_its_logs(tmp_path):
    folder = RunFolder(tmp_path / "run1")
    folder.create()
    folder.move_into_bag()
    assert folder.path.is_dir() and not (tmp_path / "run1").exists()
