"""Runs cells in isolated worker processes with per-cell timeouts; results appended and fsync'd.

Shaped after deqp-runner: each cell's record is final once written, `--resume` skips finished cells,
and a crash or hang is a status of that cell, not of the run.
"""

from __future__ import annotations

import json
import math
import os
import selectors
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from .. import REPO_ROOT
from .cells import Cell
from .worker import PREFIX

RESULTS = "results.jsonl"
STATUSES = ("pass", "fail", "compile_error", "crash", "timeout", "unsupported")


@dataclass
class Worker:
    proc: subprocess.Popen
    buf: bytes = b""
    cell: Cell | None = None
    deadline: float = 0.0
    ready: bool = False
    stderr_path: Path | None = None


def _finite(o: object) -> object:
    """Records are strict JSON: a non-finite number becomes null."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_finite(v) for v in o]
    return o


def read_results(path: Path) -> list[dict]:
    """Every complete record; a line cut short by a kill is ignored (and rerun on --resume)."""
    out = []
    if not path.is_file():
        return out
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


@dataclass
class Summary:
    counts: dict[str, int] = field(default_factory=dict)
    ran: int = 0
    skipped: int = 0
    results: Path = Path()
    junit: Path = Path()


class Runner:
    def __init__(self, out: Path, jobs: int, timeout: float, progress: bool = True):
        self.out, self.jobs, self.timeout, self.progress = out, jobs, timeout, progress
        self.sel = selectors.DefaultSelector()
        self.workers: list[Worker] = []
        self.results = out / RESULTS
        (out / "logs").mkdir(parents=True, exist_ok=True)
        self.fh = self.results.open("a")
        self.start_failures = 0

    def _spawn(self) -> Worker:
        err = self.out / "logs" / f"worker-{os.getpid()}-{time.monotonic_ns()}.log"
        env = os.environ | {"PYTHONPATH": str(REPO_ROOT), "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp"),
                            "PATH": f"{REPO_ROOT / '.tools' / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
        proc = subprocess.Popen([sys.executable, "-m", "harness.matrix.worker", str(self.out)],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err.open("w"),
                                env=env, cwd=REPO_ROOT, start_new_session=True)
        w = Worker(proc, stderr_path=err)
        self.sel.register(proc.stdout, selectors.EVENT_READ, w)
        self.workers.append(w)
        return w

    def _kill(self, w: Worker) -> None:
        try:
            self.sel.unregister(w.proc.stdout)
        except (KeyError, ValueError):
            pass
        try:
            os.killpg(w.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        w.proc.wait()
        self.workers.remove(w)

    def _record(self, rec: dict) -> None:
        self.fh.write(json.dumps(_finite(rec), sort_keys=True, allow_nan=False) + "\n")
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def _stderr_tail(self, w: Worker) -> str:
        try:
            return (w.stderr_path.read_text()[-2000:]) if w.stderr_path else ""
        except OSError:
            return ""

    def _lost(self, w: Worker, status: str, explanation: str, bar) -> int:
        """The cell a worker held ends as crash or timeout; the worker is replaced."""
        assert w.cell is not None
        self._record(w.cell.to_json() | {"cell": w.cell.id, "status": status, "explanation": explanation,
                                         "log": self._stderr_tail(w)})
        if bar:
            bar.update(1)
        self._kill(w)
        return 1

    def run(self, cells: list[Cell]) -> int:
        todo = list(cells)
        done = 0
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=len(cells), unit="cell", desc="matrix", file=sys.stderr)
        while todo or any(w.cell for w in self.workers):
            while len(self.workers) < min(self.jobs, len(todo) + sum(1 for w in self.workers if w.cell)):
                self._spawn()
            for w in self.workers:
                if w.ready and w.cell is None and todo:
                    w.cell = todo.pop(0)
                    w.deadline = time.monotonic() + self.timeout
                    assert w.proc.stdin is not None
                    w.proc.stdin.write((json.dumps(w.cell.to_json()) + "\n").encode())
                    w.proc.stdin.flush()
            now = time.monotonic()
            wait = min([w.deadline - now for w in self.workers if w.cell] or [1.0])
            for key, _ in self.sel.select(timeout=max(0.01, wait)):
                w = key.data
                chunk = os.read(w.proc.stdout.fileno(), 1 << 16)
                if not chunk:
                    if w.cell is not None:
                        done += self._lost(w, "crash", f"worker died (exit {w.proc.poll()}) during the cell", bar)
                    else:
                        self.start_failures += 1
                        self._kill(w)
                        if self.start_failures >= 3:
                            # A worker that cannot even start will not start for the next cell either.
                            log = self._stderr_tail(w)
                            for c in todo:
                                self._record(c.to_json() | {"cell": c.id, "status": "crash", "log": log,
                                                            "explanation": "matrix worker failed to start (see log)"})
                            done += len(todo)
                            todo.clear()
                    continue
                w.buf += chunk
                while b"\n" in w.buf:
                    line, w.buf = w.buf.split(b"\n", 1)
                    text = line.decode(errors="replace")
                    if not text.startswith(PREFIX):
                        continue
                    msg = json.loads(text[len(PREFIX):])
                    if msg.get("ready"):
                        w.ready = True
                        continue
                    self._record(msg)
                    w.cell = None
                    done += 1
                    if bar:
                        bar.update(1)
            now = time.monotonic()
            for w in list(self.workers):
                if w.cell is not None and now > w.deadline:
                    done += self._lost(w, "timeout", f"no result within {self.timeout:.0f} s; worker killed", bar)
        if bar:
            bar.close()
        for w in list(self.workers):
            assert w.proc.stdin is not None
            w.proc.stdin.close()
            w.proc.wait(timeout=30)
            self.sel.unregister(w.proc.stdout)
            self.workers.remove(w)
        self.fh.close()
        return done


def write_junit(records: list[dict], path: Path) -> None:
    failures = sum(r["status"] in ("fail", "compile_error", "crash", "timeout") for r in records)
    skipped = sum(r["status"] == "unsupported" for r in records)
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             f'<testsuite name="lutao-matrix" tests="{len(records)}" failures="{failures}" skipped="{skipped}">']
    for r in records:
        name = quoteattr(r["cell"])
        t = r.get("duration_s", 0)
        lines.append(f'  <testcase classname="lutao.{r.get("shader", "")}.{r.get("target", "")}" name={name} time="{t}">')
        msg = quoteattr(r.get("explanation", "") or r["status"])
        if r["status"] in ("fail", "compile_error", "crash", "timeout"):
            lines.append(f'    <failure type="{r["status"]}" message={msg}>{escape(r.get("log", "") or "")}</failure>')
        elif r["status"] == "unsupported":
            lines.append(f"    <skipped message={msg}/>")
        lines.append("  </testcase>")
    lines.append("</testsuite>")
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def run_matrix(out: Path, cells: list[Cell], resume: bool, jobs: int = 2, timeout: float = 60.0,
               progress: bool = True) -> Summary:
    out.mkdir(parents=True, exist_ok=True)
    results = out / RESULTS
    if results.exists() and not resume:
        # A fresh run never overwrites earlier results: they move aside.
        results.replace(out / (RESULTS + ".prev"))
    finished = {r["cell"] for r in read_results(results)} if resume else set()
    if resume and results.exists():
        # Drop a torn last line so appends start on a line of their own.
        good = [json.dumps(r, sort_keys=True) for r in read_results(results)]
        tmp = results.with_suffix(".tmp")
        tmp.write_text("".join(g + "\n" for g in good))
        tmp.replace(results)
    todo = [c for c in cells if c.id not in finished]
    ran = Runner(out, jobs, timeout, progress).run(todo) if todo else 0
    wanted = {c.id for c in cells}
    records = [r for r in read_results(results) if r["cell"] in wanted]
    junit = out / "results.junit.xml"
    write_junit(records, junit)
    counts = {s: sum(r["status"] == s for r in records) for s in STATUSES}
    return Summary(counts, ran, len(cells) - len(todo), results, junit)
