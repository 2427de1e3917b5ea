"""Runs cells in isolated worker processes with per-cell deadlines; results appended and fsync'd.

Shaped after deqp-runner: each cell's record is final once written, `--resume` skips finished cells
and retries crashed or timed-out ones, and a crash or hang is a status of that cell, not of the run.
One run owns its output folder (a lock), and workers die with the run that started them.

A hang is told from a slow machine by what the worker is doing: workers report each stage of a cell
(execute.STAGES), and only the render stage -- the one a driver can hang in -- has the hang
deadline, counted in the CPU seconds of the worker and everything it started (cputime.py), which
a busy or slow machine does not inflate. The whole cell has a much larger wall-clock cap, for a
worker that hangs without using CPU; the model, the noise floor and the ground truth run under it.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import selectors
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import assets
from ..errors import LutaoError, writing
from ..files import atomic_write
from .cells import Cell
from .cputime import tree_cpu_seconds
from .junit import write_junit
from .profiles import profiles_for
from .record import CellRecord, Status, append, dumps, latest, parse, read_records
from .shards import cost, record_run_info
from .worker import PREFIX

RESULTS = "results.jsonl"
LOCK = ".lutao-matrix.lock"
START_FAILURES = 3     # consecutive workers that die before taking a cell: the run cannot go on
BASE_COST = 96 * 96    # shards.cost of a 96x96 highp cell: what --timeout is meant for
RENDER = "render"      # the stage the hang deadline applies to
WALL_FACTOR = 10.0     # a cell's wall-clock cap: this many render deadlines, plus WALL_FLOOR seconds
WALL_FLOOR = 600.0
POLL = 0.25            # how often a rendering worker's CPU time is read


@dataclass
class Worker:
    proc: subprocess.Popen
    buf: bytes = b""
    cell: Cell | None = None
    wall_deadline: float = 0.0     # time.monotonic() past which the cell is killed, whatever its stage
    stage: str = ""                # the stage the worker last reported for its cell
    stage_cpu0: float | None = None   # CPU seconds when the current render stage began
    stage_wall0: float = 0.0
    ready: bool = False
    stderr_path: Path | None = None


@dataclass
class Summary:
    counts: dict[str, int] = field(default_factory=dict)
    ran: int = 0
    skipped: int = 0
    results: Path = Path()
    junit: Path = Path()
    records: list[CellRecord] = field(default_factory=list)


def _exit_text(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit {code}"


class Runner:
    def __init__(self, out: Path, jobs: int, timeout: float, progress: bool = True, root: Path = assets.ROOT,
                 earlier: dict[str, CellRecord] | None = None, wall_factor: float = WALL_FACTOR,
                 wall_floor: float = WALL_FLOOR):
        self.out, self.jobs, self.timeout, self.progress, self.root = out, jobs, timeout, progress, root
        self.wall_factor, self.wall_floor = wall_factor, wall_floor
        self.earlier = earlier or {}      # records being retried: their outcome goes into `attempts`
        self.sel = selectors.DefaultSelector()
        self.workers: list[Worker] = []
        self.results = out / RESULTS
        with writing(out):
            (out / "logs").mkdir(parents=True, exist_ok=True)
            self.fh = self.results.open("a")
        self.start_failures = 0

    def worker_command(self) -> list[str]:
        return [sys.executable, "-m", "harness.matrix.worker", str(self.out), str(self.root), str(os.getpid())]

    def _spawn(self) -> Worker:
        err = self.out / "logs" / f"worker-{os.getpid()}-{time.monotonic_ns()}.log"
        # The worker imports the same harness as this process (a checkout or an installed wheel) and
        # finds the same tools; it runs in the run's folder, given absolute paths only.
        # (No empty PYTHONPATH entry: that would put the run's folder, the worker's cwd, on sys.path.)
        env = os.environ | {"PYTHONPATH": os.pathsep.join(filter(None, [str(assets.HARNESS.parent),
                                                                        os.environ.get("PYTHONPATH", "")])),
                            "XDG_RUNTIME_DIR": os.environ.get("XDG_RUNTIME_DIR", "/tmp"),
                            "PATH": f"{assets.tools_bin()}{os.pathsep}{os.environ.get('PATH', '')}"}
        with writing(err):
            errf = err.open("w")    # staged: the log a worker streams its stderr into
        proc = subprocess.Popen(self.worker_command(), stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=errf,
                                env=env, cwd=self.out, start_new_session=True)
        errf.close()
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

    def kill_all(self) -> None:
        for w in list(self.workers):
            self._kill(w)

    def _record(self, rec: CellRecord) -> None:
        earlier = self.earlier.get(rec.id)
        append(self.fh, rec.retried(earlier) if earlier else rec)

    def _lost_record(self, cell: Cell, status: Status, explanation: str, log: str) -> CellRecord:
        return CellRecord.of(cell, status, profile=profiles_for(cell, self.root), explanation=explanation, log=log)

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
                w.stage, w.stage_cpu0 = "", None
                w.wall_deadline = time.monotonic() + self.wall_cap(w.cell)
                assert w.proc.stdin is not None
                w.proc.stdin.write((json.dumps(w.cell.to_json()) + "\n").encode())
                w.proc.stdin.flush()

    def deadline(self, cell: Cell) -> float:
        """The render stage's CPU seconds: --timeout for a cell of up to 96x96 at highp; a bigger one
        gets it times the square root of its relative cost (a 1920x1080 mediump cell: 26x)."""
        return self.timeout * max(1.0, cost(cell) / BASE_COST) ** 0.5

    def wall_cap(self, cell: Cell) -> float:
        """The whole cell's wall-clock seconds, every stage together: for a worker that hangs idle."""
        return self.wall_factor * self.deadline(cell) + self.wall_floor

    def _stage(self, w: Worker, stage: str) -> None:
        w.stage = stage
        if stage == RENDER:
            w.stage_cpu0, w.stage_wall0 = tree_cpu_seconds(w.proc.pid), time.monotonic()

    def _render_overrun(self, w: Worker) -> str | None:
        """Why a worker in its render stage is hung, or None while it is within its CPU deadline."""
        if w.cell is None or w.stage != RENDER:
            return None
        limit = self.deadline(w.cell)
        now = tree_cpu_seconds(w.proc.pid)
        if now is None or w.stage_cpu0 is None:     # no /proc: the stage's wall time stands in for its CPU
            used, clock = time.monotonic() - w.stage_wall0, "wall-clock"
        else:
            used, clock = now - w.stage_cpu0, "CPU"
        if used <= limit:
            return None
        return f"the render stage used {used:.1f} {clock} s, past its {limit:.1f} s hang deadline; worker killed"

    def _closed(self, w: Worker, todo: list[Cell], bar) -> int:
        """A worker's output ended: it died during a cell, or before it could take one."""
        try:
            code = w.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            code = None
        if w.cell is not None:
            return self._lost(w, Status.CRASH, f"worker died ({_exit_text(code)}) during the cell", bar)
        self.start_failures += 1
        self._kill(w)
        if self.start_failures < START_FAILURES:
            return 0
        # Workers that cannot even start will not start for the next cell either.
        log = self._stderr_tail(w)
        for c in todo:
            self._record(self._lost_record(c, Status.CRASH, f"matrix worker failed to start ({_exit_text(code)}; "
                                           "see log)", log))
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
            msg = json.loads(body)
            if msg.get("ready"):
                w.ready = True
                self.start_failures = 0
                continue
            if "stage" in msg:
                self._stage(w, str(msg["stage"]))
                continue
            self._record(parse(body, "matrix worker"))
            w.cell, w.stage = None, ""
            done += 1
            if bar:
                bar.update(1)
        return done

    def _loop(self, todo: list[Cell], bar) -> int:
        done = 0
        while todo or any(w.cell for w in self.workers):
            self._assign(todo)
            now = time.monotonic()
            busy = [w for w in self.workers if w.cell]
            wait = min([w.wall_deadline - now for w in busy] + [POLL if any(w.stage == RENDER for w in busy)
                                                                  else 1.0])
            for key, _ in self.sel.select(timeout=max(0.01, wait)):
                w = key.data
                chunk = os.read(w.proc.stdout.fileno(), 1 << 16)
                done += self._received(w, chunk, bar) if chunk else self._closed(w, todo, bar)
            now = time.monotonic()
            for w in list(self.workers):
                if w.cell is None:
                    continue
                if now > w.wall_deadline:
                    done += self._lost(w, Status.TIMEOUT, f"no result within {self.wall_cap(w.cell):.0f} s of "
                                       f"wall-clock time (last stage: {w.stage or 'start'}); worker killed", bar)
                elif (why := self._render_overrun(w)) is not None:
                    done += self._lost(w, Status.TIMEOUT, why, bar)
        return done

    def run(self, cells: list[Cell]) -> int:
        bar = None
        if self.progress:
            from tqdm import tqdm
            bar = tqdm(total=len(cells), unit="cell", desc="matrix", file=sys.stderr)
        try:
            done = self._loop(list(cells), bar)
            for w in list(self.workers):
                assert w.proc.stdin is not None
                w.proc.stdin.close()
                w.proc.wait(timeout=30)
                self.sel.unregister(w.proc.stdout)
                self.workers.remove(w)
            return done
        finally:
            # On Ctrl-C, SIGTERM or a harness bug, no worker outlives the run.
            self.kill_all()
            if bar:
                bar.close()
            self.fh.close()


