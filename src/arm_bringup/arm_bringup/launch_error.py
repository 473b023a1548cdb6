"""The launcher's refusal of a run: a message for the user and the exit code `arm run` gives it."""
from __future__ import annotations


class LaunchError(RuntimeError):
    """A run the launcher would not start, or could not: `exit_code` 2 for bad input, else 1."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code
