"""A JSON file of the optima the rrr optimiser found, keyed by a SHA-256 of every input of the search.

An optimisation takes a minute or more, and a sweep or a rerun asks for the same case again: the optimum is
read back instead. The file (CACHE_FILE in a directory) maps each key to a record {x, cost, nfev, wall_s, case}.
A missing or corrupt file is only a lost speed-up.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import tempfile
from pathlib import Path

CACHE_FILE = "rrr_optimum_cache.json"
CACHE_VERSION = 1  # bump when the rollout or the objective changes


def cache_key(inputs: dict) -> str:
    """The key of a search's inputs (JSON-ready values), the cache's version among them."""
    payload = {"version": CACHE_VERSION, **inputs}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _read(path: Path) -> dict:
    try:
        return json.loads(path.read_text()) if path.exists() else {}
    except (OSError, ValueError):
        return {}


def load(cache_dir, key: str):
    """The record stored under `key` in cache_dir (None: no directory, no file, no such key, a corrupt file)."""
    if cache_dir is None:
        return None
    return _read(Path(cache_dir) / CACHE_FILE).get(key)


def store(cache_dir, key: str, record: dict) -> None:
    """Store `record` under `key` in cache_dir (nothing when cache_dir is None), keeping every other entry."""
    if cache_dir is None:
        return
    directory = Path(cache_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / CACHE_FILE
    # Runs of a sweep store in parallel: the read-modify-write holds a lock so no entry is lost.
    with open(directory / f".{CACHE_FILE}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        table = _read(path)
        table[key] = record
        # Write then rename so a killed run never leaves half a file.
        handle, tmp = tempfile.mkstemp(dir=directory, prefix=".rrr_cache_", suffix=".json")
        with os.fdopen(handle, "w") as stream:
            json.dump(table, stream, indent=1, sort_keys=True)
        os.replace(tmp, path)
