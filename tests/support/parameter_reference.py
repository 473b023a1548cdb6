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


def check_against_reference(schema, rows: str, section: str, shared: bool = False) -> None:
    """Every Param of `schema` is its row of the parameter reference: type, default, unit, bounds, choices,
    length, whether +inf is allowed, whether it is live, and its description. `rows` are the reference's rows,
    copied into the test from docs/parameters.md's `section` (and checked against the file where the checkout
    has it: the mutation runner's copy holds src/ and tests/ alone). With `shared`, the rows may also stand
    under the section of the rows every system's node shares ("shared: <node>"), after the system's own."""
    if REFERENCE.is_file():
        published = section_of_reference(section)
        if shared:
            published += section_of_reference("shared: " + section.split(": ")[1])
        assert all(line in published for line in rows.strip().splitlines()), f"not docs/parameters.md's {section}"
    parsed = parse_rows(rows)
    assert set(parsed) >= {p.name for p in schema}
    for p in schema:
        kind, default, unit, bounds, description = parsed[p.name]
        assert kind == p.type, p.name
        value = _value(default.strip("`"))
        assert value == p.default, p.name
        assert type(value) is type(p.default) or p.type in ("float", "float_array"), p.name
        assert unit == p.unit, p.name
        assert {k: getattr(p, k) for k in ("min", "max", "choices", "length", "allow_inf")} == expected_range(bounds), \
            p.name
        assert p.live == description.endswith(LIVE), p.name
        assert description.removesuffix(LIVE) == p.description, p.name
