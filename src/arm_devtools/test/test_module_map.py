"""The project's modules as the tests see them (arm_devtools.module_map), over a small repository written here:
which modules exist, what each imports (at the top, in functions, relative), which need ROS, the tests that
mirror each, and an import cycle."""
from pathlib import Path

import pytest

from arm_devtools import module_map


def write(root: Path, files: dict) -> Path:
    for relative, text in files.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


@pytest.fixture
def repo(tmp_path):
    """Two packages: pkg_a (ROS-free, with a subpackage) and pkg_b (one module imports rclpy, one a message
    package, one imports them only through pkg_b); a folder under src/ that is no package; tests that mirror
    some of the modules."""
    return write(tmp_path, {
        "src/pkg_a/package.xml": "", "src/pkg_a/pkg_a/__init__.py": "",
        "src/pkg_a/pkg_a/core.py": "import math\nfrom . import util\n",
        "src/pkg_a/pkg_a/util.py": "def f():\n    from pkg_a.sub import deep\n",
        "src/pkg_a/pkg_a/util_extra.py": "",
        "src/pkg_a/pkg_a/sub/__init__.py": "from .deep import x\n",
        "src/pkg_a/pkg_a/sub/deep.py": "from .. import core\nx = 1\n",
        "src/pkg_b/package.xml": "", "src/pkg_b/pkg_b/__init__.py": "",
        "src/pkg_b/pkg_b/node.py": "import rclpy.node\n",
        "src/pkg_b/pkg_b/msgs_user.py": "from sensor_msgs.msg import JointState\n",
        "src/pkg_b/pkg_b/user.py": "def g():\n    from pkg_b import node\n",
        "src/pkg_b/pkg_b/free.py": "import numpy\nfrom pkg_a.core import thing\n",
        "src/pkg_b/pkg_b/launcher.py": "import launch_ros.actions\n",
        "src/not_a_package/not_a_package/x.py": "",
        "src/no_inner/package.xml": "",
        "src/pkg_a/test/test_core.py": "", "src/pkg_a/test/test_core_errors.py": "",
        "src/pkg_a/test/test_util.py": "", "src/pkg_a/test/test_util_extra.py": "",
        "src/pkg_a/test/test_util_extra_more.py": "", "src/pkg_a/test/test_util_behaviour.py": "",
        "src/pkg_a/test/sub/test_deep.py": "", "src/pkg_a/test/test_deep.py": "",
        "src/pkg_b/test/test_node.py": ""})


def test_every_module_of_every_package_by_its_dotted_name(repo):
    modules = module_map.project_modules(repo)
    assert list(modules) == ["pkg_a", "pkg_a.core", "pkg_a.sub", "pkg_a.sub.deep", "pkg_a.util", "pkg_a.util_extra",
                             "pkg_b", "pkg_b.free", "pkg_b.launcher", "pkg_b.msgs_user", "pkg_b.node", "pkg_b.user"]
    assert modules["pkg_a.sub"] == repo / "src/pkg_a/pkg_a/sub/__init__.py"
    assert modules["pkg_a.core"] == repo / "src/pkg_a/pkg_a/core.py"


def test_imports_are_read_at_the_top_in_functions_and_relative(repo):
    modules = module_map.project_modules(repo)
    assert module_map.imported_names("pkg_a.core", modules["pkg_a.core"]) == {"math", "pkg_a", "pkg_a.util"}
    assert module_map.imported_names("pkg_a.util", modules["pkg_a.util"]) == {"pkg_a.sub", "pkg_a.sub.deep"}
    assert module_map.imported_names("pkg_a.sub", modules["pkg_a.sub"]) == {"pkg_a.sub.deep", "pkg_a.sub.deep.x"}
    assert module_map.imported_names("pkg_a.sub.deep", modules["pkg_a.sub.deep"]) == {"pkg_a", "pkg_a.core"}


def test_the_graph_links_a_module_to_the_modules_it_takes_not_to_their_package(repo):
    graph = module_map.import_graph(repo)
    assert graph["pkg_a.core"] == {"pkg_a.util"}              # `from . import util`: no edge to pkg_a
    assert graph["pkg_a.util"] == {"pkg_a.sub.deep"}
    assert graph["pkg_a.sub"] == {"pkg_a.sub.deep"}           # `from .deep import x`: the module, x is in it
    assert graph["pkg_a.sub.deep"] == {"pkg_a.core"}
    assert graph["pkg_b.free"] == {"pkg_a.core"} and graph["pkg_b.user"] == {"pkg_b.node"}
    assert graph["pkg_b.node"] == set() and graph["pkg_a"] == set()


def test_a_module_needs_ros_when_it_or_a_module_it_imports_does(repo):
    assert module_map.needs_ros(repo) == {"pkg_b.node", "pkg_b.msgs_user", "pkg_b.user", "pkg_b.launcher"}


def test_the_tests_of_a_module_are_its_named_files_in_the_mirrored_folder(repo):
    tests = repo / "src/pkg_a/test"
    assert module_map.mirrored_tests(repo, "pkg_a.core") == [tests / "test_core.py", tests / "test_core_errors.py"]
    # test_util_extra*.py belong to the module util_extra, not to util
    assert module_map.mirrored_tests(repo, "pkg_a.util") == [tests / "test_util.py", tests / "test_util_behaviour.py"]
    assert module_map.mirrored_tests(repo, "pkg_a.util_extra") == [tests / "test_util_extra.py",
                                                                   tests / "test_util_extra_more.py"]
    assert module_map.mirrored_tests(repo, "pkg_a.sub.deep") == [tests / "sub" / "test_deep.py"]
    assert module_map.mirrored_tests(repo, "pkg_a") == []
    assert module_map.mirrored_tests(repo, "pkg_b.free") == []


def test_a_test_file_belongs_to_the_longest_module_its_name_starts_with():
    modules = {"bench", "bench_runs", "foxglove_bridge", "foxglove_bridge_parameters"}
    assert module_map.owner("bench", modules) == "bench"
    assert module_map.owner("bench_rounds", modules) == "bench"
    assert module_map.owner("bench_runs_children", modules) == "bench_runs"
    assert module_map.owner("foxglove_bridge_parameters", modules) == "foxglove_bridge_parameters"
    assert module_map.owner("benchmark", modules) is None and module_map.owner("other", modules) is None


def test_the_modules_without_a_test_file_are_listed_packages_aside(repo):
    assert module_map.modules_without_tests(repo) == ["pkg_b.free", "pkg_b.launcher", "pkg_b.msgs_user",
                                                      "pkg_b.user"]


def test_a_cycle_is_found_with_its_modules_in_order_and_none_where_there_is_none(repo):
    assert module_map.cycle(module_map.import_graph(repo)) == ["pkg_a.core", "pkg_a.util", "pkg_a.sub.deep",
                                                               "pkg_a.core"]
    assert module_map.cycle({"a": {"b"}, "b": {"c"}, "c": set(), "d": {"a"}}) == []
    assert module_map.cycle({"a": {"a"}}) == ["a", "a"]
    assert module_map.cycle({"z": {"y"}, "y": {"x"}, "x": {"y"}}) == ["x", "y", "x"]   # from the first by name
    assert module_map.cycle({}) == []


def test_the_roots_that_mean_ros():
    assert module_map.ROS_ROOTS == ("rclpy", "launch", "launch_ros", "rosidl_runtime_py", "rosgraph_msgs",
                                    "builtin_interfaces", "rcl_interfaces", "composition_interfaces")
