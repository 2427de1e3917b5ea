"""The declared shader variants (hlsl_src/variants.toml) as plain data."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .. import REPO_ROOT
from ..errors import LutaoError

HLSL_DIR = REPO_ROOT / "hlsl_src"
VARIANTS_FILE = HLSL_DIR / "variants.toml"

TARGETS: dict[str, dict[str, str]] = {
    # target -> (output folder, file extension per stage, translator)
    "es100": {"dir": "glsl_es", "vert": "vert", "frag": "frag", "translator": "spirv-cross"},
    "es300": {"dir": "glsl_es", "vert": "vert", "frag": "frag", "translator": "spirv-cross"},
    "es300-naga": {"dir": "glsl_es", "vert": "vert", "frag": "frag", "translator": "naga"},
    "wgsl": {"dir": "wgsl", "vert": "wgsl", "frag": "wgsl", "translator": "naga"},
}


@dataclass(frozen=True)
class SamplerState:
    filter: str
    wrap: str
    mips: bool
    colour_space: str
    format: str

    def as_dict(self) -> dict[str, object]:
        return {"filter": self.filter, "wrap": self.wrap, "mips": self.mips,
                "colour_space": self.colour_space, "format": self.format}


@dataclass(frozen=True)
class Variant:
    shader: str
    name: str
    defines: dict[str, int]
    targets: tuple[str, ...]
    fp16emu: bool = False
    doc: str = ""
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def is_default(self) -> bool:
        return self.name == "default"


@dataclass(frozen=True)
class Shader:
    name: str
    source: str
    stage: str
    textures: dict[str, SamplerState]
    variants: dict[str, Variant]
    root: Path = HLSL_DIR

    @property
    def path(self) -> Path:
        return self.root / self.source


def output_name(shader: str, variant: str, target: str, stage: str) -> str:
    """Relative output path: glsl_es/ssao_lut.es100.frag, wgsl/ssao_lut.s32.wgsl, ..."""
    t = TARGETS[target]
    parts = [shader] if variant == "default" else [shader, variant]
    if target != "wgsl":
        parts.append(target)
    parts.append(t[stage])
    return f"{t['dir']}/{'.'.join(parts)}"


def load(path: Path = VARIANTS_FILE) -> dict[str, Shader]:
    try:
        data = tomllib.loads(path.read_text())
        return _parse(data, path)
    except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError) as e:
        raise LutaoError(f"{path}: cannot read the variant table: {type(e).__name__}: {e}") from None


def _parse(data: dict, path: Path) -> dict[str, Shader]:
    all_targets = tuple(data.get("targets", TARGETS))
    shaders: dict[str, Shader] = {}
    for sname, s in data["shaders"].items():
        textures = {t: SamplerState(**st) for t, st in s.get("textures", {}).items()}
        variants = {}
        for vname, v in s["variants"].items():
            targets = tuple(v.get("targets", s.get("targets", all_targets)))
            unknown = [t for t in targets if t not in TARGETS]
            if unknown:
                raise LutaoError(f"{path}: variant {sname}.{vname} names unknown targets {unknown}; "
                                 f"valid: {', '.join(TARGETS)}")
            variants[vname] = Variant(sname, vname, dict(v.get("defines", {})), targets,
                                      bool(v.get("fp16emu", False)), v.get("doc", ""),
                                      dict(v.get("meta", {})))
        if "default" not in variants:
            raise LutaoError(f"{path}: shader {sname} has no `default` variant")
        shaders[sname] = Shader(sname, s["source"], s["stage"], textures, variants, path.parent)
    return shaders


def select(shaders: dict[str, Shader], variant_names: list[str] | None, targets: list[str] | None,
           ) -> list[tuple[Variant, str]]:
    """(variant, target) jobs for the CLI's --variant/--target filters; unknown names list valid ones."""
    if targets:
        bad = [t for t in targets if t not in TARGETS]
        if bad:
            raise LutaoError(f"unknown target {', '.join(bad)}; valid targets: {', '.join(TARGETS)}")
    every = {f"{v.shader}.{v.name}": v for s in shaders.values() for v in s.variants.values()}
    chosen: list[Variant]
    if variant_names:
        chosen = []
        for name in variant_names:
            hits = [v for k, v in every.items() if name in (k, v.name)]
            if not hits:
                raise LutaoError(f"unknown variant {name!r}; valid variants: {', '.join(sorted(every))}")
            chosen.extend(h for h in hits if h not in chosen)
    else:
        chosen = list(every.values())
    return [(v, t) for v in chosen for t in v.targets if not targets or t in targets]
