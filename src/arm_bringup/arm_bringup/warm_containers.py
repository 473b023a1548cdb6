"""What a container imports and loads before its first step, done once in the run server (its preload).

Importing this module warms the server for `arm_bringup.container_fork`: rclpy (imported, not initialised),
the container, and for every registered system the modules of the nodes its conformance scenario runs and
its plant, built once so that compiled kernels load from numba's cache here rather than in every run.
A system that cannot be warmed (a broken install, an unusual plant) only makes its runs start cold.
"""
from __future__ import annotations

import contextlib
import io
import sys

import rclpy.experimental  # noqa: F401 - the container's executor

from arm_bringup import composed  # noqa: F401 - the container
from arm_common import system
from arm_common.scenarios import load


def warm() -> list[str]:
    """Warm every registered system; returns what could not be warmed, a sentence each."""
    failed = []
    for name, chosen in system.registry().items():
        if chosen.conformance is None:
            continue
        try:
            # What a resolution says of itself (a plan's or a design's summary) belongs to runs, not here.
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                _warm_system(chosen, load(chosen.conformance.scenario)
                             .with_overrides(chosen.conformance.settings).settings)
        except Exception as err:   # noqa: BLE001 - a preload must not stop the server; its runs start cold
            failed.append(f"system {name!r} was not warmed ({type(err).__name__}: {err}): its runs start cold")
    return failed


def _warm_system(chosen, settings: dict) -> None:
    specs = chosen.resolve(settings)
    for spec in specs:
        system.node_factory(spec.package, spec.executable)
    chosen.make_plant(next(s for s in specs if s.executable == "sim").params)


for sentence in warm():
    print(f"arm run server: {sentence}", file=sys.stderr, flush=True)
