"""The declared shader variants (hlsl_src/variants.toml) as plain data.

A variant is a set of preprocessor defines over one HLSL source. The defaults of those defines are
declared once, in the sources (`#ifndef X` / `#define X value`), and read from there.
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import lutgen

from .. import assets, targets, tomlfile
from ..errors import LutaoError

HLSL_DIR = assets.path("hlsl_src")
VARIANTS_FILE = HLSL_DIR / "variants.toml"

# The ssao_lut SIGN_DECODE define, by the decode name lutgen's encodings and variants.toml use.
SIGN_DECODE = {"alpha": 0, "biased": 1, "signed": 2}
_DEFAULT_RE = re.compile(r"^#ifndef (\w+)\s*\n#define \1 (-?\d+)\s*$", re.M)
_INCLUDE_RE = re.compile(r'^#include "([^"]+)"', re.M)


def declared_defines(source: Path, seen: frozenset[Path] = frozenset()) -> set[str]:
    """The defines a source and the files it includes read, as they declare them with a default."""
    if source in seen or not source.is_file():
        return set()
    text = _scan_text(source)
    out = {name for name, _ in _DEFAULT_RE.findall(text)}
    for inc in _INCLUDE_RE.findall(text):
        out |= declared_defines(source.parent / inc, seen | {source})
    return out


def _scan_text(path: Path) -> str:
    """A source as text for scanning its defines and includes only: glslang takes any bytes in
    comments (a Latin-1 author's name, a stray non-UTF-8 file beside the shader), and so must this;
    latin-1 maps every byte, and the ASCII directives read the same either way."""
    return path.read_bytes().decode("latin-1")


@functools.cache
def source_defaults(src_dir: Path = HLSL_DIR) -> dict[str, int]:
    """Every define the sources read, with the value they give it when a variant does not."""
    out: dict[str, int] = {}
    for p in sorted(q for q in src_dir.glob("*.hlsl*") if q.is_file()):
        for name, value in _DEFAULT_RE.findall(_scan_text(p)):
            out[name] = int(value)
    return out


def resolve(defines: Mapping[str, int], src_dir: Path = HLSL_DIR) -> dict[str, int]:
    """A variant's defines completed with the sources' defaults: what the compiled shader sees."""
    return source_defaults(src_dir) | dict(defines)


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
    root: Path = HLSL_DIR
    noise: str = "paper"         # which texture _NoiseTex holds (NOISES); variants.toml's `noise`

    @property
    def is_default(self) -> bool:
        return self.name == "default"

    @property
    def settings(self) -> dict[str, int]:
        return resolve(self.defines, self.root)

    @property
    def samples(self) -> int:
        return self.settings["SAMPLES"]

    @property
    def noise_size(self) -> int:
        return self.settings["NOISE_SIZE"]

    @property
    def noise_texture(self) -> tuple[str, int, float, str]:
        """What the variant's _NoiseTex is: (kind, size, period, encoding) -- the paper's random RGB8
        (period and encoding unused), or lutgen.rotation_noise's tile of the rotations of the variant's
        own period (a turn over DIRECTIONS) in the channels it reads (DIRECTION_FROM_NOISE: RG as a unit
        vector; otherwise R as the angle in turns). Hashable: inputs.scene_inputs caches on it."""
        s = self.settings
        if self.noise == "paper":
            return ("paper", self.noise_size, 1.0, "rgb")
        return (self.noise, self.noise_size, 1.0 / s["DIRECTIONS"],
                "unit" if s.get("DIRECTION_FROM_NOISE") else "angle")

    def noise_bytes(self) -> np.ndarray:
        """The RGB8 bytes of the variant's _NoiseTex (row 0 = bottom): what every path uploads."""
        return noise_bytes(self.noise_texture)

    @property
    def precision(self) -> str:
        """highp, mediump (relaxed, as the driver takes it) or mediump-fp16emu (rounded to binary16)."""
        if self.fp16emu:
            return "mediump-fp16emu"
        return "mediump" if self.settings.get("PRECISION_MEDIUMP") else "highp"

    @property
    def lut_encodings(self) -> tuple[str, ...]:
        """The lutgen encodings this variant decodes (variants.toml meta; empty for non-LUT shaders)."""
        return tuple(self.meta.get("lut_encodings", ()))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Shader:
    name: str
    source: str
    stage: str
    textures: dict[str, SamplerState]
    variants: dict[str, Variant]
    root: Path = HLSL_DIR
    entry: str = "main"          # the HLSL function glslang compiles (`-e`)
    # A shader of the user's own (`lutao build --shader`): its interface keeps its own names, and its
    # reflection is read from the generated code, not from lutao's conventions (one varying, scrPos).
    foreign: bool = False

    @property
    def path(self) -> Path:
        return self.root / self.source


# The noise textures a shader may name (variants.toml `noise`): the paper's random one (seed 0), which
# the paper's programs need as it is (their LUT is baked from it), or the rotation tile (issue 28).
NOISES = ("paper", "rotations")


@functools.cache
def _noise(texture: tuple[str, int, float, str]) -> np.ndarray:
    kind, size, period, encoding = texture
    return lutgen.noise_bytes(size, 0) if kind == "paper" else lutgen.rotation_noise(size, period, encoding)


def noise_bytes(texture: tuple[str, int, float, str]) -> np.ndarray:
    """A Variant.noise_texture as RGB8 bytes (a copy of the cached one)."""
    return _noise(texture).copy()


def output_name(shader: str, variant: str, target: str, stage: str) -> str:
    """Relative output path: glsl_es/ssao_lut.es100.frag, wgsl/ssao_lut.s32.wgsl, ..."""
    return targets.get(target).output_name(shader, variant, stage)


def load(path: Path = VARIANTS_FILE) -> dict[str, Shader]:
    try:
        data = tomlfile.load(path, "variants")
        return _parse(data, path)
    except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError) as e:
        raise LutaoError(f"{path}: cannot read the variant table: {type(e).__name__}: {e}") from None


