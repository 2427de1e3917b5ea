"""A matrix worker process: cells in on stdin, records out on stdout, one JSON line each.

The parent (runner.py) kills and replaces a worker whose cell runs past its deadline or that dies,
so a driver hang or crash costs one cell, never the run.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from pathlib import Path

PREFIX = "@@lutao-cell@@ "
PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int) -> None:
    """Ask Linux to SIGKILL this worker when the run that started it dies, even mid-draw."""
    import ctypes
    import signal
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):   # not Linux: the parent's kill_all and the stdin EOF remain
        pass
    if os.getppid() != parent:          # the parent died before the request took effect
        os._exit(1)


def main() -> None:
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    from .cells import Cell
    from .execute import run_cell
    from .profiles import profiles_for
    from .record import CellRecord, Status, dumps
    out, root = Path(sys.argv[1]), Path(sys.argv[2])
    die_with_parent(int(sys.argv[3]))
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)   # anything a library prints goes to stderr, not into the protocol
    proto.write(PREFIX + json.dumps({"ready": True}) + "\n")

    def stage(name: str) -> None:
        # The parent applies the hang deadline to the render stage only (runner.py).
        proto.write(PREFIX + json.dumps({"stage": name}) + "\n")
        print(f"lutao-worker {os.getpid()}: {cell.id}: {name}", file=sys.stderr, flush=True)

    for line in sys.stdin:
        if not line.strip():
            continue
        cell = Cell.from_json(json.loads(line))
        t0 = time.perf_counter()
        try:
            rec = run_cell(cell, out, root, stage)
        except Exception as e:   # a harness bug in one cell must not stop the others; it is not a crash
            rec = CellRecord.of(cell, Status.ERROR, profile=profiles_for(cell, root),
                                explanation=f"harness error (a bug in lutao, not the renderer): {type(e).__name__}: "
                                f"{e}", log=traceback.format_exc())
        rec.duration_s = round(time.perf_counter() - t0, 3)
        proto.write(PREFIX + dumps(rec) + "\n")


if __name__ == "__main__":
    main()
