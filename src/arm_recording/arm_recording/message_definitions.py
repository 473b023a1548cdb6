"""Full ROS 2 message definitions and type hashes, found through the ament index (no rclpy).

rosbag2 stores, for every topic type, a "complete message definition" as the MCAP schema
(encoding ``ros2msg``): the type's own ``.msg`` text, then for every type it depends on,
recursively, an 80-character line of ``=``, a line ``MSG: <name>`` and that type's ``.msg`` text.
This module rebuilds that text byte for byte the way rosbag2 (``rosbag2_cpp``'s
``LocalMessageDefinitionSource``) does, so that a bag we write carries the same schema as one
recorded by ``ros2 bag record``:

* each ``.msg`` file is taken verbatim (comments and trailing newline included);
* the dependencies of one definition are the non-primitive field types at the start of a line,
  qualified with the package of the referring file when they have no package, kept as a *sorted
  set* of names as written (``std_msgs/Header``, not ``std_msgs/msg/Header``);
* they are walked depth first and each type is emitted only once, preceded by ``"\\n"``, the
  ``=`` line and ``MSG: <name as written>``.

The type hash (``RIHS01_...``) comes from the type description ``<Type>.json`` that rosidl
installs next to the ``.msg`` file; it is what rosbag2 stores as ``topic_type_hash`` /
``type_description_hash``.
"""
from __future__ import annotations

import functools
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

SEPARATOR = "=" * 80
SCHEMA_ENCODING = "ros2msg"

# Same pattern as rosbag2: a type token at the start of the text or of a line (after optional
# whitespace), an optional array suffix, then whitespace. Comment lines start with '#', so they
# never match; constants ("byte OK=0") match their primitive type, which is filtered out below.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string",
})
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")


class DefinitionNotFoundError(LookupError):
    """A type's ``.msg`` file is not in any prefix of the ament index."""


@dataclass(frozen=True)
class MessageDefinition:
    """What a bag needs to describe one topic type."""

    type_name: str  # canonical "pkg/msg/Type"
    text: str  # the complete concatenated ros2msg definition
    type_hash: str  # "RIHS01_..." or "" when the package installs no type description
    encoding: str = SCHEMA_ENCODING


def ament_prefixes() -> tuple[str, ...]:
    """The install prefixes listed in ``AMENT_PREFIX_PATH``, in search order."""
    return tuple(p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p)


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``"pkg/msg/Type"`` or ``"pkg/Type"`` -> ``("pkg", "msg", "Type")``."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f"not a ROS interface type name: {type_name!r}")
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def canonical_type_name(type_name: str) -> str:
    """``"std_msgs/Header"`` -> ``"std_msgs/msg/Header"``."""
    return "/".join(split_type_name(type_name))


def parse_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of one ``.msg`` text, as rosbag2 finds them, sorted."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    # rosbag2 keeps them in a std::set<std::string>: byte-wise sorted order.
    return sorted(found)


def find_interface_file(type_name: str, suffix: str, prefixes: tuple[str, ...] | None = None) -> Path:
    """Path of ``share/<pkg>/<ns>/<Type><suffix>`` in the first prefix that has the package."""
    package, namespace, name = split_type_name(type_name)
    prefixes = ament_prefixes() if prefixes is None else prefixes
    relative = Path("share", package, namespace, name + suffix)
    # ament_index_cpp picks the first prefix that registers the package; a prefix without the
    # marker but with the file is accepted after that, for hand-made prefixes.
    marked = [p for p in prefixes
              if Path(p, "share", "ament_index", "resource_index", "packages", package).exists()]
    for prefix in marked + [p for p in prefixes if p not in marked]:
        candidate = Path(prefix) / relative
        if candidate.is_file():
            return candidate
    raise DefinitionNotFoundError(
        f"{relative} not found in AMENT_PREFIX_PATH={os.pathsep.join(prefixes) or '(empty)'}")


@functools.lru_cache(maxsize=None)
def _msg_text(type_name: str, prefixes: tuple[str, ...]) -> str:
    # newline="" keeps the file's bytes as they are (rosbag2 reads it in binary).
    with open(find_interface_file(type_name, ".msg", prefixes), encoding="utf-8", newline="") as f:
        return f.read()


def full_text(type_name: str, prefixes: tuple[str, ...] | None = None) -> str:
    """The complete ros2msg definition of ``type_name``, as rosbag2 writes it into a bag."""
    prefixes = ament_prefixes() if prefixes is None else prefixes
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:  # rosbag2 stops at the same depth; only a cyclic definition gets here
            raise RecursionError(f"definition of {type_name} nests too deeply")
        text = _msg_text(canonical_type_name(name), prefixes)
        package = split_type_name(name)[0]
        for dependency in parse_dependencies(text, package):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{SEPARATOR}\nMSG: {dependency}\n" + append(dependency, depth - 1)
        return text

    return append(type_name, 50)


def type_hash(type_name: str, prefixes: tuple[str, ...] | None = None) -> str:
    """The ``RIHS01_...`` hash of ``type_name`` from its installed type description, or ``""``."""
    canonical = canonical_type_name(type_name)
    try:
        path = find_interface_file(canonical, ".json", prefixes)
    except DefinitionNotFoundError:
        return ""  # packages built before Iron install no type description
    with open(path, encoding="utf-8") as f:
        description = json.load(f)
    for entry in description.get("type_hashes", []):
        if entry.get("type_name") == canonical:
            return entry["hash_string"]
    return ""


def message_definition(type_name: str, prefixes: tuple[str, ...] | None = None) -> MessageDefinition:
    """Everything a bag writer needs for one topic type."""
    prefixes = ament_prefixes() if prefixes is None else tuple(prefixes)
    return MessageDefinition(
        type_name=canonical_type_name(type_name),
        text=full_text(type_name, prefixes),
        type_hash=type_hash(type_name, prefixes),
    )
