"""Process layouts: which nodes of a run share an OS process (the setting `layout`).

    layout=distributed     a process per node (the default)
    layout=composed        every node in one process (`compose=true` is its alias)
    layout=containers      three containers: the plant side (sim and the drive), the controllers, the recorder
    layout=GROUP,GROUP...  groups of node names, the names of a group joined by '+', e.g.
                           layout=sim+current_driver,lqr_pid+feedforward   (',' or, quoted, '|' between groups)

Nodes that no group names get a process each; the recorder is a node like the others. A process that holds one
node is named after it, one that holds every node `composed`, any other its nodes joined by '+'. Plain Python:
the launcher turns a LayoutError into exit code 2 before anything starts.
"""
from __future__ import annotations

import re

COMPOSED = "composed"
SIM, RECORDER = "sim", "recorder"
DRIVE_PACKAGE = "arm_motor_drive"
ALLOWED = ("distributed, composed, containers, or groups of node names: a group's names joined by '+', "
           "groups separated by ',' (e.g. sim+current_driver,recorder)")


class LayoutError(ValueError):
    """A `layout` or `compose` setting that names no layout of this run's nodes."""


def layout_setting(settings: dict) -> str:
    """The run's layout from its settings: `layout`, or its alias `compose` (true: composed)."""
    compose = settings.get("compose")
    if compose is not None and not isinstance(compose, bool):
        raise LayoutError(f"setting 'compose' = {compose!r} is invalid: allowed true or false")
    layout = settings.get("layout")
    if layout is None:
        return COMPOSED if compose else "distributed"
    if not isinstance(layout, str) or not layout.strip():
        raise LayoutError(f"setting 'layout' = {layout!r} is invalid: allowed {ALLOWED}")
    if compose and layout.strip() != COMPOSED:   # compose=false is the scenarios' default: layout decides
        raise LayoutError(f"setting 'compose' = true contradicts layout = {layout!r}: give one of them "
                          "(compose=true is layout=composed)")
    return layout.strip()


def plan(layout: str, nodes: list[tuple[str, str]]) -> list[tuple[str, ...]]:
    """The processes of a run: tuples of node names, in the order they start.

    `nodes`: (name, package) of every node in start order (the recorder first, the sim last); a process's
    nodes keep that order, and processes start in the order of their first node."""
    names = [n for n, _ in nodes]
    if layout == "distributed":
        groups = []
    elif layout == COMPOSED:
        groups = [names]
    elif layout == "containers":
        plant = [n for n, package in nodes if n == SIM or package == DRIVE_PACKAGE]
        groups = [plant, [n for n in names if n not in plant and n != RECORDER]]
    else:
        groups = _parse_groups(layout, names)
    placed = {n for g in groups for n in g}
    groups = [g for g in groups if g] + [[n] for n in names if n not in placed]
    position = {n: i for i, n in enumerate(names)}
    return sorted((tuple(sorted(g, key=position.__getitem__)) for g in groups), key=lambda g: position[g[0]])


def _parse_groups(layout: str, names: list[str]) -> list[list[str]]:
    """The groups a layout of node names writes, each name checked: one of the run's, in one group only."""
    groups, seen = [], {}
    for i, text in enumerate(re.split(r"[,|]", layout)):
        group = [n.strip() for n in text.split("+")]
        if not all(group):
            raise LayoutError(f"setting 'layout' = {layout!r} is invalid: group {i + 1} ({text.strip()!r}) has an "
                              f"empty node name; allowed {ALLOWED}")
        for name in group:
            if name not in names:
                raise LayoutError(f"setting 'layout' = {layout!r} is invalid: no node {name!r} in this run "
                                  f"(its nodes: {', '.join(names)}); allowed {ALLOWED}")
            if name in seen:
                where = "twice in one group" if seen[name] == i else "in two groups"
                raise LayoutError(f"setting 'layout' = {layout!r} is invalid: node {name!r} is {where}; "
                                  "a node runs in exactly one process")
            seen[name] = i
        groups.append(group)
    return groups


def process_name(group: tuple[str, ...], every_node: list[str]) -> str:
    """A process's name (its log file, its key in pids.json and resources.json)."""
    if len(group) == 1:
        return group[0]
    return COMPOSED if set(group) == set(every_node) else "+".join(group)
