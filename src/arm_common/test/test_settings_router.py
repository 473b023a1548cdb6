"""One router for every system's settings (arm_common.settings_router): each setting to the nodes that declare
it, and a setting nobody takes refused before a process starts."""
import pytest

from arm_common.parameters import Param, ParameterError
from arm_common.settings_router import SettingsRouter, pick

MASS = Param("mass", "float", 1.0, "the arm's mass", "kg")
TS = Param("Ts", "float", 1e-3, "control period", "s")
GAIN = Param("gain", "float", 2.0, "feedback gain")
JOINTS = Param("joints", "str", "q1", "the state's joints")

ROUTER = SettingsRouter("toy", {"controller": (MASS, TS, GAIN), "sim": (MASS, TS, JOINTS)},
                        stack=frozenset({"controller_kind"}), derived=frozenset({"joints"}),
                        prefixed=("plant.mass",))


def test_a_setting_goes_to_every_node_that_declares_it_and_only_there():
    settings = {"mass": 2.0, "Ts": 5e-4, "gain": 3.0, "joints": "q1,q2", "controller_kind": "pd"}
    assert ROUTER.params("controller", settings) == {"mass": 2.0, "Ts": 5e-4, "gain": 3.0}
    assert ROUTER.params("sim", settings) == {"mass": 2.0, "Ts": 5e-4, "joints": "q1,q2"}
    assert pick((GAIN,), settings) == {"gain": 3.0} and pick((), settings) == {}


def test_what_a_user_may_set_is_every_declared_parameter_but_the_derived_and_the_stacks_own():
    assert ROUTER.known() == {"mass", "Ts", "gain", "controller_kind", "plant.mass"}
    assert SettingsRouter("bare", {"sim": (TS,)}).known() == {"Ts"}


def test_every_known_setting_passes_the_check():
    ROUTER.check({"mass": 2.0, "controller_kind": "pd", "plant.mass": 3.0})
    ROUTER.check({})


def test_an_unknown_or_derived_setting_is_refused_naming_the_first_and_what_is_accepted():
    with pytest.raises(ParameterError) as err:
        ROUTER.check({"zeta": 1, "gian": 3.0, "mass": 2.0})
    assert (err.value.name, err.value.value) == ("gian", 3.0)
    assert str(err.value) == ("parameter 'gian' = 3.0 is invalid: allowed a setting of the toy stack: "
                              "Ts, controller_kind, gain, mass, plant.mass")
    with pytest.raises(ParameterError, match=r"^parameter 'joints' = 'q1' .* plant\.mass \(see the docs\)$"):
        ROUTER.check({"joints": "q1"}, hint=" (see the docs)")
