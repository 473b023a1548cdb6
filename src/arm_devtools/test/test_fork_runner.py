"""The fork runner (arm_devtools.fork_runner): each run a fork of one warm server, with the source as it is on disk
at that run, its verdict as mutmut reads it, and nothing left behind when the client goes."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from arm_devtools import fork_runner

RUNNER = Path(fork_runner.__file__)


def test_project_modules_are_the_arm_packages_and_their_submodules():
    assert fork_runner.project_modules(["numpy", "arm_common.cdr", "arm_x", "yaml", "farm", "x.arm_y"]) == \
        ["arm_common.cdr", "arm_x"]
    assert fork_runner.project_modules([]) == []


def test_the_verdict_is_0_only_for_a_run_that_passed():
    for code, verdict in ((0, 0), (1, 1), (2, 1), (5, 1)):
        pid = os.fork()
        if pid == 0:
            os._exit(code)
        assert fork_runner.exit_code(os.waitpid(pid, 0)[1]) == verdict
    pid = os.fork()
    if pid == 0:
        time.sleep(30)
        os._exit(0)
    os.kill(pid, signal.SIGKILL)
    assert fork_runner.exit_code(os.waitpid(pid, 0)[1]) == 1


def test_preload_imports_what_is_installed_and_names_what_is_not(monkeypatch):
    monkeypatch.delenv("MPLBACKEND", raising=False)
    assert fork_runner.preload(("json", "no_such_module_anywhere")) == ["no_such_module_anywhere"]
    assert "json" in sys.modules and os.environ["MPLBACKEND"] == "Agg"     # no display in a fork
    assert not fork_runner.project_modules(fork_runner.PRELOAD)


def test_every_library_it_preloads_is_installed_here():
    """A misspelt name would only lose its time silently."""
    pytest.importorskip("pinocchio")
    assert fork_runner.preload() == []


def test_a_server_that_imported_a_project_module_refuses_to_serve(tmp_path, monkeypatch):
    for name in ("arm_fake_a", "arm_fake_b"):
        (tmp_path / f"{name}.py").write_text("")
        monkeypatch.delitem(sys.modules, name, raising=False)
    monkeypatch.setattr(sys, "path", sys.path + [str(tmp_path)])   # serve() puts the working folder first
    monkeypatch.setattr(fork_runner, "preload", lambda: [__import__("arm_fake_a"), __import__("arm_fake_b")])
    with pytest.raises(SystemExit) as caught:
        fork_runner.serve(str(tmp_path / "never.sock"))
    said, head, tail = str(caught.value), "fork_runner: the server imported project modules (", "): refusing to serve"
    assert said.startswith(head) and said.endswith(tail)
    named = said[len(head):-len(tail)].split(", ")     # with those this process had imported before
    assert named == fork_runner.project_modules(sys.modules) and {"arm_fake_a", "arm_fake_b"} <= set(named)
    assert not (tmp_path / "never.sock").exists()


def test_a_server_that_goes_without_a_verdict_is_a_failed_run(tmp_path):
    import socket
    import threading
    path = str(tmp_path / "mute.sock")
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(1)
    threading.Thread(target=lambda: server.accept()[0].close(), daemon=True).start()
    assert fork_runner.run(path, ["-q"]) == 1
    server.close()
    assert fork_runner.run(str(tmp_path / "nobody.sock"), ["-q"]) == 1


def test_an_unknown_command_prints_the_usage_and_exits_2(capsys):
    assert fork_runner.main(["nonsense"]) == 2
    assert fork_runner.main(["run"]) == 2
    assert "serve SOCKET" in capsys.readouterr().err


@pytest.fixture
def server(tmp_path):
    """A server in a folder holding a module and its test, as a mutation run's scratch copy does."""
    (tmp_path / "subject.py").write_text("VALUE = 1\n")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_below.py").write_text(                     # imports from the working folder
        "import sys, subject\n"
        "def test_quiet():\n"
        "    print('NOISE'); print('NOISE', file=sys.stderr)\n")
    (tmp_path / "test_failing.py").write_text("def test_no():\n    assert False\n")
    (tmp_path / "test_subject.py").write_text(
        "import os, time, subject\n"
        "def test_value():\n"
        "    if os.path.exists('sleep'):\n"
        "        open('pid', 'w').write(str(os.getpid())); time.sleep(60)\n"
        "    assert subject.VALUE == 1\n")
    sock = tmp_path / "runner.sock"
    proc = subprocess.Popen([sys.executable, str(RUNNER), "serve", str(sock)], cwd=tmp_path,
                            env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    while not sock.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert sock.exists(), proc.poll()
    yield tmp_path, sock, proc
    proc.terminate()
    try:
        out, err = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:     # deaf to SIGTERM: its group goes, and the test fails
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    assert proc.returncode == 0   # SIGTERM ends the server cleanly
    assert out + err == b""   # a run's output, pytest's own lines too, goes nowhere


def client(sock, *args, **kwargs):
    return subprocess.Popen([sys.executable, "-S", str(RUNNER), "run", str(sock), "-q", "-p", "no:cacheprovider",
                             *args], **kwargs)


def test_each_run_imports_the_source_as_it_is_then(server):
    folder, sock, _ = server
    assert client(sock, "test_subject.py").wait(timeout=60) == 0
    (folder / "subject.py").write_text("VALUE = 2\n")             # a mutant
    assert client(sock, "test_subject.py").wait(timeout=60) == 1
    (folder / "subject.py").write_text("VALUE = (\n")             # a mutant that does not even import
    assert client(sock, "test_subject.py").wait(timeout=60) == 1
    (folder / "subject.py").write_text("VALUE = 1\n")
    assert client(sock, "test_subject.py").wait(timeout=60) == 0
    assert fork_runner.run(str(sock), ["-q", "no_such_test_file.py"]) == 1
    assert client(sock, "tests/test_below.py").wait(timeout=60) == 0      # the working folder is on the path
    assert fork_runner.main(["run", str(sock), "test_subject.py"]) == 0    # the arguments are pytest's, all


def test_a_run_without_arguments_runs_every_test_of_the_folder(server):
    _, sock, _ = server
    assert fork_runner.main(["run", str(sock)]) == 1                       # test_failing.py among them


def test_when_the_client_is_killed_its_test_run_is_killed_and_the_server_serves_on(server):
    folder, sock, proc = server
    pid_file = folder / "pid"
    (folder / "sleep").touch()
    waiting = client(sock, "test_subject.py")
    deadline = time.monotonic() + 60
    while not pid_file.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    test_pid = int(pid_file.read_text())
    waiting.kill()                                  # what mutmut's timeout does
    waiting.wait()
    deadline = time.monotonic() + 10
    while Path(f"/proc/{test_pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not Path(f"/proc/{test_pid}").exists()
    (folder / "sleep").unlink()
    assert proc.poll() is None and client(sock, "test_subject.py").wait(timeout=60) == 0
