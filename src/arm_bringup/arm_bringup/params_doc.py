"""docs/parameters.md, written from the parameter schemas: every node of every registered system, and the settings.

    python -m arm_bringup.params_doc docs/parameters.md            # write it
    python -m arm_bringup.params_doc docs/parameters.md --check    # exit 1 when the file is not what we write

Each system is documented through the nodes of its default scenario (its conformance scenario, else its first):
`System.resolve(settings)` gives every NodeSpec with its schema and the values that scenario runs with. A node
that several systems run (the driver, the sim) is documented once, with the parameters every one of them shares;
each system adds its own (the sim's plant) and the values its scenario gives. A system's own settings are the
`Param`s its nodes module defines that no node declares (rrr's `case`), and any scenario setting no node accepts
as written (flex2's `controller`): those undeclared ones are described by their scenario file's comment.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from arm_common import scenarios, system
from arm_common.parameters import Param, ParameterError, check

COMMAND = "python -m arm_bringup.params_doc docs/parameters.md"
# Where the launch settings may be declared as Params; until they are, FALLBACK_LAUNCH describes them.
LAUNCH_MODULES = ("arm_common.system", "arm_bringup.layout", "arm_bringup.launcher", "arm_bringup.foxglove_settings",
                  "arm_recording.parameters")
FALLBACK_LAUNCH = {
    "compose": Param("compose", "bool", False, "true: the alias of layout=composed"),
    "layout": Param("layout", "str", "distributed", "which nodes share a process: distributed (a process per node), "
                    "composed (one process), containers (the sim and the driver, the controllers, the recorder), "
                    "or groups of node names, a group's names joined by '+', groups separated by ','; the topics, "
                    "recording and numbers are the same in every layout"),
}


# ----------------------------------------------------------------------------------------------- what we document
@dataclass
class Setting:
    """A setting of a system that is not a node parameter: declared (param) or only written in a scenario file."""
    name: str
    param: Param | None
    value: object            # in the default scenario (missing: the Param's default)
    comment: str = ""        # the scenario file's comment, for an undeclared setting


@dataclass
class SystemDoc:
    system: system.System
    scenario: scenarios.Scenario            # the default one, whose nodes are shown
    others: list                            # the system's other scenarios
    nodes: list                             # NodeSpec, validated
    settings: list                          # Setting


def declared_params(module) -> list[Param]:
    """Every Param a module defines at top level (alone or in a tuple), in order, once each."""
    out = []
    for value in vars(module).values():
        items = value if isinstance(value, tuple) else (value,)
        out += [p for p in items if isinstance(p, Param) and p not in out]
    return out


def scenario_comments(path: Path | None) -> dict:
    """{setting: the comment after it} of a scenario file (`  controller: pd_ff   # pd | pd_ff | pid_ff`)."""
    if path is None:
        return {}
    found = {}
    for line in path.read_text().splitlines():
        m = re.match(r"^\s+([A-Za-z_][A-Za-z0-9_]*):[^#]*#\s*(.+)$", line)
        if m:
            found[m.group(1)] = m.group(2).strip()
    return found


def accepts(p: Param, value) -> bool:
    try:
        check(p, value)
    except ParameterError:
        return False
    return True


def system_settings(sys_: system.System, scenario: scenarios.Scenario, all_scenarios: list, nodes: list) -> list:
    in_nodes = [p for n in nodes for p in n.schema]
    by_name = {p.name: p for p in in_nodes}
    module = importlib.import_module(sys_.nodes.partition(":")[0])
    out = [Setting(p.name, p, scenario.settings.get(p.name, p.default))
           for p in declared_params(module) if p not in in_nodes]
    seen = {s.name for s in out} | set(system.LAUNCH_SETTINGS)
    for scn in all_scenarios:
        comments = scenario_comments(scn.source)
        for key, value in scn.settings.items():
            if key in seen or (key in by_name and accepts(by_name[key], value)):
                continue
            seen.add(key)
            out.append(Setting(key, None, scenario.settings.get(key), comments.get(key, "")))
    return out


def collect() -> list[SystemDoc]:
    every = scenarios.available()
    docs = []
    for name, sys_ in system.registry().items():
        own = [s for s in every if s.system == name]
        if not own:
            raise LookupError(f"system {name!r} has no scenario file")
        default = sys_.conformance.scenario if sys_.conformance else own[0].name
        scenario = next((s for s in own if s.name == default), None) or scenarios.load(default)
        with contextlib.redirect_stderr(io.StringIO()):     # a stack may report its planning on stderr
            nodes = sys_.resolve(scenario.settings)
        docs.append(SystemDoc(sys_, scenario, [s for s in own if s.name != scenario.name], nodes,
                              system_settings(sys_, scenario, own, nodes)))
    return docs


def launch_settings() -> list[Param]:
    declared = {}
    for module_name in LAUNCH_MODULES:
        with contextlib.suppress(ImportError):
            for p in declared_params(importlib.import_module(module_name)):
                declared.setdefault(p.name, p)
    return [declared.get(name) or FALLBACK_LAUNCH[name] for name in system.LAUNCH_SETTINGS]


def recorder_parameters() -> tuple:
    from arm_recording.recorder_node import RECORDER_PARAMETERS
    return RECORDER_PARAMETERS


def shared_parameters(docs: list[SystemDoc]) -> dict:
    """{(package, executable): the Params every system that runs it declares alike} for nodes of 2+ systems."""
    schemas = {}
    for d in docs:
        for n in d.nodes:
            schemas.setdefault((n.package, n.executable), []).append(n.schema)
    return {key: [p for p in found[0] if all(p in s for s in found[1:])]
            for key, found in schemas.items() if len(found) > 1}


# ------------------------------------------------------------------------------------------------------ rendering
def literal(v) -> str:
    """A value as one writes it in a scenario file or after `--set`."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        short = f"{v:g}"
        return short if float(short) == v and len(short) < len(repr(v)) else repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(literal(x) for x in v) + "]"
    if isinstance(v, str):
        return v if v else '""'
    return str(v)


