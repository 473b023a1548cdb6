"""Where the stack writes: the bags directory (`$ARM_BAGS_DIR`, else ./bags)."""
from __future__ import annotations

import os
from pathlib import Path


def bags_dir() -> Path:
    return Path(os.environ.get("ARM_BAGS_DIR", Path.cwd() / "bags"))
