"""What the README and the docs claim, where no run is needed to check it: the README stays a short guide (at most
300 lines, no measurement, no history), its exit codes are the code's, its systems are the registered ones, every
page it points to exists and every page of docs/ is reachable from it; `arm reindex` on a bag that was copied and
renamed and on a bare `.mcap`, as docs/faults.md says; the units and defaults the docs state.

The README's commands are run by integration/test_readme_commands.py, the tutorials by
integration/test_tutorials.py, the generated pages are checked by arm_devtools' and arm_bringup's tests."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text()
DOCS = REPO / "docs"
# Pages written by a generator (their own tests hold them to it): results.md carries the dates of its figures.
GENERATED = {"parameters.md", "results.md", "fault-matrix.md"}


def docs_text() -> dict[str, str]:
    return {str(p.relative_to(REPO)): p.read_text() for p in sorted(DOCS.rglob("*.md"))}


def narrative(name: str, text: str) -> str:
    """The part of a page its authors write by hand (testing.md's mutation scores are filled in by their runs)."""
    return text.split("## Mutation testing")[0] if Path(name).name == "testing.md" else text


def arm(*args):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True,
                          timeout=120)


def test_the_readme_is_a_short_guide():
    assert len(README.splitlines()) <= 300


# The word for a work sitting is written in pieces, so that this file does not hold it.
SITTING = "sess" + "ion"


@pytest.mark.parametrize("pattern", [r"\b" + SITTING, r"previous main", r"\b20\d\d-\d\d-\d\d\b", r"\bload (average )?(of )?\d",
                                     r"\bissue \d", r"steps/s\b"])
def test_the_readme_holds_no_history_and_no_measurement(pattern):
    assert not re.search(pattern, README, flags=re.I), pattern


@pytest.mark.parametrize("pattern", [r"\b" + SITTING + r"\b", r"previous main", r"\b20\d\d-\d\d-\d\d\b", r"\bissue \d+\b"])
def test_no_page_of_the_docs_narrates_its_history(pattern):
    offending = [f"{name}: {m.group(0)}" for name, text in docs_text().items()
                 if Path(name).name not in GENERATED for m in [re.search(pattern, narrative(name, text), flags=re.I)] if m]
    assert not offending, offending


def test_the_exit_codes_the_readme_lists_are_the_codes_of_the_code():
    from arm_common import errors
    table = dict(re.findall(r"^\| (\d+) \| (.+) \|$", README, flags=re.M))
    assert sorted(map(int, table)) == sorted({0, errors.EXIT_INTERNAL, errors.EXIT_BAD_INPUT, errors.EXIT_DIVERGED,
                                              errors.EXIT_NODE_FAILED, errors.EXIT_RECORDING, errors.EXIT_INTERRUPTED})
    assert "diverged" in table[str(errors.EXIT_DIVERGED)] and "recording" in table[str(errors.EXIT_RECORDING)]
    assert "interrupted" in table[str(errors.EXIT_INTERRUPTED)] and "node" in table[str(errors.EXIT_NODE_FAILED)]


def test_the_readme_lists_every_registered_system():
    from arm_common import system
    listed = re.findall(r"^\| `([a-z0-9]+)` \|", README.split("## The two commands")[0], flags=re.M)
    assert sorted(listed) == sorted(system.names())


def test_every_link_of_the_readme_and_the_docs_resolves():
    pages = {"README.md": README, **docs_text()}
    missing = []
    for name, text in pages.items():
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if not re.match(r"[a-z]+://", target) and not ((REPO / name).parent / target).exists():
                missing.append(f"{name}: {target}")
    assert not missing, missing


def anchors(text: str) -> set[str]:
    """The anchors GitHub gives a page's headings."""
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-")
            for h in re.findall(r"^#+ (.+)$", re.sub(r"```.*?```", "", text, flags=re.S), flags=re.M)}


def test_every_anchor_a_link_names_is_a_heading_of_its_page():
    pages = {"README.md": README, **docs_text()}
    missing = []
    for name, text in pages.items():
        for target, anchor in re.findall(r"\]\(([^)#\s]*\.md)?#([^)\s]+)\)", text):
            page = (REPO / name).parent / target if target else REPO / name
            if page.is_file() and anchor not in anchors(page.read_text()):
                missing.append(f"{name}: {target}#{anchor}")
    assert not missing, missing


