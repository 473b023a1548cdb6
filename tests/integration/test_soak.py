"""A short soak (benchmarks/soak.py): a distributed run of flex2-point recorded into split files, every process's
resident memory sampled every 2 s. Bound: no process grows by more than GROWTH_BOUND_MB from its sample at a
third of the run to its last one (its start-up is over by then; a leak of the recorder's old rate, 19 kB a wall
second, stays within it here: the bound is for what grows with a step, e.g. a list of every message, which at
1 kHz grows by megabytes a second). `arm run` itself is sampled while the sim steps: after that it analyses the
recording, which is the analysis's memory, measured apart. The bag is then played whole (benchmarks/play_memory.py).
"""
import importlib.util

from stack_helpers import REPO

GROWTH_BOUND_MB = 8.0
DURATION_S = 12.0      # simulated: about a minute of wall time here, distributed


def benchmark(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_process_grows_over_a_run_and_the_split_bag_analyses(tmp_path):
    soak = benchmark("soak")
    result = soak.soak(DURATION_S, 2.0, "distributed", ["max_bag_size=1000000"], tmp_path)
    assert result["exit_code"] == 0, result["last_line"]
    assert result["bag_files"] >= 2, result
    grown = result["growth_mb"]
    assert {"sim", "recorder", "lqr_pid", "reference", "feedforward", "current_driver"} <= set(grown), grown
    for name, (settled, last) in grown.items():
        assert last - settled <= GROWTH_BOUND_MB, (name, settled, last, soak.table(result))
    assert result["analysis"]["exit_code"] == 0, result["analysis"]
    played = benchmark("play_memory").play_accounted(tmp_path / "soak", 120.0)   # the split bag, every file
    assert played["played_to_the_end"], played
    assert played["last_line"].startswith(f"played {played['messages']} messages: "), played
