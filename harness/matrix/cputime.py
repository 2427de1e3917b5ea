"""CPU seconds a process and everything it started have used, read from /proc (Linux).

The matrix's hang deadline counts these, not wall-clock time: a slow or busy machine stretches a
healthy draw's wall time, never its CPU time, while a GPU driver stuck in a shader loop burns CPU
at full speed. Chromium's processes are the worker's descendants, so browser draws count too.
"""

from __future__ import annotations

import os
from pathlib import Path

TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # The command name (field 2) may hold spaces and parentheses: split after its last ')'.
    return text[text.rindex(")") + 2:].split()


def tree_cpu_seconds(pid: int) -> float | None:
    """utime + stime of `pid` and its live descendants, plus what its reaped children used;
    None where /proc cannot tell (not Linux, or the process is gone)."""
    me = _stat(pid)
    if me is None:
        return None
    children: dict[int, list[int]] = {}
    stats: dict[int, list[str]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        st = _stat(int(entry.name))
        if st is None:
            continue
        stats[int(entry.name)] = st
        children.setdefault(int(st[1]), []).append(int(entry.name))   # field 4: ppid
    # Fields 14-17 (utime, stime, cutime, cstime) are 11-14 here, after pid and comm are cut.
    total = sum(int(x) for x in me[11:15])
    todo = list(children.get(pid, []))
    while todo:
        p = todo.pop()
        st = stats.get(p)
        if st is not None:
            total += sum(int(x) for x in st[11:15])
        todo.extend(children.get(p, []))
    return total / TICK
