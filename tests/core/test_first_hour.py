"""Issue 18 (a new user's first hour), the items no other test holds, each as the user meets it:
`arm reindex` on a bag that was copied and renamed (it reads metadata.yaml, not the folder's name) and on a bare
`.mcap`; the README names its units and says what runs by default; the report gives velocity errors as an order
of magnitude; the figures file carries its date, machine and load.

The other items are tests elsewhere: Ctrl-C and SIGTERM of a sweep (integration/test_dask_sweep.py), of a run
(integration/test_interrupt.py), of the optimiser (test_optimiser_interruption.py); `arm analyze` into its own
folder, strict JSON and `--help` (test_cli_errors.py); the environment line, progress on a pipe and every README
block (integration/test_readme_commands.py); `arm watch` ending with its run (integration/test_watch_ends.py);
the study's progress (test_flex2_implementability.py)."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text()


def arm(*args):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True,
                          timeout=120)


@pytest.fixture
def killed_bag(tmp_path):
    """A bag whose MCAP lost its end (as when the recorder is SIGKILLed), copied to a folder of another name."""
    from test_analysis_load import write_bag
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


def test_the_readme_says_what_the_thesis_sweep_runs_by_default():
    from arm_analysis.flex2.study import _truthy
    # The study runs the zoh study unless told not to: the README must say so, not that it must be asked for.
    assert _truthy({}.get("implementability", True))
    assert "`--set implementability=true` adds" not in README
    assert "`--set implementability=false`" in README


@pytest.mark.parametrize("phrase", ["steps every joint to 10 (rad for joint 1, m for joints 2 and 3)",
                                    "| controller | overshoot | peak effort [N·m / N / N] |",
                                    "`--window T0 T1` is in simulated seconds",
                                    "E_applied"])
def test_the_readme_gives_the_units_the_issue_found_missing(phrase):
    assert phrase in README, phrase


def test_the_report_gives_velocity_errors_as_an_order_of_magnitude_not_a_percentage():
    from arm_analysis.flex2.report import error_table
    errors = {f"e{i}": {"signed": 0.01 * i} for i in range(1, 9)}
    published = {"e1": {"published": 0.02, "relative_difference": -0.5},
                 "e2": {"published": 0.0067, "relative_difference": 1.985}}
    rows = {line.split("|")[1].strip(): line for line in error_table({"errors": errors, "published": published})
            .splitlines()[2:]}
    assert rows["e1"].endswith("| -50.00 % |")
    assert "×3 (order of magnitude only)" in rows["e2"] and "%" not in rows["e2"]
    assert rows["e4"].endswith("| – | – |")


def test_the_figures_file_carries_its_date_machine_and_load():
    import importlib.util
    spec = importlib.util.spec_from_file_location("readme_figures", REPO / "benchmarks" / "readme_figures.py")
    figures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(figures)
    machine = {"cores": 2, "cpu": "Some CPU @ 2.0GHz", "load": [9.5, 7.0, 3.1]}
    realtime = {"fractions": {"on_time": 0.01, "late": 0.9, "too_late": 0.09, "lost": 0.0},
                "latency_s": {"median": 1.5e-3, "p99": 3e-3}, "period_s": {"mean": 5e-3, "std": 3e-4},
                "realtime_factor": 1.0}
    result = {"date": "2026-12-18 12:00 UTC", "commit": "abc1234", "machine_before": machine,
              "machine_after": {**machine, "load": [8.0, 7.5, 3.3]},
              "bench": {"controller": "pd_ff", "duration_s": 20.0, "repeat": 3, "distributed_steps_per_s": 400.0,
                        "distributed_runs": [390.0, 400.0, 410.0], "composed_steps_per_s": 1500.0,
                        "composed_runs": [1500.0] * 3, "floor_steps_per_s": 7000.0, "floor_runs": [7000.0] * 3,
                        "composed_over_distributed": 3.75, "floor_over_composed": 4.67, "identical_reports": True,
                        "analysis": {"wall_s": 0.7, "peak_rss_mb": 150.0}},
              "middleware": [{"variant": "full", "steps_per_s": 880.0}], "realtime": {"5 ms": realtime}}
    text = figures.markdown(result)
    assert "- date: 2026-12-18 12:00 UTC; commit abc1234" in text
    assert "2 cores, Some CPU @ 2.0GHz" in text and "[9.5, 7.0, 3.1] before" in text and "loaded" in text
    assert "| distributed | 400 | 390, 400, 410 | – | – |" in text
    result["bench"]["layouts"] = {"distributed": {"steps_per_s": 400.0, "runs": [400.0], "ceiling_steps_per_s": 800.0}}
    assert "| distributed | 400 | 400 | 800 | 0.50 |" in figures.markdown(result)
    assert "| 5 ms | 1.0 / 90.0 / 9.0 / 0.0 % |" in text and "Not measured in this run" in text
    # figures.json is written through the project's strict-JSON copy
    from arm_analysis.report_writer import null_non_finite
    assert null_non_finite({"a": [float("nan"), 1.0], "b": float("inf")}) == {"a": [None, 1.0], "b": None}


def test_the_study_summary_gives_velocity_errors_as_an_order_not_a_percentage():
    from arm_analysis.flex2.study import difference_cell
    assert difference_cell({"error": "e1", "published": 0.02, "ours": 0.0201, "relative_difference": 0.005}) \
        == "+0.50 %"
    assert difference_cell({"error": "e2", "published": 1.5e-6, "ours": -1.46e-6,
                            "relative_difference": -1.97}) == "×-0.97"
