"""The flake audit: the suite's timing-sensitive tests (marker `timing`: deadlines, kills, signals,
waits on a browser) run REPEATS times under `pytest -n 2` while LOAD other processes keep every core
busy, and the failures are counted. A test that fails once in these runs is a flaky test.

    .venv/bin/python bench/flake_audit.py [--repeats 20] [--load 2] [-k EXPR]

Writes out/flake_audit.json (every run's outcome and time) and prints the failure count; exits 1
when any run failed.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.files import atomic_write  # noqa: E402


def _burn(stop) -> None:
    while not stop.is_set():
        sum(i * i for i in range(10000))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--load", type=int, default=2, help="busy processes beside the tests (default: 2, one per core here)")
    p.add_argument("-k", default="", help="pytest -k expression within the timing tests")
    p.add_argument("--out", default=str(ROOT / "out" / "flake_audit.json"))
    a = p.parse_args()
    stop = multiprocessing.Event()
    burners = [multiprocessing.Process(target=_burn, args=(stop,), daemon=True) for _ in range(a.load)]
    for b in burners:
        b.start()
    runs = []
    try:
        for i in range(a.repeats):
            t0 = time.monotonic()
            cmd = [sys.executable, "-m", "pytest", "-n", "2", "-q", "-m", "timing", "-p", "no:cacheprovider"]
            cmd += ["-k", a.k] if a.k else []
            res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            tail = res.stdout.strip().splitlines()[-1] if res.stdout.strip() else ""
            runs.append({"run": i + 1, "returncode": res.returncode, "seconds": round(time.monotonic() - t0, 1),
                         "summary": tail, "failures": [ln for ln in res.stdout.splitlines() if ln.startswith("FAILED")]})
            print(f"run {i + 1}/{a.repeats}: {tail} ({runs[-1]['seconds']} s)", flush=True)
    finally:
        stop.set()
        for b in burners:
            b.join()
    failed = [r for r in runs if r["returncode"] != 0]
    atomic_write(a.out, json.dumps({"repeats": a.repeats, "load": a.load, "failed_runs": len(failed), "runs": runs},
                                   indent=1) + "\n")
    print(f"flake audit: {len(failed)} of {len(runs)} runs failed under {a.load} busy processes; {a.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