class OutLock:
    """One run per output folder: an exclusive flock, released by the kernel when its holder dies."""

    def __init__(self, out: Path, what: str = "lutao matrix"):
        self.path = out / LOCK
        self.what = what          # the command holding it, for the refusal of another
        self.fh = None

    def __enter__(self) -> OutLock:
        with writing(self.path):
            self.fh = self.path.open("a+")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.fh.seek(0)
            pid, _, what = (self.fh.read().strip() or "unknown").partition(" ")
            self.fh.close()
            raise LutaoError(f"{self.path.parent}: another {what or 'lutao matrix'} (pid {pid}) is writing this "
                             "folder; wait for it to finish, or use another --out") from None
        try:
            with writing(self.path):
                self.fh.seek(0)
                self.fh.truncate()
                self.fh.write(f"{os.getpid()} {self.what}")
                self.fh.flush()
        except BaseException:
            # A full disk here (ENOSPC at the flush) refuses the run by name; the lock goes with the file.
            self.fh.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        assert self.fh is not None
        self.fh.close()


_TMP_RE = re.compile(r"^\..+\.tmp(\d+)(\.[^.]+)?$")     # files._tmp_for's names: .STEM.tmpPID.SUFFIX


def _sweep_temporaries(images: Path) -> None:
    """Remove the staged images of a writer that died (SIGKILL leaves its .*.tmpPID.png): under the
    lock no other run writes here and this run's workers have not started, so a temporary whose
    process is gone is stale, and --resume would otherwise keep it for ever."""
    if not images.is_dir():
        return
    for p in images.iterdir():
        m = _TMP_RE.match(p.name)
        if not m or not p.is_file():
            continue
        try:
            os.kill(int(m.group(1)), 0)
        except ProcessLookupError:
            p.unlink(missing_ok=True)
        except (PermissionError, OverflowError):
            continue        # alive under another user (or not a pid): not ours to remove


