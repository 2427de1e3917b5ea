"""Expanding matrix.toml into cells; thresholds and profiles as data."""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

from ..errors import LutaoError
from ..programs import RUNTIME
from ..toolchain.variants import load as load_variants

HERE = Path(__file__).parent
AXES = ("shader", "variant", "target", "lut_encoding", "lut_format", "lut_filter", "premultiplied", "scene",
        "resolution")


@dataclass(frozen=True)
class Cell:
    shader: str
    variant: str
    target: str
    lut_encoding: str | None
    lut_format: str | None
    lut_filter: str | None
    premultiplied: bool
    scene: str
    resolution: tuple[int, int]
    frag_override: str | None = None     # tests plant bugs in a copy of a generated shader

    @property
    def algorithm(self) -> str:
        return "original" if self.shader == "ssao_reflect" else "lut"

    @property
    def precision(self) -> str:
        v = self.variant
        return "mediump-fp16emu" if v.endswith("fp16emu") else "mediump" if "mediump" in v else "highp"

    @property
    def runtime(self) -> str:
        return RUNTIME[self.target]

    @property
    def id(self) -> str:
        parts = [self.shader, self.variant, self.target]
        if self.shader == "ssao_lut":
            parts += [str(self.lut_encoding), str(self.lut_format), str(self.lut_filter),
                      "premult" if self.premultiplied else "straight"]
        parts += [self.scene, f"{self.resolution[0]}x{self.resolution[1]}"]
        if self.frag_override:
            parts.append("override-" + Path(self.frag_override).stem.replace(".", "-"))
        return ".".join(parts)

    def to_json(self) -> dict[str, object]:
        return asdict(self) | {"resolution": list(self.resolution)}

    @classmethod
    def from_json(cls, d: dict) -> Cell:
        d = dict(d)
        d["resolution"] = tuple(d["resolution"])
        return cls(**d)


def _load(name: str) -> dict:
    p = HERE / name
    try:
        return tomllib.loads(p.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise LutaoError(f"{p}: {e}") from None


def thresholds() -> dict:
    return _load("thresholds.toml")


def profiles() -> dict:
    return _load("profiles.toml")


def expand(quick: bool, path: Path | None = None) -> list[Cell]:
    if path is not None:
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise LutaoError(f"{path}: cannot read the matrix declaration: {e}") from None
    else:
        data = _load("matrix.toml")
    defaults = data["defaults"]
    full = data.get("full", {})
    shaders = load_variants()
    cells: dict[str, Cell] = {}
    for g in data["group"]:
        if quick and not g.get("quick"):
            continue
        axes = {}
        for a in AXES:
            if a in g:
                axes[a] = g[a]
            elif not quick and a in full:
                axes[a] = full[a]
            elif a in defaults:
                axes[a] = defaults[a]
            else:
                axes[a] = [None]
        for combo in itertools.product(*(axes[a] for a in AXES)):
            kw = dict(zip(AXES, combo, strict=True))
            if kw["shader"] != "ssao_lut":
                kw.update(lut_encoding=None, lut_format=None, lut_filter=None, premultiplied=False)
            kw["resolution"] = tuple(kw["resolution"])
            kw["premultiplied"] = bool(kw["premultiplied"])
            sh = shaders.get(kw["shader"])
            if sh is None or kw["variant"] not in sh.variants:
                raise LutaoError(f"matrix.toml names {kw['shader']}.{kw['variant']}, which variants.toml lacks")
            if kw["target"] not in sh.variants[kw["variant"]].targets:
                continue
            c = Cell(**kw)
            cells.setdefault(c.id, c)
    return list(cells.values())