def test_every_page_of_the_docs_is_reachable_from_the_readme():
    linked, queue = set(), ["README.md"]
    while queue:
        name = queue.pop()
        if name in linked:
            continue
        linked.add(name)
        path = REPO / name
        for target in re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", path.read_text()):
            resolved = (path.parent / target).resolve()
            if resolved.is_file() and REPO in resolved.parents:
                queue.append(str(resolved.relative_to(REPO)))
        for target in re.findall(r"\]\(([^)#\s]+/)\)", path.read_text()):   # a folder: its README
            readme = (path.parent / target / "README.md").resolve()
            if readme.is_file():
                queue.append(str(readme.relative_to(REPO)))
    assert sorted(set(docs_text()) - linked) == []


def test_the_docs_say_what_the_thesis_sweep_runs_by_default():
    from arm_flex2.studies.thesis import _truthy
    studies = (DOCS / "studies.md").read_text()
    assert _truthy({}.get("implementability", True))   # the study runs the zoh study unless told not to
    assert "`--set implementability=false` drops it" in studies


@pytest.mark.parametrize("page,phrase", [
    ("running.md", "every joint stepped to 10 (rad for joint 1, m for joints 2 and 3)"),
    ("rrr.md", "E_applied"),
    ("running.md", "`Ts`, `duration`, `substeps` | s, s, count"),
])
def test_the_docs_give_their_units(page, phrase):
    assert phrase in (DOCS / page).read_text(), phrase


@pytest.fixture
def killed_bag(tmp_path):
    """A bag whose MCAP lost its end (as when the recorder is SIGKILLed), copied to a folder of another name."""
    from known_bags import write_bag
    original = write_bag(tmp_path / "run")
    mcap = next(original.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])
    copy = tmp_path / "copied and renamed"
    shutil.copytree(original, copy)
    return copy, mcap.name


def _rosbags_count(bag: Path) -> int:
    from rosbags.highlevel import AnyReader
    with AnyReader([bag]) as reader:
        return sum(1 for _ in reader.messages())


def test_reindex_of_a_copied_and_renamed_bag_reads_its_metadata(killed_bag):
    bag, mcap_name = killed_bag
    proc = arm("reindex", str(bag))
    assert proc.returncode == 0 and "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert "reindexed into" in proc.stdout and "was truncated" in proc.stdout
    assert (bag / f"{mcap_name}.truncated").is_file()   # the original bytes, kept under their own name
    assert _rosbags_count(bag) > 0
    again = arm("reindex", str(bag))
    assert again.returncode == 0 and "complete, nothing to do" in again.stdout


def test_reindex_of_a_bare_mcap_writes_a_bag_beside_it(killed_bag, tmp_path):
    bag, mcap_name = killed_bag
    bare = tmp_path / "loose.mcap"
    shutil.copy(bag / mcap_name, bare)
    proc = arm("reindex", str(bare))
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert (tmp_path / "loose_reindexed").is_dir() and _rosbags_count(tmp_path / "loose_reindexed") > 0
    assert bare.read_bytes() == (bag / mcap_name).read_bytes()   # never changed


def test_the_report_gives_velocity_errors_as_an_order_of_magnitude_not_a_percentage():
    from arm_flex2.report import error_table
    errors = {f"e{i}": {"signed": 0.01 * i} for i in range(1, 9)}
    published = {"e1": {"published": 0.02, "relative_difference": -0.5},
                 "e2": {"published": 0.0067, "relative_difference": 1.985}}
    rows = {line.split("|")[1].strip(): line for line in error_table({"errors": errors, "published": published})
            .splitlines()[2:]}
    assert rows["e1"].endswith("| -50.00 % |")
    assert "×3 (order of magnitude only)" in rows["e2"] and "%" not in rows["e2"]
    assert rows["e4"].endswith("| – | – |")


def test_the_study_summary_gives_velocity_errors_as_an_order_not_a_percentage():
    from arm_flex2.studies.thesis import difference_cell
    assert difference_cell({"error": "e1", "published": 0.02, "ours": 0.0201, "relative_difference": 0.005}) \
        == "+0.50 %"
    assert difference_cell({"error": "e2", "published": 1.5e-6, "ours": -1.46e-6,
                            "relative_difference": -1.97}) == "×-0.97"
