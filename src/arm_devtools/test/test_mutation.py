"""`arm test --mutation` (arm_devtools.mutation): the modules it mutates are every ROS-free module with the tests that
mirror it, chosen by name or package; a bad name is one line, exit 2; the score from mutmut's counts; and a real
mutmut run over a toy repository, in a scratch copy that leaves the checkout as it was."""
import sqlite3
from pathlib import Path

import json

import pytest

from arm_devtools import mutation

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def table():
    return mutation.modules(REPO)


def test_every_module_and_its_tests_exist(table):
    assert "arm_common.lockstep" in table and "arm_flex2.model" in table
    for name, (source, tests) in table.items():
        assert (REPO / source).is_file(), name
        assert tests and all((REPO / t).is_file() and Path(t).name.startswith("test_") for t in tests), name
    assert table["arm_devtools.mutation"] == ("src/arm_devtools/arm_devtools/mutation.py",
                                              ["src/arm_devtools/test/test_mutation.py"])


def test_no_module_that_needs_ros_is_mutated_nor_a_packages_init(table):
    assert "arm_sim.sim_node" not in table and "arm_common.node_runtime" not in table
    assert "arm_bringup.sweep" not in table and not any(source.endswith("__init__.py") for source, _ in table.values())


def test_a_package_selects_all_its_modules_and_a_module_itself(table):
    flex2 = mutation.selected(table, ["arm_flex2"])
    assert "arm_flex2.model" in flex2 and all(n.startswith("arm_flex2.") for n in flex2)
    assert mutation.selected(table, ["arm_common.cdr", "arm_common.cdr"]) == ["arm_common.cdr"]
    with pytest.raises(ValueError, match="arm_flex"):
        mutation.selected(table, ["arm_flex"])   # a prefix of a name is not a package
    assert mutation.selected(table, []) == list(table)


def test_the_score_counts_timeouts_and_suspicious_kills_and_leaves_out_what_did_not_run():
    status = {"ok_killed": 6, "bad_timeout": 1, "ok_suspicious": 2, "bad_survived": 1, "untested": 5}
    assert mutation.score("m", "src/m.py", status) == {
        "module": "m", "source": "src/m.py", "killed": 9, "total": 10, "survived": 1, "suspicious": 2,
        "untested": 5, "score": 0.9}
    empty = mutation.score("m", "src/m.py", {})
    assert (empty["killed"], empty["total"], empty["survived"]) == (0, 0, 0) and empty["score"] != empty["score"]


def test_a_modules_line_says_each_count():
    r = {"module": "arm_x.y", "killed": 9, "total": 10, "score": 0.9, "survived": 1, "suspicious": 2, "untested": 0}
    assert mutation.report_line(r) == (f"{'arm_x.y':44s}    9 /   10 killed (90.0 %), 1 survived, 2 suspicious, "
                                       "0 not run (time limit)")


def test_the_counts_are_mutmuts_statuses(tmp_path):
    cache = tmp_path / ".mutmut-cache"
    with sqlite3.connect(cache) as db:
        db.execute("CREATE TABLE Mutant (id INTEGER, status TEXT)")
        db.executemany("INSERT INTO Mutant VALUES (?, ?)", [(1, "ok_killed"), (2, "ok_killed"), (3, "bad_survived")])
    assert mutation.counts(cache) == {"ok_killed": 2, "bad_survived": 1}