def code(v) -> str:
    return f"`{literal(v)}`".replace("|", "\\|")


def cell(text: str) -> str:
    return text.replace("|", "\\|")


def allowed(p: Param) -> str:
    if p.choices:
        return ", ".join(code(c) for c in p.choices)
    parts = []
    if p.length is not None:
        parts.append(f"length {p.length}")
    if p.min is not None or p.max is not None:
        number = int if p.type == "int" else float
        lo = "−∞" if p.min is None else literal(number(p.min))
        hi = "∞" if p.max is None else literal(number(p.max))
        parts.append(("each in " if p.type.endswith("_array") else "") + f"[{lo}, {hi}]")
    if p.allow_inf:
        parts.append("or `.inf` (unlimited)")
    return ", ".join(parts)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def table(schema, values: dict | None = None, scenario: str = "") -> list[str]:
    """A schema as rows; with `values`, a last column holds the scenario's value where it is not the default."""
    head = "| parameter | type | default | unit | range / choices | description |"
    rule = "|---|---|---|---|---|---|"
    if values is not None:
        head, rule = head + f" in `{scenario}` |", rule + "---|"
    rows = [head, rule]
    for p in schema:
        live = " **Live** (`ros2 param set` while it runs)." if p.live else ""
        row = (f"| `{p.name}` | {p.type} | {code(p.default)} | {cell(p.unit)} | {allowed(p)} | "
               f"{cell(p.description)}{live} |")
        if values is not None:
            row += f" {code(values[p.name]) if values.get(p.name, p.default) != p.default else ''} |"
        rows.append(row)
    return rows


def node_heading(owner: str, n) -> str:
    return f"{owner}: {n.name}"


PREAMBLE = [
    "# Parameter reference", "",
    f"<!-- Written by `{COMMAND}` from the parameter schemas; edit the schemas, not this file. -->", "",
    "Every node declares its parameters in one schema (`arm_common.parameters.Param`: type, default, unit, "
    "range, description). This page is written from those schemas, and a test fails when it differs from them.",
    "",
    "A run's settings are its scenario file's `settings` and the `--set key=value` overrides of `arm run`. A "
    "setting named after a node parameter goes to every node of the run that declares it (`Ts`, `k_t`, the "
    "model's masses...). The other settings belong to the system: they choose the nodes, or the values the "
    "stack derives for them. Every value is checked before any process starts: a bad one stops the run with "
    "exit code 2, naming the parameter, its value and what is allowed. The resolved parameter files of a run "
    "are in `bags/<run>/run/params/`.", "",
    "Values are written as in a scenario file or after `--set`: `.inf` is unlimited, `null` leaves the choice "
    "to the system. The last column of a node's table gives the value its system's default scenario runs "
    "with, where that is not the default (the values the stack derives included).", ""]


def render() -> str:
    """The whole page: the preamble, its contents, the launch settings, the shared nodes, then every system."""
    docs = collect()
    shared = shared_parameters(docs)
    out = PREAMBLE + contents(docs, shared) + launch_section() + shared_section(docs, shared)
    for d in docs:
        out += render_system(d, shared)
    return "\n".join(out).rstrip() + "\n"


def contents(docs: list[SystemDoc], shared: dict) -> list[str]:
    """The list of sections, with a link to every node's."""
    out = ["## Contents", "", "- [Launch settings](#launch-settings)",
           "- [Nodes of several systems](#nodes-of-several-systems): "
           + ", ".join(f"[{executable}](#{slug(f'shared: {executable}')})" for _, executable in shared)
           + f", [recorder](#{slug('shared: recorder')})"]
    for d in docs:
        name = d.system.name
        links = ([f"[settings](#{slug(f'{name}: settings')})"] if d.settings else []) + \
            [f"[{n.name}](#{slug(node_heading(name, n))})" for n in d.nodes]
        out.append(f"- [{name}](#{slug(name)}): " + ", ".join(links))
    return out


