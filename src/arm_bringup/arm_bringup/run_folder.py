"""A run's working folder, `.<bag>.run` beside its bag: what the launcher writes for the run's processes (parameter
files, container manifests), what they write (logs, exit codes) and the launcher's own account (run_info.json,
pids.json, supervision.json, resources.json). It becomes the bag's `run/` once the run has ended."""
from __future__ import annotations

import shutil
from pathlib import Path

from arm_common import strict_json


class RunFolder:
    """The working folder of the run recorded into `bag_dir`."""

    def __init__(self, bag_dir: Path):
        self.bag_dir = Path(bag_dir)
        self.path = self.bag_dir.parent / f".{self.bag_dir.name}.run"

    def create(self) -> None:
        for sub in ("params", "logs", "exit_codes"):
            (self.path / sub).mkdir(parents=True, exist_ok=True)

    def params_file(self, node: str) -> Path:
        return self.path / "params" / f"{node}.yaml"

    def log(self, process: str) -> Path:
        return self.path / "logs" / f"{process}.log"

    def exit_file(self, process: str) -> Path:
        """Where the process writes its exit code before it releases the middleware."""
        return self.path / "exit_codes" / process

    def manifest(self, process: str) -> Path:
        """A container's manifest (its folder made on first use: only containers have one)."""
        path = self.path / "manifests" / f"{process}.json"
        path.parent.mkdir(exist_ok=True)
        return path

    def write_json(self, name: str, data, indent: int | None = None) -> None:
        (self.path / name).write_text(strict_json.dumps(data, indent=indent))

    def move_into_bag(self) -> None:
        """The folder becomes `<bag>/run`, when the run made a bag; else it stays beside, for its logs."""
        if self.bag_dir.exists():
            shutil.move(str(self.path), str(self.bag_dir / "run"))


def logs_of(bag_dir: Path) -> Path:
    """The node logs of a run: inside the bag, or in the run's working folder when no bag was made."""
    inside = Path(bag_dir) / "run"
    return inside / "logs" if inside.exists() else RunFolder(bag_dir).path / "logs"
