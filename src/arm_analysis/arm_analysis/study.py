"""What a study is made of, without the machinery that runs it: the runs it asks for.

A study (`arm sweep NAME`) offers `runs(sets) -> list[SweepRun]` and
`summarize(reports, failures, out_dir[, sets][, progress]) -> str` (markdown; it writes what else it needs into
out_dir; `progress(text)` is for a word every few seconds when the summary itself is long work). It may offer
`cost(run) -> float`, a run's expected time relative to the others: the sweep starts the costliest first. The
reports reach `summarize` in the order of `runs`, whatever order the runs finished in.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class SweepRun:
    name: str
    scenario: str
    overrides: dict = field(default_factory=dict)