def test_an_unknown_module_is_refused_in_one_line(capsys, monkeypatch):
    monkeypatch.setattr(mutation, "ROOT", REPO)
    assert mutation.main(["no_such_module"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'no_such_module'" in err
    assert err.startswith("arm test --mutation: no ROS-free module with tests is 'no_such_module' or in it; e.g. ")


def test_outside_the_repository_it_says_where_to_run_it(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(mutation, "ROOT", tmp_path)
    assert mutation.main([]) == 2
    assert capsys.readouterr().err == (f"arm test --mutation: {tmp_path} is not the repository's root (no src/ and "
                                       "pytest.ini): run it there\n")
    (tmp_path / "src").mkdir()
    assert mutation.main([]) == 2                       # src/ alone is not enough


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """A repository of one package whose one module has two mutants: one its test kills, one it cannot."""
    root = tmp_path / "repo"
    files = {"src/toy/package.xml": "", "src/toy/setup.py": "", "src/toy/toy/__init__.py": "",
             "src/toy/toy/calc.py": "def add(a, b):\n    return a + b\n\n\ndef limit():\n    return 10\n",
             "src/toy/test/test_calc.py": "from toy.calc import add\n\n\ndef test_add():\n    assert add(2, 3) == 5\n",
             "src/toy/toy/untested.py": "X = 1\n",
             "tests/.keep": "", "docs/reference.md": "| x |\n", "pytest.ini": "[pytest]\naddopts = -p no:cacheprovider\n", "conftest.py": ""}
    for relative, text in files.items():
        (root / relative).parent.mkdir(parents=True, exist_ok=True)
        (root / relative).write_text(text)
    monkeypatch.setattr(mutation, "ROOT", root)
    return root


def test_the_toy_repositorys_module_is_listed_with_its_test(toy, capsys):
    assert mutation.modules(toy) == {"toy.calc": ("src/toy/toy/calc.py", ["src/toy/test/test_calc.py"])}
    assert mutation.main(["--list"]) == 0
    assert capsys.readouterr().out == f"{'toy.calc':44s} src/toy/test/test_calc.py\n"


def test_a_scratch_copy_holds_the_sources_tests_and_configuration_and_no_build_output(toy, tmp_path):
    left = ["src/toy/toy/__pycache__/calc.pyc", "src/toy/toy.egg-info/PKG-INFO", "src/toy/.hypothesis/x",
            "src/toy/build/x", "src/toy/install/x", "src/toy/log/x", "tests/__pycache__/x.pyc"]
    for relative in left:
        (toy / relative).parent.mkdir(parents=True, exist_ok=True)
        (toy / relative).write_text("")
    packages = mutation.scratch_copy(tmp_path / "work")
    assert [relative for relative in left if (tmp_path / "work" / relative).exists()] == []
    assert packages == [str(tmp_path / "work" / "src" / "toy")]
    assert (tmp_path / "work" / "src" / "toy" / "toy" / "calc.py").is_file()
    assert (tmp_path / "work" / "tests" / ".keep").is_file()
    assert (tmp_path / "work" / "docs" / "reference.md").read_text() == "| x |\n"
    assert (tmp_path / "work" / "pytest.ini").read_text() == (toy / "pytest.ini").read_text()
    assert (tmp_path / "work" / "conftest.py").is_file()


def test_a_real_mutation_run_scores_the_module_and_keeps_its_survivors(toy, tmp_path, capfd):
    before = (toy / "src/toy/toy/calc.py").read_text()
    keep = tmp_path / "survivors"
    assert mutation.main(["toy", "--survivors", str(keep)]) == 1        # 1 of 2 killed: below 90 %
    out, err = capfd.readouterr()                                       # mutmut's own output goes nowhere
    assert out == f"{'toy.calc':44s}    1 /    2 killed (50.0 %), 1 survived, 0 suspicious, 0 not run (time limit)\n"
    assert err == "below the target of 90 %: toy.calc\n"
    diff = (keep / "toy.calc.survivors.diff").read_text()
    assert "-    return 10" in diff and "+    return 11" in diff
    assert (toy / "src/toy/toy/calc.py").read_text() == before          # the checkout is never mutated
    assert mutation.main(["toy.calc", "--target", "0.5"]) == 0


def test_record_keeps_each_modules_score_at_its_own_date_and_commit(toy, monkeypatch):
    from arm_devtools import results_page
    machine = {"cores": 2, "cpu": "cpu"}
    stamps = iter([{"date": "d1", "commit": "c1", "machine": machine, "load_before": [0], "command": "x"},
                   {"date": "d2", "commit": "c2", "machine": machine, "load_before": [0], "command": "x"}])
    monkeypatch.setattr(results_page, "start", lambda command, root: next(stamps))
    assert mutation.main(["toy", "--record", "--target", "0.5"]) == 0
    first = json.loads((toy / mutation.RECORD).read_text())
    assert first["name"] == "mutation" and first["data"]["modules_with_tests"] == 1
    assert first["data"]["scores"] == {"toy.calc": {"killed": 1, "total": 2, "survived": 1, "suspicious": 0,
                                                    "untested": 0, "date": "d1", "commit": "c1"}}
    earlier = {"killed": 9, "total": 10, "survived": 1, "suspicious": 0, "untested": 0, "date": "d0", "commit": "c0"}
    first["data"]["scores"]["a.other"] = earlier
    (toy / mutation.RECORD).write_text(json.dumps(first))
    assert mutation.main(["toy", "--record", "--target", "0.5"]) == 0
    scores = json.loads((toy / mutation.RECORD).read_text())["data"]["scores"]
    assert list(scores) == ["a.other", "toy.calc"] and scores["a.other"] == earlier
    assert (scores["toy.calc"]["date"], scores["toy.calc"]["commit"]) == ("d2", "c2")
    page = (toy / mutation.PAGE).read_text()             # the results page shows what was recorded, at once
    assert page == results_page.render(toy / mutation.RECORD.parent) and "| `toy.calc` | 1 / 2 | 50.0 % |" in page


def test_the_help_says_each_option(capsys):
    with pytest.raises(SystemExit):
        mutation.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert text.startswith("usage: arm test --mutation [-h] [--target TARGET] [--survivors SURVIVORS]")
    for said in ("modules modules or packages (default: every ROS-free module with tests)",
                 "--target TARGET fraction of mutants to kill (default 0.9)",
                 "--survivors SURVIVORS write each module's surviving mutants (diffs) here",
                 "--time-limit TIME_LIMIT seconds per module; the mutants not reached are not run",
                 "--record keep each module's score in docs/results/mutation.json (for the results page), beside "
                 "those measured before",
                 "--list list the modules and their tests, run nothing", mutation.__doc__.splitlines()[0]):
        assert said in text, said


def test_a_module_whose_tests_fail_unmutated_is_not_measured_nor_recorded(toy, capsys):
    (toy / "src/toy/test/test_calc.py").write_text("from toy.calc import add\n\n\ndef test_add():\n"
                                                   "    assert add(2, 3) == 6\n")
    assert mutation.main(["toy", "--record"]) == 1
    out = capsys.readouterr()
    assert "toy.calc" in out.out and "not measured: its tests fail without a mutant" in out.out
    assert "below the target of 90 %: toy.calc" in out.err
    assert not (toy / mutation.RECORD).exists()


def test_a_cache_without_mutants_counts_none(tmp_path):
    cache = tmp_path / ".mutmut-cache"
    sqlite3.connect(cache).close()
    assert mutation.counts(cache) == {}