@functools.cache
def catalog() -> dict[str, Shader]:
    """The repository's own variant table, read once per process."""
    return load()


def _check_lut_meta(v: Variant, path: Path) -> None:
    """`meta.lut_decode` must be what SIGN_DECODE compiles, and every listed encoding must be read by it."""
    decode = v.meta.get("lut_decode")
    if decode is None:
        return
    where = f"{path}: variant {v.shader}.{v.name}"
    if decode not in SIGN_DECODE:
        raise LutaoError(f"{where}: meta.lut_decode {decode!r} is not one of {', '.join(SIGN_DECODE)}")
    compiled = v.settings.get("SIGN_DECODE", 0)
    if SIGN_DECODE[str(decode)] != compiled:
        raise LutaoError(f"{where}: meta.lut_decode is {decode!r} but the variant compiles SIGN_DECODE={compiled}")
    for enc in v.lut_encodings:
        if enc not in lutgen.ENCODINGS:
            raise LutaoError(f"{where}: meta.lut_encodings names {enc!r}; lutgen has {', '.join(lutgen.ENCODINGS)}")
        if lutgen.ENCODINGS[enc].shader_decode != decode:
            raise LutaoError(f"{where}: encoding {enc!r} is decoded by {lutgen.ENCODINGS[enc].shader_decode!r}, "
                             f"not by this variant's {decode!r}")


def _check_defines(path: Path, shader: str, source: Path, variants: dict[str, Variant]) -> None:
    """A define the source never reads is a typo that would build a copy of the default variant."""
    known = declared_defines(source)
    for v in variants.values():
        unknown = sorted(set(v.defines) - known)
        if unknown:
            raise LutaoError(f"{path}: variant {shader}.{v.name} sets {', '.join(unknown)}, which {source.name} "
                             f"does not read; it reads {', '.join(sorted(known)) or 'no defines'}")


