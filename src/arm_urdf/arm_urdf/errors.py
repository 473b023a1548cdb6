"""The one error of a bad robot file: a single line naming the file, the field, and what is allowed."""
from __future__ import annotations

from pathlib import Path


class UrdfError(ValueError):
    """A URDF that this package cannot read or model.

    The message is one line, ``FILE: FIELD: PROBLEM (allowed: ALLOWED)``, e.g.
    ``arm.urdf: joint 'elbow' <limit lower>: 'x' is not a number (allowed: a finite number)``.
    `path` and `field` keep the first two parts for a caller that reports them its own way.
    """

    def __init__(self, path: str | Path | None, field: str, problem: str, allowed: str):
        self.path = None if path is None else str(path)
        self.field = field
        message = f"{self.path or '<string>'}: {field}: {problem} (allowed: {allowed})"
        super().__init__(one_line(message))


def one_line(text: str) -> str:
    """`text` with every run of whitespace (newlines included) made one space."""
    return " ".join(str(text).split())
