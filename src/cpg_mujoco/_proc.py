"""Process helpers: is a PID alive, and make a worker process die with the process it serves."""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time
from pathlib import Path

PR_SET_PDEATHSIG = 1
WATCH_INTERVAL = 0.5  # s between a worker's checks that its parent still lives


def pid_alive(pid: int) -> bool:
    """True while `pid` runs (a zombie counts as dead)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def die_with(parent_pid: int) -> None:
    """Make this (worker) process end when `parent_pid` dies, even by kill -9: the kernel's
    parent-death signal where Linux offers it (prctl PR_SET_PDEATHSIG, which covers the direct
    parent) and a watchdog thread polling `parent_pid` every WATCH_INTERVAL s (which covers a
    worker started through a fork server or a nanny, and other systems)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (AttributeError, OSError):
        pass
    if not pid_alive(parent_pid):  # it died before the prctl
        os._exit(1)

    def watch():
        while pid_alive(parent_pid):
            time.sleep(WATCH_INTERVAL)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def worker_init(parent_pid: int) -> None:
    """The initializer of a worker process of a pool: die with `parent_pid` (die_with), and step
    batches on one thread, since the pool's processes already share the cores (loop.batch)."""
    die_with(parent_pid)
    from .loop.batch import set_threads  # noqa: PLC0415 (a worker steps batches anyway)

    set_threads(1)
