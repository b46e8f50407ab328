"""Killing `cpg-walk identify` (kill -9) leaves no worker process behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from conftest import ROOT
from cpg_mujoco._proc import pid_alive

SEARCH = f"""
[search]
scenario = "{(ROOT / 'scenarios' / 'taga1991_start_no_stability.toml').as_posix()}"
seed = 3
generations = 100000
population = 4
workers = 2
engine = "ENGINE"

[objective]
duration = 0.1

[parameters]
"neurons.u0" = [2.0, 8.0]
"""


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _kill_search_and_check_workers(tmp_path, engine, workers, startup):
    search = tmp_path / "search.toml"
    search.write_text(SEARCH.replace("ENGINE", engine))
    proc = subprocess.Popen([sys.executable, "-m", "cpg_mujoco.cli", "identify", str(search),
                             "--out", str(tmp_path / "out")], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + startup
        while len(_descendants(proc.pid)) < workers and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.2)
        time.sleep(1.0)  # the search is running generations now
        kids = _descendants(proc.pid)
        assert len(kids) >= workers, f"workers never started: {kids}"
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 5.0
    while any(pid_alive(p) for p in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in kids if pid_alive(p)], "workers outlived the killed search"


def test_local_workers_die_with_a_killed_search(tmp_path):
    _kill_search_and_check_workers(tmp_path, "local", 2, startup=30)


def test_dask_workers_die_with_a_killed_search(tmp_path):
    _kill_search_and_check_workers(tmp_path, "dask", 2, startup=60)
