"""The paper's phones as data (phones.toml) and the fragment-bound cost model: pure functions."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from .. import tomlfile

HERE = Path(__file__).parent


@dataclass(frozen=True)
class Phone:
    name: str
    device: str
    gpu: str
    compiler: str
    gpu_id: str
    targets: tuple[str, ...]
    resolution: tuple[int, int]
    clock_mhz: float
    lanes: int
    cycles_per_issue: float
    texels_per_clock: float | None
    why: str


@dataclass(frozen=True)
class PaperFigures:
    fps_gain: float
    speedup: tuple[float, float]
    original_fps_below: float

    def original_fps(self) -> tuple[float, float]:
        """The original's FPS f0 implied by f0 + gain = r f0 over the claimed range of r."""
        lo, hi = self.speedup
        return self.fps_gain / (hi - 1), self.fps_gain / (lo - 1)


@functools.cache
def _data() -> dict:
    return tomlfile.load(HERE / "phones.toml", "phones")


def phones() -> list[Phone]:
    out = []
    for name, p in _data()["phone"].items():
        out.append(Phone(name, p["device"], p["gpu"], p["compiler"], str(p["gpu_id"]), tuple(p["targets"]),
                         (int(p["resolution"][0]), int(p["resolution"][1])), float(p["clock_mhz"]), int(p["lanes"]),
                         float(p["cycles_per_issue"]), p.get("texels_per_clock"), p["why"]))
    return out


def paper(phone: str) -> PaperFigures:
    p = _data()["paper"][phone]
    return PaperFigures(float(p["fps_gain"]), (float(p["speedup"][0]), float(p["speedup"][1])),
                        float(p["original_fps_below"]))


def cycles_per_pixel(phone: Phone, dynamic_instructions: float, dynamic_fetches: float) -> float:
    """Issue cycles one lane spends on one pixel; the texture units bound it from below where known."""
    alu = dynamic_instructions * phone.cycles_per_issue
    if phone.texels_per_clock:
        return max(alu, dynamic_fetches * phone.lanes / phone.texels_per_clock)
    return alu


def pass_ms(phone: Phone, cycles: float, pixel_scale: float = 1.0) -> float:
    w, h = phone.resolution
    return w * h * pixel_scale * cycles / (phone.lanes * phone.clock_mhz * 1e6) * 1e3
