"""Device profiles (profiles.toml): which cells speak for which class of device, and what ships.

One rule decides both: a cell speaks for a profile when the profile accepts its language, LUT format
and filter, and its precision. Binary16-emulating builds speak for no profile: they are the
instrument that judges mediump builds (a Mali-400 computes at mediump what a desktop driver does
not), not a build anyone ships.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .. import assets, programs, targets, tomlfile
from ..errors import LutaoError
from ..toolchain import validate
from .cells import Cell
from .record import CellRecord, Status

PROFILES_FILE = Path(__file__).with_name("profiles.toml")


@functools.cache
def profiles() -> dict[str, dict]:
    try:
        return tomlfile.load(PROFILES_FILE, "profiles")
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise LutaoError(f"{PROFILES_FILE}: {e}") from None


@functools.cache
def _passes_static_check(check: str, path: Path) -> bool:
    if check != "fragment_highp_guarded":
        raise LutaoError(f"{PROFILES_FILE}: unknown static check {check!r}; known: fragment_highp_guarded")
    return path.is_file() and not validate.unguarded_highp(path.read_text())


def accepts(p: dict, cell: Cell, root: Path = assets.ROOT) -> bool:
    if p["language"] != targets.get(cell.target).language:
        return False
    frag = programs.stage_path(root, cell.shader, cell.variant, cell.target, "frag")
    if not all(_passes_static_check(c, frag) for c in p.get("static_checks", [])):
        return False
    if cell.precision == "mediump-fp16emu":
        return False
    if cell.lut_format and cell.lut_format not in p["formats"]:
        return False
    if cell.lut_format in p.get("unfilterable", []) and cell.lut_filter != "nearest":
        return False
    return not (p["fragment_precision"] == "mediump" and cell.precision == "highp")


def profiles_for(cell: Cell, root: Path = assets.ROOT) -> list[str]:
    """The device profiles whose constraints this cell meets (language, format, filter, precision,
    and the profile's static checks of the fragment source under `root`)."""
    return [name for name, p in profiles().items() if accepts(p, cell, root)]


def _emulating_twin(rec: CellRecord, records: list[CellRecord]) -> CellRecord | None:
    """The binary16-emulating cell of the same configuration, which judges a mediump cell."""
    want = {a: getattr(rec.cell, a) for a in ("shader", "lut_encoding", "lut_format", "lut_filter",
                                              "premultiplied", "scene", "resolution")}
    return next((o for o in records if o.precision == "mediump-fp16emu"
                 and all(getattr(o.cell, a) == v for a, v in want.items())), None)


@dataclass
class Shippable:
    cell: str
    status: str
    verdict: str | None
    shippable: bool
    note: str


def shippable(records: list[CellRecord]) -> dict[str, list[Shippable]]:
    """Per device profile: each cell that speaks for it, whether it passes and is faithful.

    A mediump-only profile (mali400, webgl1) takes its verdict from the binary16-emulating build of
    the same configuration, when one exists.
    """
    out: dict[str, list[Shippable]] = {}
    for pname, prof in profiles().items():
        rows = []
        for r in records:
            if pname not in r.profile:
                continue
            verdict, note = r.verdict, ""
            if prof["fragment_precision"] == "mediump":
                emu = _emulating_twin(r, records)
                if emu is None:
                    verdict, note = None, "no binary16-emulating cell to judge mediump by"
                else:
                    verdict, note = emu.verdict, f"verdict from {emu.id}"
            ok = r.status is Status.PASS and verdict == "faithful"
            rows.append(Shippable(r.id, r.status.value, verdict, ok, note))
        out[pname] = rows
    return out
