"""Runs cells in isolated worker processes with per-cell timeouts; results appended and fsync'd.

Shaped after deqp-runner: each cell's record is final once written, `--resume` skips finished cells,
and a crash or hang is a status of that cell, not of the run.
"""

from __future__ import annotations

import json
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
from ..errors import writing
from .cells import Cell
from .profiles import profiles_for
from .record import CellRecord, Status, append, dumps, parse, read_records
from .worker import PREFIX

RESULTS = "results.jsonl"


@dataclass
class Worker:
    proc: subprocess.Popen
    buf: bytes = b""
    cell: Cell | None = None
    deadline: float = 0.0
    ready: bool = False
    stderr_path: Path | None = None


@dataclass
class Summary:
    counts: dict[str, int] = field(default_factory=dict)
    ran: int = 0
    skipped: int = 0
    results: Path = Path()
    junit: Path = Path()


class Runner:
    def __init__(self, out: Path, jobs: int, timeout: float, progress: bool = True, root: Path = REPO_ROOT):
        self.out, self.jobs, self.timeout, self.progress, self.root = out, jobs, timeout, progress, root
        self.sel = selectors.DefaultSelector()
        self.workers: list[Worker] = []
        self.results = out / RESULTS
        with writing(out):
            (out / "logs").mkdir(parents=True, exist_ok=True)
            self.fh = self.results.open("a")
        self.start_failures = 0

    def _spawn(self) -> Worker:
        err = self.out / "logs" / f"worker-{os.getpid()}-{time.monotonic_ns()}.log"
        env = os.environ | {"PYTHONPATH": str(REPO_ROOT), "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp"),
                            "PATH": f"{REPO_ROOT / '.tools' / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
        proc = subprocess.Popen([sys.executable, "-m", "harness.matrix.worker", str(self.out), str(self.root)],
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

    def _record(self, rec: CellRecord) -> None:
        append(self.fh, rec)

    def _lost_record(self, cell: Cell, status: Status, explanation: str, log: str) -> CellRecord:
        return CellRecord.of(cell, status, profile=profiles_for(cell), explanation=explanation, log=log)

    def _stderr_tail(self, w: Worker) -> str:
        try:
            return (w.stderr_path.read_text()[-2000:]) if w.stderr_path else ""
        except OSError:
            return ""

    def _lost(self, w: Worker, status: Status, explanation: str, bar) -> int:
        """The cell a worker held ends as crash or timeout; the worker is replaced."""
        assert w.cell is not None
        self._record(self._lost_record(w.cell, status, explanation, self._stderr_tail(w)))
        if bar:
            bar.update(1)
        self._kill(w)
        return 1

    def _assign(self, todo: list[Cell]) -> None:
        """Keep up to `jobs` workers, and give each ready idle one the next cell."""
        while len(self.workers) < min(self.jobs, len(todo) + sum(1 for w in self.workers if w.cell)):
            self._spawn()
        for w in self.workers:
            if w.ready and w.cell is None and todo:
                w.cell = todo.pop(0)
                w.deadline = time.monotonic() + self.timeout
                assert w.proc.stdin is not None
                w.proc.stdin.write((json.dumps(w.cell.to_json()) + "\n").encode())
                w.proc.stdin.flush()

    def _closed(self, w: Worker, todo: list[Cell], bar) -> int:
        """A worker's output ended: it died during a cell, or before it could take one."""
        if w.cell is not None:
            return self._lost(w, Status.CRASH, f"worker died (exit {w.proc.poll()}) during the cell", bar)
        self.start_failures += 1
        self._kill(w)
        if self.start_failures < 3:
            return 0
        # A worker that cannot even start will not start for the next cell either.
        log = self._stderr_tail(w)
        for c in todo:
            self._record(self._lost_record(c, Status.CRASH, "matrix worker failed to start (see log)", log))
        n = len(todo)
        todo.clear()
        return n

    def _received(self, w: Worker, chunk: bytes, bar) -> int:
        """Protocol lines from a worker: `ready`, or a finished cell's record."""
        done = 0
        w.buf += chunk
        while b"\n" in w.buf:
            line, w.buf = w.buf.split(b"\n", 1)
            text = line.decode(errors="replace")
            if not text.startswith(PREFIX):
                continue
            body = text[len(PREFIX):]
            if json.loads(body).get("ready"):
                w.ready = True
                continue
            self._record(parse(body, "matrix worker"))
            w.cell = None
            done += 1
            if bar:
                bar.update(1)
        return done

    def run(self, cells: list[Cell]) -> int:
        todo = list(cells)
        done = 0
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=len(cells), unit="cell", desc="matrix", file=sys.stderr)
        while todo or any(w.cell for w in self.workers):
            self._assign(todo)
            now = time.monotonic()
            wait = min([w.deadline - now for w in self.workers if w.cell] or [1.0])
            for key, _ in self.sel.select(timeout=max(0.01, wait)):
                w = key.data
                chunk = os.read(w.proc.stdout.fileno(), 1 << 16)
                done += self._received(w, chunk, bar) if chunk else self._closed(w, todo, bar)
            now = time.monotonic()
            for w in list(self.workers):
                if w.cell is not None and now > w.deadline:
                    done += self._lost(w, Status.TIMEOUT, f"no result within {self.timeout:.0f} s; worker killed", bar)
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


def write_junit(records: list[CellRecord], path: Path) -> None:
    failures = sum(r.status.is_failure for r in records)
    skipped = sum(r.status is Status.UNSUPPORTED for r in records)
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             f'<testsuite name="lutao-matrix" tests="{len(records)}" failures="{failures}" skipped="{skipped}">']
    for r in records:
        t = r.duration_s or 0
        lines.append(f'  <testcase classname="lutao.{r.cell.shader}.{r.cell.target}" name={quoteattr(r.id)} time="{t}">')
        msg = quoteattr(r.explanation or r.status.value)
        if r.status.is_failure:
            lines.append(f'    <failure type="{r.status.value}" message={msg}>{escape(r.log or "")}</failure>')
        elif r.status is Status.UNSUPPORTED:
            lines.append(f"    <skipped message={msg}/>")
        lines.append("  </testcase>")
    lines.append("</testsuite>")
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def run_matrix(out: Path, cells: list[Cell], resume: bool, jobs: int = 2, timeout: float = 60.0,
               progress: bool = True, root: Path = REPO_ROOT) -> Summary:
    """Run `cells` into `out`; `root` holds the generated programs (the repository by default)."""
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    results = out / RESULTS
    if results.exists() and not resume:
        # A fresh run never overwrites earlier results: they move aside.
        results.replace(out / (RESULTS + ".prev"))
    earlier = read_records(results) if resume else []
    if resume and results.exists():
        # Drop a torn last line so appends start on a line of their own.
        tmp = results.with_suffix(".tmp")
        tmp.write_text("".join(dumps(r) + "\n" for r in earlier))
        tmp.replace(results)
    finished = {r.id for r in earlier}
    todo = [c for c in cells if c.id not in finished]
    ran = Runner(out, jobs, timeout, progress, root).run(todo) if todo else 0
    wanted = {c.id for c in cells}
    records = [r for r in read_records(results) if r.id in wanted]
    junit = out / "results.junit.xml"
    write_junit(records, junit)
    counts = {s.value: sum(r.status is s for r in records) for s in Status}
    return Summary(counts, ran, len(cells) - len(todo), results, junit)