def launch_section() -> list[str]:
    """The settings that place a run in processes, for every system."""
    out = ["", "## Launch settings", "",
           "How a run is placed in processes, for every system. No node gets them.", "",
           "| setting | type | default | range / choices | description |", "|---|---|---|---|---|"]
    return out + [f"| `{p.name}` | {p.type} | {code(p.default)} | {allowed(p)} | {cell(p.description)} |"
                  for p in launch_settings()]


def shared_section(docs: list[SystemDoc], shared: dict) -> list[str]:
    """The nodes several systems run, with the parameters every one of them shares, and the recorder."""
    out = ["", "## Nodes of several systems", "",
           "The parameters below are the same in every system that runs the node. Each system's section adds the "
           "node's parameters of that system alone, and the values its scenario gives.", ""]
    for (package, executable), common in shared.items():
        users = [d.system.name for d in docs if any((n.package, n.executable) == (package, executable)
                                                    for n in d.nodes)]
        out += [f"### shared: {executable}", "", f"`ros2 run {package} {executable}`, in {', '.join(users)}.", ""]
        out += table(common) + [""]
    out += ["### shared: recorder", "",
            "`ros2 run arm_recording recorder`, in every run (`arm run` starts it first and gives it `bag` and "
            "`run_info`).", ""]
    return out + table(recorder_parameters()) + [""]


def render_system(d: SystemDoc, shared: dict) -> list[str]:
    """A system's section: what it is, its scenarios and nodes, its own settings, then each node."""
    name, scn = d.system.name, d.scenario
    out = [f"## {name}", "", d.system.description[:1].upper() + d.system.description[1:] + ".", "",
           f"Default scenario `{scn.name}`: {scn.description}."]
    if d.others:
        out[-1] += " Also: " + "; ".join(f"`{s.name}` ({s.description})" for s in d.others) + "."
    out += ["", f"Nodes of `{scn.name}`: " + ", ".join(f"`{n.name}` (`{n.package}/{n.executable}`)"
                                                      for n in d.nodes) + ", and the recorder.", ""]
    if d.settings:
        out += settings_table(d)
    for n in d.nodes:
        out += node_section(name, scn.name, n, shared)
    return out


def settings_table(d: SystemDoc) -> list[str]:
    """The settings of the system itself, declared or only written in its scenario files (those marked †)."""
    scenario = d.scenario.name
    out = [f"### {d.system.name}: settings", "", "Settings of the system itself, not node parameters:", "",
           "| setting | type | default | unit | range / choices | description | in `" + scenario + "` |",
           "|---|---|---|---|---|---|---|"]
    for s in d.settings:
        if s.param is not None:
            p = s.param
            value = code(s.value) if s.value != p.default else ""
            out.append(f"| `{p.name}` | {p.type} | {code(p.default)} | {cell(p.unit)} | {allowed(p)} | "
                       f"{cell(p.description)} | {value} |")
        else:
            kind = {bool: "bool", int: "int", float: "float", str: "str"}.get(type(s.value), "")
            out.append(f"| `{s.name}` | {kind} | | | | {cell(s.comment)} † | {code(s.value)} |")
    if any(s.param is None for s in d.settings):
        out += ["", "† Not declared as a `Param`: the description is the comment in the scenario file."]
    return out + [""]


def node_section(system_name: str, scenario: str, n, shared: dict) -> list[str]:
    """A node of a system: its whole table, or for a shared node its own parameters and the shared values."""
    out = [f"### {node_heading(system_name, n)}", ""]
    key = (n.package, n.executable)
    if key not in shared:
        return out + [f"`ros2 run {n.package} {n.executable}`", ""] + table(n.schema, n.params, scenario) + [""]
    common = shared[key]
    own = [p for p in n.schema if p not in common]
    out += [f"The [parameters of every `{n.executable}`](#{slug(f'shared: {n.executable}')})"
            + (f", and those of {system_name} alone:" if own else "."), ""]
    if own:
        out += table(own, n.params, scenario) + [""]
    changed = [p for p in common if n.params[p.name] != p.default]
    if not changed:
        return out + [f"`{scenario}` runs the shared ones at their defaults.", ""]
    return out + [f"`{scenario}` runs the shared ones with:", "", "| parameter | value |", "|---|---|"] + \
        [f"| `{p.name}` | {code(n.params[p.name])} |" for p in changed] + [""]


# ----------------------------------------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m arm_bringup.params_doc",
                                     description="write the parameter reference from the schemas")
    parser.add_argument("path", help="the file to write (docs/parameters.md)")
    parser.add_argument("--check", action="store_true", help="exit 1 when the file differs from what we write")
    args = parser.parse_args(argv)
    try:
        text = render()
    except (ValueError, LookupError, OSError, ImportError) as err:   # ParameterError is a ValueError
        print(f"params_doc: cannot document the schemas: {err}", file=sys.stderr)
        return 2
    path = Path(args.path)
    if args.check:
        if not path.is_file() or path.read_text() != text:
            print(f"{path} is stale: regenerate it with `{COMMAND}`", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