def _parse(data: dict, path: Path) -> dict[str, Shader]:
    shaders: dict[str, Shader] = {}
    for sname, s in data["shaders"].items():
        textures = {t: SamplerState(**st) for t, st in s.get("textures", {}).items()}
        variants = {}
        for vname, v in s["variants"].items():
            names = tuple(v.get("targets", s.get("targets", tuple(targets.TARGETS))))
            unknown = [t for t in names if t not in targets.TARGETS]
            if unknown:
                raise LutaoError(f"{path}: variant {sname}.{vname} names unknown targets {unknown}; "
                                 f"valid: {', '.join(targets.TARGETS)}")
            variants[vname] = Variant(sname, vname, dict(v.get("defines", {})), names,
                                      bool(v.get("fp16emu", False)), v.get("doc", ""),
                                      dict(v.get("meta", {})), path.parent, v.get("noise", s.get("noise", "paper")))
            if variants[vname].noise not in NOISES:
                raise LutaoError(f"{path}: variant {sname}.{vname} names noise {variants[vname].noise!r}; "
                                 f"valid: {', '.join(NOISES)}")
            check_define_values(variants[vname].defines, f"{path}: variant {sname}.{vname}")
            _check_lut_meta(variants[vname], path)
        if "default" not in variants:
            raise LutaoError(f"{path}: shader {sname} has no `default` variant")
        if not (path.parent / s["source"]).is_file():
            raise LutaoError(f"{path}: shader {sname}'s source {s['source']} is not in {path.parent}")
        _check_defines(path, sname, path.parent / s["source"], variants)
        shaders[sname] = Shader(sname, s["source"], s["stage"], textures, variants, path.parent)
    return shaders


def select(shaders: dict[str, Shader], variant_names: list[str] | None, target_names: list[str] | None,
           ) -> list[tuple[Variant, str]]:
    """(variant, target) jobs for the CLI's --variant/--target filters; unknown names list valid ones."""
    for t in target_names or []:
        targets.get(t)
    every = {f"{v.shader}.{v.name}": v for s in shaders.values() for v in s.variants.values()}
    chosen: list[Variant]
    if variant_names:
        chosen = []
        for name in variant_names:
            # A shader's name alone is its default variant, as `lutao export` and `lutao cost` take it.
            hits = [v for k, v in every.items() if name in (k, v.name) or (name == v.shader and v.name == "default")]
            if not hits:
                raise LutaoError(f"unknown variant {name!r}; valid variants: {', '.join(sorted(every))}")
            chosen.extend(h for h in hits if h not in chosen)
    else:
        chosen = list(every.values())
    return [(v, t) for v in chosen for t in v.targets if not target_names or t in target_names]


DEFINE_RE = re.compile(r"^([A-Za-z_]\w*)=(.+)$")

# What a shader literal holds: glslang takes a decimal int of 32 bits (signed, or unsigned up to
# 2^32-1) and a float is binary32. Anything else passes lutao and fails in glslang ("'nan' : unknown
# variable", "numeric literal too big") or turns into inf in the program.
INT_RANGE = (-(2**31), 2**32 - 1)
FLOAT_MAX = 3.4028234663852886e38


