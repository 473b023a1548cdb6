"""docs/parameters.md's rows read as a Param's fields: the `published` fixture of the arms' schema tests."""
import math
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _literal(text: str):
    """A value as docs/parameters.md writes it (a scenario file's literal)."""
    text = text.strip().strip("`")
    if text.startswith("["):
        return [_literal(item) for item in text[1:-1].split(", ")] if text != "[]" else []
    special = {"null": None, "true": True, "false": False, ".inf": math.inf, "-.inf": -math.inf, '""': ""}
    if text in special:
        return special[text]
    try:
        return float(text)
    except ValueError:
        return text


def _bound(text: str):
    return None if text in ("−∞", "∞") else float(text)


def published_parameters(section: str) -> dict:
    """The rows of docs/parameters.md under the heading `### <section>`: name -> its published type, default,
    unit, range (min, max, length, choices, allow_inf) and description."""
    lines = (REPO / "docs" / "parameters.md").read_text().splitlines()
    rows = {}
    for line in lines[lines.index(f"### {section}") + 1:]:
        if line.startswith("#"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if line.startswith("| `") and len(cells) >= 6:     # not the "runs the shared ones with" table
            name, kind, default, unit, allowed, description = cells[:6]
            bounds = re.search(r"\[(\S+), (\S+)\]", allowed)
            length = re.search(r"length (\d+)", allowed)
            rows[name.strip("`")] = {
                "type": kind, "default": _literal(default), "unit": unit.replace("\\|", "|"),
                "min": _bound(bounds.group(1)) if bounds else None, "max": _bound(bounds.group(2)) if bounds else None,
                "length": int(length.group(1)) if length else None,
                "choices": tuple(re.findall(r"`([^`]*)`", allowed)) if not bounds and not length else (),
                "allow_inf": "`.inf` (unlimited)" in allowed, "description": description.replace("\\|", "|")}
    return rows


def as_published(p) -> dict:
    """A Param in the published row's terms (numbers as floats)."""
    def number(v):
        if isinstance(v, list):
            return [number(x) for x in v]
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    return {"type": p.type, "default": number(p.default), "unit": p.unit,
            "min": None if p.min is None else float(p.min), "max": None if p.max is None else float(p.max),
            "length": p.length, "choices": tuple(p.choices), "allow_inf": p.allow_inf, "description": p.description}


@pytest.fixture
def published():
    """published_parameters(section), and as_published(param) to compare a Param with its row."""
    return published_parameters, as_published
