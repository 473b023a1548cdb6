"""docs/results.md is what the benchmarks' JSON gives, each figure with its date, machine, load and commit."""
import json
from pathlib import Path

from arm_devtools import results_page

REPO = Path(__file__).resolve().parents[3]
CONDITIONS = {"date": "2026-01-02 12:00 UTC", "commit": "abc1234", "machine": {"cores": 2, "cpu": "Some CPU"},
              "load_before": [9.5, 7.0, 3.1], "load_after": [8.0, 7.5, 3.3],
              "command": "python benchmarks/measure_results.py --only realtime"}
REALTIME = {"runs": [{"Ts_ms": 5.0, "duration_s": 2.0, "exit_code": 0, "stack": "",
                      "fractions": {"on_time": 0.01, "late": 0.9, "too_late": 0.09, "lost": 0.0},
                      "latency_s": {"median": 1.5e-3, "p99": 3e-3}, "period_s": {"mean": 5e-3, "std": 3e-4},
                      "realtime_factor": 1.0},
                     {"Ts_ms": 1.0, "duration_s": 2.0, "exit_code": 4, "stack": "stack: sim stopped answering"}]}
FAULTS = {"selection": "the CI rows", "rows": [
    {"system": "flex1", "node": "sim", "phase": "stepping", "signal": "SIGKILL", "result": "passed", "code": 4,
     "detected_s": 0.02, "verdict_s": None, "ended_s": 1.1, "said": "stack: node 'sim' ended"},
    {"system": "flex1", "node": "recorder", "phase": "start-up", "signal": "SIGSTOP", "result": "FAILED",
     "said": "ended 200 s after the fault"}]}


def folder_with(tmp_path, **groups) -> Path:
    folder = tmp_path / "results"
    folder.mkdir()
    for name, data in groups.items():
        name = name.replace("_", "-")
        (folder / f"{name}.json").write_text(json.dumps({"name": name, "conditions": CONDITIONS, "data": data}))
    return folder


def test_each_figure_carries_its_date_commit_machine_and_load(tmp_path):
    text = results_page.render(folder_with(tmp_path, realtime=REALTIME))
    assert "Measured 2026-01-02 12:00 UTC at commit `abc1234` on 2 cores (Some CPU)" in text
    assert "[9.5, 7.0, 3.1] before, [8.0, 7.5, 3.3] after (loaded: more runnable processes than cores)" in text
    assert "`python benchmarks/measure_results.py --only realtime`" in text
    assert "| [Real time at 5 ms and 1 ms, distributed](#real-time-at-5-ms-and-1-ms-distributed) | " \
           "2026-01-02 12:00 UTC | `abc1234` | 2 cores, Some CPU | 9.5 → 8 (loaded) |" in text
    assert "| 5 ms | 2 s | 1.0 / 90.0 / 9.0 / 0.0 % | 1.50 ms, 3.00 ms | 5.000 ms, 0.30 ms | 1.00 |" in text
    assert "| 1 ms | 2 s | the run ended 4 without a timing record (stack: sim stopped answering) |" in text


def test_the_fault_rows_say_which_passed_and_why_one_did_not(tmp_path):
    text = results_page.render(folder_with(tmp_path, fault_matrix=FAULTS))
    assert "2 rows, each run over the real processes and checked as its test checks it; 1 passed, 1 did not" in text
    assert "| flex1 | sim | stepping | SIGKILL | 4 | 0.02 | 1.1 | passed |" in text
    assert "| flex1 | recorder | start-up | SIGSTOP | – | – | – | FAILED: ended 200 s after the fault |" in text


def test_a_measurement_is_loaded_when_the_load_was_above_the_cores_before_or_after():
    quiet = {**CONDITIONS, "load_before": [1.0, 1, 1], "load_after": [1.5, 1, 1]}
    assert not results_page.was_loaded(quiet)
    assert results_page.was_loaded({**quiet, "load_after": [3.4, 1, 1]})
    assert results_page.was_loaded({**quiet, "load_before": [2.5, 1, 1]})
    assert not results_page.was_loaded({**quiet, "load_after": []}) and not results_page.was_loaded(
        {k: v for k, v in quiet.items() if k != "load_after"})
    assert "after (quiet)" in results_page.conditions_line(quiet)


def test_the_groups_come_in_the_page_order_and_an_unknown_one_is_shown_raw(tmp_path):
    text = results_page.render(folder_with(tmp_path, realtime=REALTIME, fault_matrix=FAULTS, zzz={"x": 1}))
    assert text.index("## Real time") < text.index("## The fault matrix") < text.index("## zzz")
    assert '"x": 1' in text


