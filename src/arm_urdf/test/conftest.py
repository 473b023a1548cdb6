"""Test support of arm_urdf's tests: the rows docs/parameters.md publishes for a node of the urdf system."""
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def section_rows(heading: str) -> dict[str, str]:
    """The rows of the parameter table under `### HEADING` of docs/parameters.md (its first table: the second
    holds the default scenario's values of the shared ones), by parameter name."""
    lines = (REPO / "docs" / "parameters.md").read_text(encoding="utf-8").splitlines()
    rows = {}
    for line in lines[lines.index(f"### {heading}") + 1:]:
        if line.startswith("#") or (rows and not line.startswith("|")):
            break
        if line.startswith("| `"):
            rows[line.split("`")[1]] = line
    return rows


@pytest.fixture
def published():
    """section_rows(heading): a node's parameter rows as docs/parameters.md publishes them. Skipped in a copy of
    src/ and tests/ alone (the mutation runner's), which has no docs/."""
    if not (REPO / "docs" / "parameters.md").is_file():
        pytest.skip("no docs/parameters.md in this copy of the repository")
    return section_rows
