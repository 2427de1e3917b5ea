"""Matrices bigger than one machine, the way Mesa's CI spreads dEQP over runners: `--shard I/N` runs a
deterministic, balanced share of the cells; `lutao merge` puts the shards' folders back together,
refusing overlapping or missing cells and mixed tool versions.

Every run folder holds run.json: the whole matrix's cell ids (by digest and count), which shard it
ran and which cells that shard owns, so a merge can prove that nothing is missing or doubled.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from ..errors import LutaoError, writing
from ..files import atomic_write
from .cells import Cell
from .junit import write_junit
from .record import CellRecord, dumps, latest, read_records

RUN_FILE = "run.json"


def parse_shard(text: str) -> tuple[int, int]:
    """'I/N' with 1 <= I <= N."""
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text)
    if not m or not 1 <= int(m.group(1)) <= int(m.group(2)):
        raise LutaoError(f"--shard {text!r}: give I/N with 1 <= I <= N, e.g. --shard 2/4")
    return int(m.group(1)), int(m.group(2))


def cost(c: Cell) -> float:
    """A cell's expected run time, relatively: its pixels, three times over when mediump models run."""
    extra = 3.0 if c.precision != "highp" else 1.0
    return c.resolution[0] * c.resolution[1] * extra


def shard(cells: list[Cell], i: int, n: int) -> list[Cell]:
    """Shard i of n: cells dealt out most expensive first, in a snake (1..n, n..1), so shards balance.

    Deterministic for a given cell list; the shard keeps the matrix's own order."""
    ranked = sorted(cells, key=lambda c: (-cost(c), c.id))
    mine = set()
    for k, c in enumerate(ranked):
        lap, pos = divmod(k, n)
        if (pos if lap % 2 == 0 else n - 1 - pos) == i - 1:
            mine.add(c.id)
    return [c for c in cells if c.id in mine]


def _digest(ids: list[str]) -> str:
    return hashlib.sha256("\n".join(sorted(ids)).encode()).hexdigest()


def run_info(all_cells: list[Cell], mine: list[Cell], which: tuple[int, int]) -> dict:
    """What run.json says of a run: the whole matrix (digest, count), the shard, the shard's cells."""
    return {"matrix_cells": len(all_cells), "matrix_sha256": _digest([c.id for c in all_cells]),
            "shard": list(which), "cells": [c.id for c in mine]}


def record_run_info(out: Path, info: dict, resume: bool) -> None:
    """Write run.json; a resumed run must be the same matrix and shard as the run it continues."""
    path = out / RUN_FILE
    if resume and path.is_file():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise LutaoError(f"{path}: not the run.json lutao writes ({type(e).__name__}: {e}); it is damaged -- "
                             "delete it to resume into this folder anyway, or rerun into a new --out") from None
        if not isinstance(old, dict):
            raise LutaoError(f"{path}: not the run.json lutao writes (a JSON {type(old).__name__}); delete it to "
                             "resume into this folder anyway, or rerun into a new --out")
        if (old.get("matrix_sha256"), old.get("shard")) != (info["matrix_sha256"], info["shard"]):
            raise LutaoError(f"{out}: --resume of another matrix or shard than the one this folder ran "
                             f"(shard {old.get('shard')}); resume with the same --quick/--matrix/--shard")
        return
    atomic_write(path, json.dumps(info, indent=1) + "\n")


@dataclass
class ShardRun:
    folder: Path
    info: dict
    records: dict[str, CellRecord]


def _load(folder: Path) -> ShardRun:
    p = folder / RUN_FILE
    try:
        info = json.loads(p.read_text())
        if not {"matrix_sha256", "matrix_cells", "shard", "cells"} <= set(info):
            raise KeyError("keys")
    except (OSError, ValueError, KeyError, TypeError):     # ValueError: not JSON, or not UTF-8
        raise LutaoError(f"{p}: missing or malformed; is {folder} a `lutao matrix --shard` output folder?") from None
    return ShardRun(folder, info, latest(read_records(folder / "results.jsonl")))


def _resume_command(r: ShardRun) -> str:
    # run.json keeps the command that continues the run (every option that chose its cells).
    cmd = r.info.get("resume")
    if isinstance(cmd, str) and cmd.startswith("lutao matrix --resume"):
        return cmd
    return (f"lutao matrix --resume --out {r.folder.absolute()} --shard {r.info['shard'][0]}/{r.info['shard'][1]}"
            " (and the --quick/--matrix/--programs it ran with)")


def _check(runs: list[ShardRun]) -> None:
    digests = {r.info["matrix_sha256"] for r in runs}
    if len(digests) > 1:
        raise LutaoError("the folders ran different matrices: " + ", ".join(f"{r.folder}" for r in runs))
    n = {r.info["shard"][1] for r in runs}
    got = sorted(r.info["shard"][0] for r in runs)
    if len(n) > 1 or got != list(range(1, next(iter(n)) + 1)):
        raise LutaoError(f"shards {got} of {sorted(n)}: give every shard of one split exactly once")
    seen: dict[str, Path] = {}
    for r in runs:
        missing = [c for c in r.info["cells"] if c not in r.records]
        if missing:
            raise LutaoError(f"{r.folder}: no record for {len(missing)} of its cells (e.g. {missing[0]}); finish it "
                             f"with `{_resume_command(r)}`")
        for cid in r.records:
            if cid in seen:
                raise LutaoError(f"cell {cid} is in both {seen[cid]} and {r.folder}")
            seen[cid] = r.folder
    if len(seen) != runs[0].info["matrix_cells"]:
        raise LutaoError(f"the shards hold {len(seen)} cells, the matrix has {runs[0].info['matrix_cells']}")
    versions = {json.dumps(rec.tool_versions, sort_keys=True) for r in runs for rec in r.records.values()
                if rec.tool_versions}
    if len(versions) > 1:
        raise LutaoError("the shards ran with different tool versions: " + " | ".join(sorted(versions)))


def check(folders: list[Path]) -> list[ShardRun]:
    """The shard folders, refused unless they are every shard of one matrix, each finished, once."""
    runs = [_load(f) for f in folders]
    _check(runs)
    return runs


def merge(folders: list[Path], out: Path, runs: list[ShardRun] | None = None) -> list[CellRecord]:
    """Merge shard folders into `out`: results.jsonl, images, JUnit, run.json; returns the records.
    `runs`: what `check(folders)` already returned (the shards are then not read twice)."""
    if any(out.resolve() == f.resolve() for f in folders):
        raise LutaoError(f"{out}: the merged folder must not be one of the shards")
    runs = runs if runs is not None else check(folders)
    records = [rec for r in runs for rec in r.records.values()]
    with writing(out):
        (out / "images").mkdir(parents=True, exist_ok=True)
        for r in runs:
            for rec in r.records.values():
                for rel in [*rec.images.values(), f"images/{rec.id}.gpu.npy"]:
                    if (r.folder / rel).is_file():
                        shutil.copy2(r.folder / rel, out / rel)
        atomic_write(out / "results.jsonl", "".join(dumps(rec) + "\n" for rec in sorted(records, key=lambda x: x.id)))
        info = {"matrix_cells": runs[0].info["matrix_cells"], "matrix_sha256": runs[0].info["matrix_sha256"],
                "shard": [1, 1], "cells": sorted(c.id for c in records),
                "merged_from": [str(r.folder) for r in runs]}
        atomic_write(out / RUN_FILE, json.dumps(info, indent=1) + "\n")
    write_junit(records, out / "results.junit.xml")
    return records
