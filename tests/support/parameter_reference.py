"""The parameter reference users read (docs/parameters.md), for the tests that hold a node's schema to it."""
import json
import math
import re
from pathlib import Path

import pytest

REFERENCE = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
LIVE = " **Live** (`ros2 param set` while it runs)."


def _parameter_reference() -> str | None:
    """docs/parameters.md of this checkout, else of the checkout the workspace was built from (a scratch copy of
    src/ and tests/, as the mutation runner makes, has no docs/); None when neither is found."""
    here = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
    if here.is_file():
        return here.read_text()
    try:
        from ament_index_python.packages import get_package_share_directory
        package_xml = (Path(get_package_share_directory("arm_common")) / "package.xml").resolve()
    except Exception:   # not installed
        return None
    built = package_xml.parents[2] / "docs" / "parameters.md"
    return built.read_text() if built.is_file() else None


@pytest.fixture
def published_rows():
    """heading -> the table rows of that section of docs/parameters.md, the reference users read."""
    text = _parameter_reference()
    if text is None:
        pytest.skip("no docs/parameters.md beside this checkout")

    def rows(heading: str) -> list[str]:
        section = text.split(f"\n### {heading}\n", 1)[1].split("\n#", 1)[0]
        return [line for line in section.splitlines() if line.startswith("| `")]
    return rows


def parse_rows(rows: str) -> dict[str, list[str]]:
    """Rows of a parameter table (| `name` | type | default | unit | range | description | ...): name → cells."""
    parsed = {}
    for line in rows.strip().splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        parsed[cells[0].strip("`")] = cells[1:6]
    return parsed


def section_of_reference(section: str) -> str:
    """The text under `### {section}` in docs/parameters.md."""
    text = REFERENCE.read_text(encoding="utf-8")
    start = text.index(f"\n### {section}\n") + 1
    ends = [i for i in (text.find("\n### ", start), text.find("\n## ", start)) if i != -1]
    return text[start:min(ends, default=len(text))]


def _value(text: str):
    """A cell's value: a JSON number, list or bool, `.inf`, or else the text itself."""
    if text == ".inf":
        return math.inf
    try:
        return json.loads(text)
    except ValueError:
        return text


def _number(text: str):
    return None if text == "∞" else float(text)


def expected_range(cells: str) -> dict:
    """min, max, choices, length and allow_inf as the reference's range cell states them."""
    out = {"min": None, "max": None, "choices": (), "length": None, "allow_inf": cells.endswith("(unlimited)")}
    if cells.startswith("`"):
        out["choices"] = tuple(c.strip().strip("`") for c in cells.split(","))
        return out
    length = re.match(r"length (\d+)", cells)
    if length:
        out["length"] = int(length.group(1))
    bounds = re.search(r"\[([^,\]]+), ([^\]]+)\]", cells)
    if bounds:
        out["min"], out["max"] = _number(bounds.group(1)), _number(bounds.group(2))
    return out
