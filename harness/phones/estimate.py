"""A bench variant's passes on each phone: the compilers' dynamic counts through the cost model."""

from __future__ import annotations

import functools

from .. import assets, programs
from ..errors import LutaoError
from . import compilers
from .cost import Entry, compile_one
from .disasm import Cost
from .model import Phone, cycles_per_pixel, pass_ms, phones


@functools.cache
def _cost(phone: Phone, target: str, shader: str, variant: str) -> Cost:
    root = assets.ROOT
    e = Entry(shader, variant, target, programs.stage_path(root, shader, variant, target, "frag"),
              programs.stage_path(root, "fullscreen", "default", target, "vert"))
    return compile_one(phone, e, root).cost      # (lutao's own programs never write into scratch)


def unavailable() -> str | None:
    """Why the phone columns cannot be computed here, or None."""
    try:
        compilers.executable("lima_compiler")
        compilers.executable("ir3_compiler")
    except LutaoError as e:
        return str(e)
    return None


def chain(phone: Phone, target: str, passes: list[dict]) -> dict:
    """Model ms of a chain of passes (each at its own pixel scale) at the phone's resolution."""
    total_ms, cyc, fetches, notes = 0.0, 0.0, 0, []
    for p in passes:
        c = _cost(phone, target, p["shader"], p["variant"])
        if c.dynamic_instructions is None:
            return {"ms": None, "note": f"{p['shader']}.{p['variant']}: {c.note}"}
        scale = float(p.get("scale", 1.0)) ** 2
        cp = cycles_per_pixel(phone, c.dynamic_instructions, c.dynamic_texture_fetches or 0)
        total_ms += pass_ms(phone, cp, scale)
        cyc += cp * scale
        fetches += round((c.dynamic_texture_fetches or 0) * scale)
        if c.spills or c.fills:
            notes.append(f"{p['shader']}.{p['variant']} spills {c.spills}:{c.fills}")
    return {"ms": total_ms, "fps": 1000.0 / total_ms if total_ms else None, "cycles_per_pixel": cyc,
            "fetches_per_pixel": fetches, "note": "; ".join(notes)}


def columns(passes: list[dict]) -> dict[str, dict]:
    """{"note2 es100": {...}, "note3 es300": {...}, ...} for one bench variant; {} without the tools."""
    if unavailable():
        return {}
    out = {}
    for phone in phones():
        for target in phone.targets:
            try:
                out[f"{phone.name} {target}"] = chain(phone, target, passes)
            except LutaoError as e:
                # A program the phone's target does not have (ES 1.00 lacks the 16x16 blur loop, say).
                out[f"{phone.name} {target}"] = {"ms": None, "note": str(e).splitlines()[0]}
    return out
