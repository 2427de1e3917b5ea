"""The record of one cell: a typed `CellRecord`, written and read as one strict-JSON line by one pair
of functions (`dumps`, `read_records`). `SCHEMA` changes whenever a field changes meaning."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import IO, Any

from ..errors import LutaoError
from .cells import AXES, LATER_AXES, Cell

# 2: verdicts against the noise floor (raw and after the blur), the interval port oracle, the score.
SCHEMA = 2


class Status(StrEnum):
    PASS = "pass"
    FAIL = "fail"
    COMPILE_ERROR = "compile_error"   # the driver or translator rejected the program
    RENDER_ERROR = "render_error"     # the program compiled but the runner could not draw it
    ERROR = "error"                   # a bug in lutao itself (a traceback in the record's log); not retried
    CRASH = "crash"                   # the worker died during the cell
    TIMEOUT = "timeout"
    UNSUPPORTED = "unsupported"

    @property
    def is_failure(self) -> bool:
        """A status that CI should see: the port is wrong, or the cell could not be judged."""
        return self not in (Status.PASS, Status.UNSUPPORTED)


@dataclass
class CellRecord:
    cell: Cell
    status: Status
    algorithm: str
    precision: str
    runtime: str
    explanation: str = ""
    log: str = ""
    profile: list[str] = field(default_factory=list)       # device profiles whose constraints it meets
    defines: dict[str, int] = field(default_factory=dict)
    tool_versions: dict[str, str] = field(default_factory=dict)
    shader_file: str | None = None
    shader_sha256: str | None = None
    renderer: str | None = None
    verdict: str | None = None                             # LUT against the original: faithful/degraded/broken
    verdicts: dict[str, str] = field(default_factory=dict)  # raw and blurred; `verdict` is the worse
    original_variant: str | None = None
    metrics: dict[str, Any] = field(default_factory=dict)  # comparison name -> compare() metrics
    images: dict[str, str] = field(default_factory=dict)   # kind -> path relative to the run folder
    image_sha256: str | None = None
    duration_s: float | None = None
    # Earlier attempts at this cell that crashed or timed out (--resume retries them), oldest first.
    attempts: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def of(cls, cell: Cell, status: Status, **kw: Any) -> CellRecord:
        """A record of `cell`; the facts derived from the cell are fixed here, once."""
        try:
            precision = cell.precision
        except KeyError:      # a variant variants.toml no longer has; the record still says what ran
            precision = "unknown"
        return cls(cell, Status(status), cell.algorithm, precision, cell.runtime, **kw)

    @property
    def id(self) -> str:
        return self.cell.id

    def retried(self, earlier: CellRecord) -> CellRecord:
        """This record as the retry of `earlier`, whose outcome is kept in `attempts`."""
        self.attempts = [*earlier.attempts, {"status": earlier.status.value, "explanation": earlier.explanation,
                                             "duration_s": earlier.duration_s}]
        return self

    def to_json(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "cell"}
        return {"schema": SCHEMA, "cell": self.cell.id, **self.cell.to_json(), **d, "status": self.status.value}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> CellRecord:
        cell = Cell.from_json(d)
        kw = {k: d[k] for k in cls.__dataclass_fields__ if k in d and k not in ("cell", "status")}
        for k, v in kw.items():
            # The readers (report, merge, verdicts) index these: a hand-edited shape is named here.
            want = _SHAPES.get(k)
            if want is not None and not isinstance(v, want[0]):
                raise TypeError(f"its {k!r} is {_json_kind(v)}, not {want[1]}")
        bad = [n for n, m in kw.get("metrics", {}).items() if not isinstance(m, dict)]
        if bad:
            raise TypeError(f"its metrics[{bad[0]!r}] is {_json_kind(kw['metrics'][bad[0]])}, not an object")
        return cls(cell=cell, status=Status(d["status"]), **kw)


_OPT_STR = ((str, type(None)), "a string or null")
_SHAPES: dict[str, tuple[tuple[type, ...], str]] = {
    **dict.fromkeys(("algorithm", "precision", "runtime", "explanation", "log"), ((str,), "a string")),
    **dict.fromkeys(("shader_file", "shader_sha256", "renderer", "verdict", "original_variant", "image_sha256"),
                    _OPT_STR),
    **dict.fromkeys(("defines", "tool_versions", "verdicts", "metrics", "images"), ((dict,), "an object")),
    **dict.fromkeys(("profile", "attempts"), ((list,), "a list")),
    "duration_s": ((int, float, type(None)), "a number or null"),
}


def _json_kind(v: object) -> str:
    names = {dict: "an object", list: "a list", str: "a string", bool: "true/false", type(None): "null"}
    return names.get(type(v), "a number")


def _finite(o: object) -> object:
    """Records are strict JSON: a non-finite number becomes null."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite(v) for v in o]
    return o