def _start_fresh(out: Path, results: Path, force: bool) -> None:
    """A fresh run never silently replaces a run: it refuses, or with --force moves it aside."""
    if not results.exists():
        return
    earlier = read_records(results)
    if earlier and not force:
        raise LutaoError(f"{out} already holds a matrix run ({len(earlier)} records); continue it with --resume, "
                         "replace it with --force (it moves to results.jsonl.prev), or use another --out")
    results.replace(out / (RESULTS + ".prev"))


def _continue(results: Path) -> dict[str, CellRecord]:
    """The records a resumed run keeps, rewritten once per cell so appends start on a line of their own."""
    earlier = latest(read_records(results))
    if results.exists():
        atomic_write(results, "".join(dumps(r) + "\n" for r in earlier.values()))
    return earlier


def run_matrix(out: Path, cells: list[Cell], resume: bool, jobs: int = 2, timeout: float = 60.0,
               progress: bool = True, root: Path = assets.ROOT, force: bool = False, retries: int = 1,
               run_info: dict | None = None) -> Summary:
    """Run `cells` into `out`; `root` holds the generated programs (the repository by default).

    With `resume`, cells already recorded are kept, except crash and timeout records with fewer than
    `retries` earlier attempts, which run again. The JUnit file is rewritten however the run ends."""
    if jobs < 1 or not (timeout > 0 and timeout < float("inf")):
        raise LutaoError(f"jobs must be >= 1 and the timeout a finite number of seconds > 0 (got {jobs}, {timeout})")
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    results, junit = out / RESULTS, out / "results.junit.xml"
    with OutLock(out):
        junit.unlink(missing_ok=True)   # it described results that are about to change
        _sweep_temporaries(out / "images")
        if not resume:
            _start_fresh(out, results, force)
        if run_info is not None:
            record_run_info(out, run_info, resume)
        earlier = _continue(results) if resume else {}
        retry = {k: r for k, r in earlier.items()
                 if r.status in (Status.CRASH, Status.TIMEOUT) and len(r.attempts) < retries}
        todo = [c for c in cells if c.id not in earlier or c.id in retry]
        ran = 0
        try:
            ran = Runner(out, jobs, timeout, progress, root, retry).run(todo) if todo else 0
        finally:
            wanted = {c.id for c in cells}
            records = [r for r in latest(read_records(results)).values() if r.id in wanted]
            write_junit(records, junit)
    counts = {s.value: sum(r.status is s for r in records) for s in Status}
    return Summary(counts, ran, len(cells) - len(todo), results, junit, records)
