"""Which node of a run gets which scenario setting, and the one check that every setting means something.

A system's `nodes` function builds a `SettingsRouter` from its nodes' schemas: a setting goes to every node
whose schema declares it (the arm's model to the planner, the controller and the sim alike), except those the
stack derives itself (`derived`: a case's optimum, the joints' names); the system's own settings (`stack`,
such as flex2's `controller`) go to no node. Any other setting is refused before a process starts, naming
what the stack accepts.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from arm_common.parameters import Param, ParameterError


@dataclass(frozen=True)
class SettingsRouter:
    system: str
    schemas: dict[str, tuple[Param, ...]]            # node name -> its schema
    stack: frozenset = field(default_factory=frozenset)      # settings the system reads itself
    derived: frozenset = field(default_factory=frozenset)    # node parameters the stack sets, never a user
    prefixed: tuple[str, ...] = ()                   # e.g. ("plant.k_s", ...): settings of another form

    def known(self) -> set[str]:
        names = {p.name for schema in self.schemas.values() for p in schema} - self.derived
        return names | set(self.stack) | set(self.prefixed)

    def check(self, settings: dict, hint: str = "") -> None:
        """ParameterError naming the first setting that no node and no part of the stack takes."""
        known = self.known()
        unused = sorted(set(settings) - known)
        if unused:
            raise ParameterError(unused[0], settings[unused[0]],
                                 f"a setting of the {self.system} stack: " + ", ".join(sorted(known)) + hint)

    def params(self, node: str, settings: dict) -> dict:
        """The settings node `node`'s schema declares (`settings` checked, with what the stack adds)."""
        return pick(self.schemas[node], settings)


def pick(schema, settings: dict) -> dict:
    """The settings a schema declares."""
    names = {p.name for p in schema}
    return {k: v for k, v in settings.items() if k in names}