def define_value_problem(v: object) -> str | None:
    """Why a define's value cannot be a shader literal (NaN, infinite, too big), else None."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    if isinstance(v, int):
        if not INT_RANGE[0] <= v <= INT_RANGE[1]:
            return (f"{v} does not fit a shader's 32-bit int ({INT_RANGE[0]} to {INT_RANGE[1]}); "
                    "give a smaller value, or a float such as 1.5e9")
        return None
    if math.isnan(v):
        return "NaN is not a number a shader literal can hold; give a finite value"
    if math.isinf(v) or abs(v) > FLOAT_MAX:
        what = "the value is infinite," if math.isinf(v) else f"{v!r} is"
        return (f"{what} beyond a shader's float (at most {FLOAT_MAX:.7g} in magnitude); "
                "give a finite value within that")
    return None


def check_define_values(defines: dict[str, object], where: str) -> None:
    """Every define value a shader literal can hold, else a LutaoError naming `where` and the define."""
    for k, v in defines.items():
        problem = define_value_problem(v)
        if problem:
            raise LutaoError(f"{where} sets {k} = {v!r}: {problem}")


def parse_define(text: str) -> tuple[str, int | float | bool | str]:
    """`K=V` of --define: V an int, a float, true/false, or a token glslang takes as it is."""
    m = DEFINE_RE.match(text.strip())
    if not m:
        raise LutaoError(f"--define {text!r}: give NAME=VALUE, e.g. --define SAMPLES=8 or --define EXPOSURE=1.5")
    k, v = m.group(1), m.group(2).strip()
    if v.lower() in ("true", "false"):
        return k, v.lower() == "true"
    if v.lower() in ("yes", "no", "on", "off"):
        # A token glslang would take as an undefined name, 0 in an #if: the shader built silently
        # without what was asked for.
        raise LutaoError(f"--define {text!r}: write {k}=true or {k}=false (or 1/0); {v!r} reads as 0 in an #if")
    for cast in (int, float):
        try:
            value = cast(v)
        except ValueError:
            continue
        problem = define_value_problem(value)
        if problem:
            raise LutaoError(f"--define {text!r}: {problem}")
        return k, value
    if not re.fullmatch(r"[\w.+\-]+", v):
        raise LutaoError(f"--define {text!r}: the value must be a number, true/false or one token")
    return k, v


def parse_defines(texts: list[str]) -> dict[str, int | float | bool | str]:
    """Every --define, each name once: a name given twice would silently take the last value."""
    out: dict[str, int | float | bool | str] = {}
    for text in texts:
        k, v = parse_define(text)
        if k in out:
            raise LutaoError(f"--define {k} is given twice ({k}={out[k]} and {text}); give each name once")
        out[k] = v
    return out


def check_utf8_source(path: Path, where: str = "") -> None:
    """A UTF-16 or UTF-32 source (a byte-order mark, or NULs: Windows editors save "Unicode" so) is
    refused by name: glslang reads bytes and stops at '<bad token>' without naming the encoding."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return
    if head.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in head:
        raise LutaoError(f"{where}{path}: is saved as UTF-16 (or another encoding with NUL bytes); glslang reads "
                         "UTF-8 or ASCII: save it as UTF-8")


def stage_of(path: Path, entry: str, given: str | None) -> str:
    """The stage a --shader entry point is: as given, else what the file says of it (a function
    that writes SV_Position is a vertex stage: front.entry_points), else frag."""
    from .front import entry_points
    try:
        found = dict(entry_points(path.read_text(encoding="latin-1")))
    except OSError:
        return given or "frag"        # the build names the unreadable file
    if given and entry in found and found[entry] != given:
        what = "writes SV_Position and no SV_Target" if found[entry] == "vert" else "writes SV_Target"
        raise LutaoError(f"--stage {given}, but {entry} in {path} {what}: it is a {found[entry]} stage; "
                         f"give --stage {found[entry]} (or leave --stage out)")
    return given or found.get(entry, "frag")


def single_file(path: Path, entry: str, stage: str, defines: dict[str, object],
                target_names: list[str] | None, precision: str = "highp") -> dict[str, Shader]:
    """One HLSL file as a package of one shader with one variant: `lutao build --shader`."""
    from ..files import link_problem
    link = link_problem(path)
    if link:
        raise LutaoError(f"--shader {path}: is {link}; give the .hlsl file itself")
    if path.is_dir():
        raise LutaoError(f"--shader {path}: is a folder; give one .hlsl file (a folder with a lutao.toml is "
                         "built with --src)")
    if not path.is_file():
        raise LutaoError(f"--shader {path}: no such file")
    check_utf8_source(path, "--shader ")
    if stage not in ("frag", "vert"):
        raise LutaoError(f"--stage {stage!r}: give frag or vert")
    if not re.fullmatch(r"[A-Za-z_]\w*", entry):
        raise LutaoError(f"--entry {entry!r}: not an HLSL function name; give the shader's entry function "
                         "(without --entry: main)")
    names = tuple(target_names or targets.TARGETS)
    for t in names:
        targets.get(t)
    name = re.sub(r"\W", "_", path.stem)
    v = Variant(name, "default", dict(defines), names, doc=f"{path.name}, entry {entry}",  # type: ignore[arg-type]
                meta={"foreign": True, "entry": entry, "precision": precision}, root=path.parent)
    return {name: Shader(name, path.name, stage, {}, {"default": v}, path.parent, entry, True)}
