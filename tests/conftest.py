"""Test setup shared by the whole suite.

Core tests import the packages straight from `src/` so they need neither ROS nor a colcon build;
integration tests start the installed executables and are marked `ros`.
"""
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for package_dir in sorted((REPO / "src").iterdir()):
    if (package_dir / "package.xml").exists() and str(package_dir) not in sys.path:
        sys.path.insert(0, str(package_dir))
