"""numba's cached compile and its guard for compiled-in modules (arm_sim.compiled), on a function written into a
folder of the test's own: the cache lives beside its source."""
import hashlib
import importlib.util
import warnings
from pathlib import Path

import pytest

from arm_sim.compiled import compiled

SOURCE = "def add(a, b):\n    return a + b\n"


def module_from(path: Path, text: str):
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def plain(tmp_path):
    """A module with `add` and the module it depends on, in tmp_path."""
    return module_from(tmp_path / "plain_add.py", SOURCE), module_from(tmp_path / "dependency.py", "SCALE = 1\n")


def stamp_of(dispatcher) -> Path:
    return Path(dispatcher._cache.cache_path) / f"{dispatcher.py_func.__module__}.add.sources"


def test_the_function_is_compiled_cached_and_releases_the_interpreter_lock(plain):
    module, _ = plain
    add = compiled(module.add)
    assert add(2, 3) == 5 and add.py_func is module.add
    assert add.targetoptions["nogil"] and type(add._cache).__name__ == "FunctionCache"
    assert Path(add._cache.cache_path).parent == Path(module.__file__).parent      # beside its source
    assert not stamp_of(add).exists()                                              # nothing compiled in


def test_a_second_process_loads_it_from_the_cache(plain):
    module, dependency = plain
    compiled(module.add, (dependency,))(1, 2)
    again = compiled(module.add, (dependency,))
    assert again(1, 2) == 3 and sum(again.stats.cache_hits.values()) == 1
    assert sum(again.stats.cache_misses.values()) == 0


def test_the_sources_of_the_compiled_in_modules_are_stamped_and_a_change_empties_the_cache(plain):
    module, dependency = plain
    first = compiled(module.add, (dependency,))
    first(1, 2)
    stamp = stamp_of(first)
    assert stamp.read_text() == hashlib.sha256(Path(dependency.__file__).read_bytes()).hexdigest()
    Path(dependency.__file__).write_text("SCALE = 2\n")
    changed = compiled(module.add, (dependency,))
    assert changed(1, 2) == 3 and sum(changed.stats.cache_hits.values()) == 0       # compiled afresh
    assert stamp.read_text() == hashlib.sha256(b"SCALE = 2\n").hexdigest()


def test_the_stamp_is_every_modules_source_in_order(plain, tmp_path):
    module, dependency = plain
    other = module_from(tmp_path / "other.py", "OFFSET = 3\n")
    add = compiled(module.add, (dependency, other))
    assert stamp_of(add).read_text() == hashlib.sha256(b"SCALE = 1\nOFFSET = 3\n").hexdigest()


def test_a_stamp_that_cannot_be_written_empties_the_cache_each_time_but_never_fails(plain):
    module, dependency = plain
    add = compiled(module.add, (dependency,))
    add(1, 2)
    stamp = stamp_of(add)
    stamp.unlink()
    stamp.mkdir()                                          # neither read nor written as a file
    again = compiled(module.add, (dependency,))
    assert again(1, 2) == 3 and sum(again.stats.cache_hits.values()) == 0 and stamp.is_dir()


def test_without_a_place_for_the_cache_it_compiles_uncached_and_says_how_to_give_one(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    namespace = {}
    exec(compile(SOURCE, "<no file>", "exec"), namespace)    # no source file: no cache locator
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        add = compiled(namespace["add"])
    assert add(4, 5) == 9 and add.targetoptions["nogil"] and type(add._cache).__name__ == "NullCache"
    (warning,) = [w for w in caught if w.category is RuntimeWarning]
    assert str(warning.message).endswith("; set NUMBA_CACHE_DIR to a writable folder")
    assert warning.filename == __file__                     # said where compiled() was called
