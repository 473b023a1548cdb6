"""Where the stack reads and writes: the bags directory (`$ARM_BAGS_DIR`, else ./bags) and a package's data
folders (its scenarios, its robot files)."""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path


def bags_dir() -> Path:
    return Path(os.environ.get("ARM_BAGS_DIR", Path.cwd() / "bags"))


def package_data_dirs(package: str, folder: str) -> list[Path]:
    """A package's `folder` (e.g. scenarios/): in its source tree (a checkout, a symlink install) and its
    installed share/ copy (a ROS install), those that exist."""
    dirs = []
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        dirs.append(Path(spec.origin).resolve().parents[1] / folder)
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(Path(get_package_share_directory(package)) / folder)
    except Exception:  # not installed: the source tree is enough
        pass
    return [d for d in dict.fromkeys(dirs) if d.is_dir()]
