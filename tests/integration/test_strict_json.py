"""No NaN or Infinity in any JSON a run writes or publishes (RFC 8259; a JavaScript reader such as
Foxglove's panels refuses them): a default `arm run`'s recording (every String message, the metadata) and
every .json file of its folder, parsed with a strict parser. The by-hand start test checks its bags too."""
from stack_helpers import arm, json_strings_of, strict_json


def test_every_json_text_of_a_default_run_is_strict(bags):
    out = bags / "run"
    arm("run", "flex2-point", "--set", "duration=0.2", "--no-plots", "--out", str(out))
    assert json_strings_of(out) >= 6   # the five nodes' and the sim's descriptions at least
    files = sorted(out.rglob("*.json"))
    assert out / "report.json" in files and out / "run" / "run_info.json" in files
    for path in files:
        strict_json(path.read_text(), str(path))
    window = strict_json((out / "run" / "run_info.json").read_text(), "run_info")["window"]
    assert window == [15.0, 20.0]   # flex2-point's window: a finite one is still a number
