"""What flex1's parameter schemas are held to: the parameter reference users read, docs/parameters.md."""
import pytest
from parameter_reference import LIVE, REFERENCE, _value, expected_range, parse_rows, section_of_reference


def check_against_reference(schema, rows: str, section: str) -> None:
    """Every Param of `schema` is its row of the parameter reference: type, default, unit, bounds, choices,
    length, whether +inf is allowed, whether it is live, and its description. `rows` are the reference's rows,
    copied into the test from docs/parameters.md's `section` (and checked against the file where the checkout
    has it: the mutation runner's copy holds src/ and tests/ alone)."""
    if REFERENCE.is_file():
        published = section_of_reference(section)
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


@pytest.fixture
def parameter_reference():
    return check_against_reference