def dumps(rec: CellRecord) -> str:
    """One record as one line of strict JSON (no NaN), keys sorted so equal records are equal bytes."""
    return json.dumps(_finite(rec.to_json()), sort_keys=True, allow_nan=False)


def append(fh: IO[str], rec: CellRecord) -> None:
    """Append one record and make it durable before the next cell starts."""
    fh.write(dumps(rec) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


def _bare(constant: str, where: str) -> float:
    # lutao writes a non-finite number as null (dumps); a bare NaN or Infinity was put there by hand
    # and would be summed and printed as "nan".
    raise LutaoError(f"{where}: holds a bare {constant}, which is not JSON (lutao writes null there); the file was "
                     "edited -- restore it, or rerun into a new --out")


def parse(line: str, where: str) -> CellRecord:
    """One line as a record; a line of another schema, or not a record at all, is a clear error."""
    d = json.loads(line, parse_constant=lambda c: _bare(c, where))
    if not isinstance(d, dict):
        got = "null" if d is None else f"a JSON {type(d).__name__}"
        raise LutaoError(f"{where}: not a cell record ({got}); the file was edited or damaged -- delete that line "
                         "(--resume reruns its cell), or rerun into a new --out")
    if d.get("schema") != SCHEMA:
        raise LutaoError(f"{where}: a record of schema {d.get('schema')!r}; this lutao reads schema {SCHEMA}. "
                         "Rerun the matrix into a new --out folder.")
    missing = [k for k in ("cell", "status", *AXES) if k not in d and k not in LATER_AXES]
    if missing:
        raise LutaoError(f"{where}: a cell record without {', '.join(missing)}")
    try:
        rec = CellRecord.from_json(d)
    except (TypeError, ValueError) as e:
        raise LutaoError(f"{where}: malformed cell record ({e}); the file was edited or damaged -- delete that "
                         "line (--resume reruns its cell), or rerun into a new --out") from None
    if rec.id != d["cell"]:
        raise LutaoError(f"{where}: record names cell {d['cell']!r} but its axes make {rec.id!r}")
    return rec


def latest(records: list[CellRecord]) -> dict[str, CellRecord]:
    """The last record of each cell (a retry is appended after the attempt it replaces), in file order."""
    out: dict[str, CellRecord] = {}
    for r in records:
        out.pop(r.id, None)
        out[r.id] = r
    return out


def read_records(path: Path) -> list[CellRecord]:
    """Every record of a results file; a last line cut short by a kill is ignored (and rerun on --resume)."""
    if not path.is_file():
        if path.exists():
            raise LutaoError(f"{path}: not a file (a folder or a device), so it holds no results; move it away "
                             "and rerun into a new --out")
        return []
    # Bytes, line by line: a damaged file (binary, another encoding) is named by its line, as a
    # line that is not JSON is; a BOM an editor added is not damage.
    try:
        lines = path.read_bytes().removeprefix(b"\xef\xbb\xbf").splitlines()
    except OSError as e:
        raise LutaoError(f"{path}: cannot read it ({e.strerror}); check its permissions") from None
    out = []
    for n, raw in enumerate(lines, 1):
        try:
            line = raw.decode("utf-8")
            if not line.strip():
                continue
            out.append(parse(line, f"{path}:{n}"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            if n == len(lines):
                continue
            raise LutaoError(f"{path}:{n}: not a JSON line of UTF-8 text; the file is damaged -- rerun into a new "
                             "--out") from None
    return out
