"""A new user's shell, for the tests that run the documentation's commands as written: the command blocks of a
markdown page, and a fresh `bash` that loads the project's environment line first."""
import os
import re
import subprocess
from pathlib import Path

from stack_helpers import REPO

ENV_LINE = 'eval "$(./arm env)"'


def fenced_blocks(text: str, language: str) -> list[tuple[int, str]]:
    """(line of the fence, body) of every ```<language> block of a markdown text."""
    blocks, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].strip() == f"```{language}":
            start, body, i = i + 1, [], i + 1
            while lines[i].strip() != "```":
                body.append(lines[i])
                i += 1
            blocks.append((start, "\n".join(body)))
        i += 1
    return blocks


def bash_blocks(text: str) -> list[tuple[int, list[str]]]:
    """(line of the fence, its commands) of every ```bash block: comments dropped, continuations joined."""
    blocks = []
    for start, body in fenced_blocks(text, "bash"):
        joined = body.replace("\\\n", " ")
        commands = [re.sub(r"\s+#\s.*$", "", c).strip() for c in joined.splitlines() if not c.startswith("#")]
        blocks.append((start, [re.sub(r"\s+", " ", c) for c in commands if c]))
    return blocks


def files_of(text: str) -> dict[str, str]:
    """The files a tutorial page gives in full: each fenced block right under a line **`path`** -> its text."""
    found = {}
    for match in re.finditer(r"^\*\*`([^`]+)`\*\*\n\n```[a-z]*\n(.*?)\n```$", text, flags=re.M | re.S):
        found[match.group(1)] = match.group(2) + "\n"
    return found


def fresh_environment() -> dict:
    """A new user's login shell: none of this project's variables (the environment line must bring them all);
    no ROS_DOMAIN_ID, so `arm run` picks a free one. ARM_VENV, where a checkout shares a venv, is kept."""
    keep = ("HOME", "USER", "LOGNAME", "LANG", "LC_ALL", "TMPDIR", "TERM", "ARM_VENV")
    return {**{k: os.environ[k] for k in keep if k in os.environ}, "PATH": "/usr/local/bin:/usr/bin:/bin"}


def run_block(commands: list[str], tmp: Path, timeout: float = 900, check: bool = True) -> subprocess.CompletedProcess:
    """The commands in one fresh bash from the repository's root, after the environment line, with the bags, the
    caches and the logs in `tmp`; stops at the first that fails (and, with `check`, fails the test)."""
    env = fresh_environment()
    env.update(ARM_BAGS_DIR=str(tmp / "bags"), ARM_CACHE_DIR=str(tmp / "cache"), ARM_LOG_DIR=str(tmp / "logs"))
    script = "set -e\n" + ENV_LINE + "\n" + "\n".join(commands) + "\n"
    proc = subprocess.run(["bash", "-c", script], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)
    said = proc.stdout + proc.stderr
    if check:
        assert proc.returncode == 0, f"{script}\nended {proc.returncode}:\n{said[-4000:]}"
        assert "Traceback" not in said, said[-4000:]
    return proc


def shortened_run(command: str, short: str = "0.2") -> str:
    """An `./arm run` as the tests run it: 0.2 s of simulated time (a duration of at most 2 s is kept)."""
    setting = re.search(r"--set duration=([0-9.]+)", command)
    if setting is None:
        return command + f" --set duration={short}"
    if float(setting.group(1)) > 2:
        return command.replace(setting.group(0), f"--set duration={short}")
    return command
