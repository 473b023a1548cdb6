"""Naming the systems imports none of them, and a run of one imports no other (arm_common.system): each process
of a run pays only for its own system's code."""
import json
import os
import subprocess
import sys

import pytest

CHILD = """
import json, sys
from arm_common import system
names = system.names()
before = sorted(m for m in sys.modules if m.startswith(("arm_bringup.systems", "arm_flex1.system")))
flex2 = system.get("flex2")
after = sorted(m for m in sys.modules if m.startswith(("arm_bringup.systems", "arm_flex1.system")))
print(json.dumps({"names": names, "before": before, "after": after, "system": flex2.name,
                  "heavy": sorted(m for m in ("scipy.optimize", "scipy.linalg", "control", "numba") if m in sys.modules)}))
"""


def test_naming_the_systems_loads_none_and_getting_one_loads_it_alone():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = json.loads(subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                                    check=True).stdout)
    assert {"flex2", "rrr", "rpp", "flex1"} <= set(out["names"])
    assert out["before"] == []
    assert out["after"] == ["arm_bringup.systems", "arm_bringup.systems.flex2"] and out["system"] == "flex2"
    assert out["heavy"] == []


def test_every_registered_system_loads_and_an_unknown_one_is_named():
    from arm_common import system
    assert list(system.registry()) == list(system.names())
    with pytest.raises(system.UnknownSystem, match="'nonexistent'.*installed: .*flex2"):
        system.get("nonexistent")
