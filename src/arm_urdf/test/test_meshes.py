"""Where a mesh URI points: package roots, AMENT_PREFIX_PATH, the URDF's own package, file:// and plain paths."""
import pytest

from arm_urdf.errors import UrdfError
from arm_urdf.meshes import package_candidates, resolve


def touch(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("")
    return path


def test_the_candidates_of_a_package_uri_in_their_order(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{tmp_path / 'p1'}:{tmp_path / 'p2'}:")
    urdf_dir = tmp_path / "src" / "pkg" / "sub" / "urdf"
    assert package_candidates("pkg", "m/a.stl", urdf_dir, [tmp_path / "r1", tmp_path / "r2"]) == [
        tmp_path / "r1" / "pkg" / "m/a.stl", tmp_path / "r2" / "pkg" / "m/a.stl",
        tmp_path / "p1" / "share" / "pkg" / "m/a.stl", tmp_path / "p2" / "share" / "pkg" / "m/a.stl",
        tmp_path / "src" / "pkg" / "m/a.stl"]


def test_only_the_nearest_folder_named_like_the_package_is_a_candidate(tmp_path, monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert package_candidates("pkg", "a", tmp_path / "pkg" / "x" / "pkg" / "urdf", []) == \
        [tmp_path / "pkg" / "x" / "pkg" / "a"]
    assert package_candidates("pkg", "a", tmp_path / "pkg", []) == [tmp_path / "pkg" / "a"]
    assert package_candidates("pkg", "a", tmp_path / "other", []) == []
    assert package_candidates("pkg", "a", None, []) == []


def test_the_first_existing_candidate_wins(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    installed = touch(tmp_path / "prefix" / "share" / "pkg" / "m" / "a.dae")
    assert resolve("package://pkg/m/a.dae", None, [tmp_path / "roots"], None, "f") == installed
    rooted = touch(tmp_path / "roots" / "pkg" / "m" / "a.dae")
    assert resolve("package://pkg/m/a.dae", None, [tmp_path / "roots"], None, "f") == rooted


def test_the_path_after_the_package_is_kept_whole(tmp_path, monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    mesh = touch(tmp_path / "pkg" / "XX.stl")
    assert resolve("package://pkg/XX.stl", None, [tmp_path], None, "f") == mesh


def test_a_mesh_inside_the_urdfs_own_package(tmp_path, monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    mesh = touch(tmp_path / "my_robot" / "meshes" / "base.stl")
    assert resolve("package://my_robot/meshes/base.stl", tmp_path / "my_robot" / "urdf", [], None, "f") == mesh


def test_file_uris_and_plain_paths(tmp_path):
    mesh = touch(tmp_path / "a dir" / "m.stl")
    assert resolve(f"file://{tmp_path}/a%20dir/m.stl", None, [], None, "f") == mesh
    assert resolve("m.stl", tmp_path / "a dir", [], None, "f") == mesh
    assert resolve(str(mesh), tmp_path / "elsewhere", [], None, "f") == mesh
    (tmp_path / "urdf").mkdir()
    assert resolve("../a dir/m.stl", tmp_path / "urdf", [], None, "f") == tmp_path / "urdf" / ".." / "a dir" / "m.stl"


def test_a_plain_path_without_a_urdf_folder_is_relative_to_the_working_directory(tmp_path, monkeypatch):
    touch(tmp_path / "m.stl")
    monkeypatch.chdir(tmp_path)
    assert resolve("m.stl", None, [], None, "f") == tmp_path / "m.stl"


def test_a_folder_is_not_a_mesh_and_a_missing_one_names_where_it_looked(tmp_path, monkeypatch):
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    (tmp_path / "pkg" / "m").mkdir(parents=True)
    with pytest.raises(UrdfError) as caught:
        resolve("package://pkg/m", None, [tmp_path], "r.urdf", "link 'a' <mesh> filename")
    assert str(caught.value) == ("r.urdf: link 'a' <mesh> filename: mesh 'package://pkg/m' not found (looked at 2 "
                                 "places) (allowed: package://PKG/PATH found under a package root or "
                                 "AMENT_PREFIX_PATH, file://PATH, or a path relative to the URDF)")


def test_other_schemes_are_refused(tmp_path):
    with pytest.raises(UrdfError, match=r"^r.urdf: f: 'https://x/m.stl' has the scheme 'https' \(allowed: package://"):
        resolve("https://x/m.stl", tmp_path, [], "r.urdf", "f")
