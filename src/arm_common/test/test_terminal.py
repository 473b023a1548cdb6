"""A hung-up terminal left for /dev/null (arm_common.terminal), other outputs kept."""
import os

from arm_common.terminal import leave_terminal


def test_a_closed_terminal_is_left_for_dev_null_and_a_file_is_kept(tmp_path):
    master, terminal = os.openpty()
    log = os.open(tmp_path / "log", os.O_WRONLY | os.O_CREAT)
    try:
        leave_terminal((terminal, log, 999))   # 999: not open
        assert os.readlink(f"/proc/self/fd/{terminal}") == os.devnull
        assert os.readlink(f"/proc/self/fd/{log}") == str(tmp_path / "log")
    finally:
        for fd in (master, terminal, log):
            os.close(fd)