def test_the_mutation_scores_say_how_many_modules_reached_the_target(tmp_path):
    scores = {"a.b": {"killed": 9, "total": 10, "survived": 1, "suspicious": 0, "untested": 0, "date": "d1",
                      "commit": "c1"},
              "a.c": {"killed": 8, "total": 10, "survived": 2, "suspicious": 1, "untested": 3, "date": "d2",
                      "commit": "c2"},
              "a.d": {"killed": 0, "total": 0, "survived": 0, "suspicious": 0, "untested": 0, "date": "d3",
                      "commit": "c3"}}
    text = results_page.render(folder_with(tmp_path, mutation={"scores": scores, "modules_with_tests": 5}))
    assert "3 of the 5 modules measured, 1 of them at 90 % or more" in text
    assert "| `a.b` | 9 / 10 | 90.0 % | 1 | 0 | d1, `c1` |" in text
    assert "| `a.c` | 8 / 10 | 80.0 % | 2 | 3 | d2, `c2` |" in text
    assert "| `a.d` | 0 / 0 | – | 0 | 0 | d3, `c3` |" in text


SOAK = {"duration_s": 600.0, "layout": "composed", "settings": ["max_bag_size=200000000"], "exit_code": 0,
        "run_wall_s": 300.0, "bag_mb": 180.25, "bag_files": 2, "last_line": "",
        "samples": [{"wall_s": 30.0, "bag_mb": 10.0, "rss_mb": {"composed": 230.0, "arm run": 90.0}},
                    {"wall_s": 290.0, "bag_mb": 170.0, "rss_mb": {"composed": 232.5, "arm run": None}}],
        "growth_mb": {"composed": [231.0, 232.5], "arm run": [90.0, 90.0]},
        "analysis": {"exit_code": 0, "wall_s": 41.26, "peak_rss_mb": 233.4}}


def test_a_soak_gives_its_run_the_growth_of_each_process_and_the_analysis(tmp_path):
    folder = folder_with(tmp_path, soak_600s=SOAK)
    text = results_page.render(folder)
    assert "| [A soak of 600 s of simulated time](#a-soak-of-600-s-of-simulated-time) |" in text
    assert "composed, lockstep: 600 s of simulated time in 300 s of wall time (2 000 steps/s at Ts = 1 ms), exit 0; " \
           "the bag 180.2 MB in 2 file(s) (max_bag_size=200000000)." in text
    assert "| composed | 231.0 | 232.5 | +1.5 |" in text and "| arm run | 90.0 | 90.0 | +0.0 |" in text
    assert "`arm analyze` of the bag afterwards: exit 0, 41.3 s, peak resident memory 233 MB" in text
    assert "![memory and bag size over the run](results/soak-600s.png)" in text
    assert [p.name for p in results_page.plots(folder)] == ["soak-600s.png"]


def test_replays_memory_is_given_per_recording(tmp_path):
    plays = [{"bag": "/tmp/a/short", "bag_mb": 13.9, "messages": 397962, "simulated_s": 65.0, "wall_s": 9.3,
              "played_to_the_end": True, "peak_rss_mb": 77.6},
             {"bag": "/tmp/b/long", "bag_mb": 1050.6, "messages": 22039986, "simulated_s": 3600.0, "wall_s": 420.1,
              "played_to_the_end": False, "peak_rss_mb": 80.2}]
    text = results_page.render(folder_with(tmp_path, play_memory={"plays": plays}))
    assert "| `short` | 13.9 | 397 962 | 65 | to the end | 77.6 |" in text
    assert "| `long` | 1050.6 | 22 039 986 | 3600 | 420.1 s of it | 80.2 |" in text
    assert "## Replay's memory against the recording's length" in text


def test_an_empty_folder_says_how_to_measure(tmp_path):
    (tmp_path / "results").mkdir()
    assert "Nothing measured yet: run `python benchmarks/measure_results.py`" in results_page.render(tmp_path / "results")


def test_write_result_adds_the_load_after_and_writes_strict_json(tmp_path):
    conditions = results_page.start("a command", REPO)
    assert set(conditions) == {"date", "commit", "machine", "load_before", "command"}
    path = results_page.write_result(tmp_path, "suite", conditions, {"wall_s": float("nan")})
    record = json.loads(path.read_text())
    assert record["name"] == "suite" and len(record["conditions"]["load_after"]) == 3
    assert record["data"] == {"wall_s": None}


def test_the_plots_are_drawn_beside_the_json(tmp_path):
    folder = folder_with(tmp_path, fault_matrix=FAULTS)
    assert [p.name for p in results_page.plots(folder)] == ["fault-matrix.png"]
    assert (folder / "fault-matrix.png").stat().st_size > 1000


def test_check_exits_1_when_stale(tmp_path):
    folder = folder_with(tmp_path, realtime=REALTIME)
    page = tmp_path / "results.md"
    assert results_page.main(["--results", str(folder), "--out", str(page), "--no-plots"]) == 0
    assert results_page.main(["--results", str(folder), "--out", str(page), "--check"]) == 0
    page.write_text(page.read_text() + "edited by hand\n")
    assert results_page.main(["--results", str(folder), "--out", str(page), "--check"]) == 1


def test_the_committed_page_is_what_its_json_gives():
    page, folder = REPO / "docs" / "results.md", REPO / "docs" / "results"
    assert page.is_file() and any(folder.glob("*.json")), f"run `{results_page.MEASURE}`"
    assert page.read_text() == results_page.render(folder), f"docs/results.md is stale: run `{results_page.COMMAND}`"
