"""The results folder's lock (filelock, so on every platform) holds between two processes."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from precrash.errors import PrecrashError
from precrash.study.store import FolderLock

#: Holds the folder's lock until its standard input closes.
_HOLDER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    from precrash.study.store import FolderLock

    lock = FolderLock(Path(sys.argv[1]))
    lock.acquire()
    print("held", flush=True)
    sys.stdin.read()
    lock.release()
    print("released", flush=True)
    """
)


def test_a_second_process_is_refused_while_the_first_holds_the_lock(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(tmp_path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(PrecrashError, match=rf"being written by another precrash run \(pid {holder.pid} since "):
            FolderLock(tmp_path).acquire()
        holder.stdin.close()
        assert holder.stdout.readline().strip() == "released"
        assert holder.wait(timeout=30) == 0
    finally:
        if holder.poll() is None:
            holder.kill()
    mine = FolderLock(tmp_path)
    mine.acquire()  # free again
    mine.release()


def test_the_lock_ends_with_a_killed_holder(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(tmp_path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    holder.kill()
    holder.wait(timeout=30)
    mine = FolderLock(tmp_path)
    mine.acquire()
    mine.release()
