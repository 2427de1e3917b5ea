"""A matrix worker that speaks the runner's protocol (harness/matrix/worker.py) and does what its
cell's scene name says, instantly and the same way on any machine -- for testing the runner's
logic (deadlines, crashes, replacements) without a renderer, as deqp-runner tests its runner with
fake executables. Run as `python -m tests.fake_worker OUT ROOT PARENT`.

Scenes: fake-pass, fake-hang-render (spins in its render stage for ever), fake-idle-render (sleeps
in it for ever, using no CPU), fake-busy-oracle (spins for BUSY CPU seconds outside the render
stage, then passes), fake-crash (SIGSEGV during render).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time

from harness.matrix.cells import Cell
from harness.matrix.record import CellRecord, Status, dumps
from harness.matrix.worker import PREFIX

BUSY = float(os.environ.get("FAKE_WORKER_BUSY", "3"))


def _spin_cpu(seconds: float | None) -> None:
    t0 = time.process_time()
    while seconds is None or time.process_time() - t0 < seconds:
        pass


def main() -> None:
    proto = sys.stdout

    def say(msg: dict) -> None:
        proto.write(PREFIX + json.dumps(msg) + "\n")
        proto.flush()
    say({"ready": True})
    for line in sys.stdin:
        cell = Cell.from_json(json.loads(line))
        say({"stage": "inputs"})
        say({"stage": "render"})
        if cell.scene == "fake-hang-render":
            _spin_cpu(None)
        elif cell.scene == "fake-idle-render":
            threading.Event().wait()
        elif cell.scene == "fake-crash":
            os.kill(os.getpid(), signal.SIGSEGV)
        say({"stage": "oracle"})
        if cell.scene == "fake-busy-oracle":
            _spin_cpu(BUSY)
        proto.write(PREFIX + dumps(CellRecord.of(cell, Status.PASS, explanation="fake")) + "\n")
        proto.flush()


if __name__ == "__main__":
    main()
