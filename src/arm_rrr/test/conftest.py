"""Test support of arm_rrr's tests: the rrr-square scenario's settings, a private optimum cache, the numpy twin
of case 1a, the parameters as docs/parameters.md publishes them, and a harness that runs a node in-process
over DDS (tests/support/published_parameters, tests/support/node_harness)."""

import pytest
from node_harness import ros  # noqa: F401  (a fixture)
from published_parameters import published  # noqa: F401  (a fixture)

from arm_common import scenarios, system


def rrr_square(**overrides) -> dict:
    """The rrr-square scenario's settings with `overrides`."""
    return scenarios.load("rrr-square").with_overrides(overrides).settings


@pytest.fixture
def settings():
    """rrr_square(**overrides): the rrr-square scenario's settings with overrides."""
    return rrr_square


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The optimum cache directory of the test ($ARM_CACHE_DIR), not yet made."""
    monkeypatch.setenv("ARM_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture(scope="module")
def twin_1a():
    """(each node's parameters by name, the numpy twin's run) of case 1a with k_t = 0.5 over 0.6 s."""
    from arm_rrr.system import rrr_twin
    nodes = system.resolve("rrr", rrr_square(case="1a", k_t=0.5, duration=0.6))
    return {n.name: n.params for n in nodes}, rrr_twin(nodes)
