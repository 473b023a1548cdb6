"""The parameter reference as the generator writes it from the schemas, for every registered system
(arm_bringup.params_doc; that docs/parameters.md is what it writes is tests/project/test_generated_files.py's)."""
import pytest

from arm_bringup import params_doc
from arm_common import system

@pytest.fixture(scope="module")
def written() -> str:
    return params_doc.render()


def test_every_registered_system_and_node_has_its_section(written):
    for doc in params_doc.collect():
        assert f"\n## {doc.system.name}\n" in written
        for node in doc.nodes:
            assert f"\n### {params_doc.node_heading(doc.system.name, node)}\n" in written
    assert [d.system.name for d in params_doc.collect()] == list(system.registry())


def test_a_shared_node_lists_each_systems_own_values(written):
    rrr = written.split("\n## rrr\n")[1]
    assert "| `q0` |" in rrr                      # the rrr plant's own sim parameter
    assert "| `command` | `zoh` |" in rrr          # the driver's value the rrr stack sets


def test_check_exits_1_with_one_line_when_stale_and_0_when_current(tmp_path, capsys, monkeypatch, written):
    monkeypatch.setattr(params_doc, "render", lambda: written)
    path = tmp_path / "parameters.md"
    path.write_text(written + "edited by hand\n")
    assert params_doc.main([str(path), "--check"]) == 1
    message = capsys.readouterr().err
    assert message.count("\n") == 1 and "stale" in message and params_doc.COMMAND in message
    assert params_doc.main([str(path)]) == 0
    assert params_doc.main([str(path), "--check"]) == 0
    assert path.read_text() == written
