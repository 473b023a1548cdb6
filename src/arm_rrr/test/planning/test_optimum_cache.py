"""arm_rrr.planning.optimum_cache: optima stored and read back by the key of their inputs, every other entry
kept, a corrupt or missing file only a lost speed-up, parallel writers under a lock."""
import json
import multiprocessing

import pytest

from arm_rrr.planning import optimum_cache
from arm_rrr.planning.optimum_cache import CACHE_FILE, cache_key, load, store

INPUTS = {"case": "1h", "k": None, "params": {"lengths": [1.0, 1.0, 1.0]}, "dt": 0.001}


def test_the_file_is_named_for_the_rrr_optimum():
    assert CACHE_FILE == "rrr_optimum_cache.json"


def test_the_key_is_a_sha256_of_every_input_in_any_order():
    key = cache_key(INPUTS)
    assert len(key) == 64 and int(key, 16) >= 0
    assert cache_key(dict(reversed(list(INPUTS.items())))) == key
    for name, other in (("case", "1g"), ("k", 0.0), ("params", {"lengths": [1.0, 1.0, 1.1]}), ("dt", 0.002)):
        assert cache_key({**INPUTS, name: other}) != key
    assert cache_key({**INPUTS, "extra": 1}) != key


def test_the_key_changes_with_the_caches_version(monkeypatch):
    key = cache_key(INPUTS)
    monkeypatch.setattr(optimum_cache, "CACHE_VERSION", optimum_cache.CACHE_VERSION + 1)
    assert cache_key(INPUTS) != key
    assert cache_key({**INPUTS, "version": optimum_cache.CACHE_VERSION}) == cache_key(INPUTS)


def test_nothing_is_stored_or_found_without_a_directory(tmp_path):
    store(None, "k", {"x": [1.0]})
    assert load(None, "k") is None
    assert list(tmp_path.iterdir()) == []


def test_a_record_is_read_back_by_its_key(tmp_path):
    folder = tmp_path / "a" / "b"          # made on the first store
    assert load(folder, "k1") is None
    store(folder, "k1", {"x": [0.5, -1.0], "cost": 37.5})
    assert load(folder, "k1") == {"x": [0.5, -1.0], "cost": 37.5}
    assert load(folder, "k2") is None
    assert json.loads((folder / CACHE_FILE).read_text()) == {"k1": {"x": [0.5, -1.0], "cost": 37.5}}


def test_a_store_keeps_every_other_entry_and_replaces_its_own(tmp_path):
    store(tmp_path, "k1", {"cost": 1.0})
    store(tmp_path, "k2", {"cost": 2.0})
    store(tmp_path, "k1", {"cost": 3.0})
    assert json.loads((tmp_path / CACHE_FILE).read_text()) == {"k1": {"cost": 3.0}, "k2": {"cost": 2.0}}
    leftovers = [p.name for p in tmp_path.iterdir() if p.name not in (CACHE_FILE, f".{CACHE_FILE}.lock")]
    assert leftovers == []    # written to a temporary file, then renamed over the table


def test_a_corrupt_file_is_a_lost_speed_up(tmp_path):
    (tmp_path / CACHE_FILE).write_text("{not json")
    assert load(tmp_path, "k1") is None
    store(tmp_path, "k1", {"cost": 1.0})
    assert load(tmp_path, "k1") == {"cost": 1.0}


def _store_many(folder, worker):
    for i in range(10):
        store(folder, f"{worker}-{i}", {"worker": worker, "i": i})


def test_parallel_writers_lose_no_entry(tmp_path):
    ctx = multiprocessing.get_context("fork")
    workers = [ctx.Process(target=_store_many, args=(tmp_path, w)) for w in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(timeout=60)
        assert w.exitcode == 0
    table = json.loads((tmp_path / CACHE_FILE).read_text())
    assert sorted(table) == sorted(f"{w}-{i}" for w in range(4) for i in range(10))
