"""The files the repository keeps that a generator writes are what it writes now: the parameter reference
(arm_bringup.params_doc) and the Foxglove layouts of flex2 and of a URDF arm (arm_bringup.foxglove_layout)."""
from pathlib import Path

import pytest

from arm_bringup import params_doc

REPO = Path(__file__).resolve().parents[2]


def test_the_committed_parameter_reference_is_what_the_schemas_give():
    doc = REPO / "docs" / "parameters.md"
    assert doc.is_file(), f"docs/parameters.md is missing: run `{params_doc.COMMAND}`"
    assert doc.read_text() == params_doc.render(), f"docs/parameters.md is stale: run `{params_doc.COMMAND}`"


@pytest.mark.parametrize("name", ["flex2", "urdf"])
def test_the_committed_foxglove_layout_is_current(name):
    pytest.importorskip("foxglove.layouts")
    from arm_bringup.foxglove_layout import layout_json
    assert (REPO / "docs" / "foxglove" / f"{name}.json").read_text() == layout_json(name), \
        f"stale: python -m arm_bringup.foxglove_layout docs/foxglove/{name}.json"
