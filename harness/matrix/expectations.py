"""Known outcomes that are not a port bug, as deqp-runner's baseline lists: what a CI may accept.

expectations.toml lists cells (fnmatch patterns of cell ids) with the status they are known to end
with on a renderer (a substring of its name), and why. A run is clean when every failing cell is
expected, and every expected cell still ends as expected -- a known gap that starts passing is
reported too, so the list never goes stale.
"""

from __future__ import annotations

import fnmatch
import functools
from dataclasses import dataclass, field
from pathlib import Path

from .. import tomlfile
from ..errors import LutaoError
from .record import CellRecord, Status

EXPECTATIONS_FILE = Path(__file__).with_name("expectations.toml")


@dataclass(frozen=True)
class Expectation:
    cells: tuple[str, ...]
    status: Status
    renderer: str
    why: str

    def covers(self, rec: CellRecord) -> bool:
        return (self.renderer in (rec.renderer or "") and
                any(fnmatch.fnmatchcase(rec.id, pat) for pat in self.cells))


@functools.cache
def load(path: Path = EXPECTATIONS_FILE) -> tuple[Expectation, ...]:
    if not path.is_file():
        raise LutaoError(f"{path}: no such expectations file; give an existing --expectations file")
    data = tomlfile.load(path, "expectations")
    out = []
    for i, e in enumerate(data.get("expect", [])):
        where = f"{path}: [[expect]] {i + 1}"
        unknown = set(e) - {"cells", "status", "renderer", "why"}
        if unknown or not e.get("cells") or not e.get("why"):
            raise LutaoError(f"{where}: needs `cells` (patterns), `status`, `renderer` and `why`"
                             + (f"; unknown keys {sorted(unknown)}" if unknown else ""))
        try:
            status = Status(e.get("status"))
        except ValueError:
            raise LutaoError(f"{where}: status {e.get('status')!r} is not one of "
                             f"{', '.join(s.value for s in Status)}") from None
        out.append(Expectation(tuple(e["cells"]), status, str(e.get("renderer", "")), e["why"]))
    return tuple(out)


@dataclass
class Outcome:
    """A run judged against the expectations."""
    unexpected: list[CellRecord] = field(default_factory=list)            # failed, and nobody said it would
    changed: list[tuple[CellRecord, Expectation]] = field(default_factory=list)   # expected X, got Y
    expected: list[tuple[CellRecord, Expectation]] = field(default_factory=list)

    @property
    def clean(self) -> bool:
        return not self.unexpected and not self.changed

    def lines(self, most: int = 20) -> list[str]:
        out = [f"UNEXPECTED {r.status.value}: {r.id}: {r.explanation}" for r in self.unexpected[:most]]
        out += [f"EXPECTED {e.status.value}, GOT {r.status.value}: {r.id} (expectations.toml: {e.why[:80]}); "
                "if it is fixed, remove it from the expectations" for r, e in self.changed[:most]]
        hidden = len(self.unexpected) + len(self.changed) - len(out)
        return out + ([f"... and {hidden} more (see results.junit.xml)"] if hidden > 0 else [])


def judge(records: list[CellRecord], expectations: tuple[Expectation, ...] | None = None) -> Outcome:
    exps = load() if expectations is None else expectations
    o = Outcome()
    for r in records:
        e = next((x for x in exps if x.covers(r)), None)
        if e is None:
            if r.status.is_failure:
                o.unexpected.append(r)
        elif r.status is e.status:
            o.expected.append((r, e))
        else:
            o.changed.append((r, e))
    return o
