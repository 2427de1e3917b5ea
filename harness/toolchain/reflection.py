"""Plain data types for what a generated stage declares; shared by every back end and runner."""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .proc import run


@dataclass
class Uniform:
    name: str            # the name the target's code uses: `_Globals._SampleRange`, `_SampleRange`
    member: str          # the HLSL name
    type: str
    offset: int | None   # byte offset in the std140/uniform block (WGSL, UBO targets); None in a struct
    count: int | None = None     # an array's element count (`float4 _Offsets[4]`: 4, of type vec4)
    stride: int | None = None    # an array's element stride in the block (16 for every HLSL cbuffer array)
    matrix_order: str | None = None    # a matrix's upload: its columns are the HLSL `rows` or `columns`
    matrix_stride: int | None = None   # bytes from one uploaded column to the next, in a block

    @property
    def values(self) -> int | None:
        """How many numbers set it: components x elements (None for a type lutao does not set)."""
        n = components(self.type)
        return None if n is None else n * (self.count or 1)


def components(type_: str) -> int | None:
    """How many values a uniform of this GLSL or WGSL type takes (None: not a scalar, vector or matrix)."""
    shape = matrix_shape(type_)
    if shape:
        return shape[0] * shape[1]
    m = re.fullmatch(r"(?:float|int|uint|bool|f32|i32|u32)|(?:[iub]?vec([234]))|vec([234])(?:<\w+>|[fiu])", type_)
    if not m:
        return None
    return int(m.group(1) or m.group(2) or 1)


def matrix_columns(type_: str, order: str | None, values: list[float]) -> list[list[float]]:
    """The columns to upload for a matrix uniform given as HLSL writes it, row after row (the order
    of HLSL's float3x3(...) constructor): the HLSL rows themselves, or its columns, as the target's
    code reads them (manifest `matrix_order`)."""
    from ..errors import LutaoError
    cols, rows = matrix_shape(type_) or (0, 0)
    if len(values) != cols * rows:
        raise LutaoError(f"a {type_} takes {cols * rows} values, row after row as HLSL writes it; got {len(values)}")
    h = [list(values[i * rows:(i + 1) * rows]) for i in range(cols)]     # HLSL rows
    if order == "columns":
        if cols != rows:
            raise LutaoError(f"a non-square {type_} read by columns is not supported yet; use row_major or a square matrix")
        return [[h[r][c] for r in range(cols)] for c in range(rows)]
    return h


def matrix_shape(type_: str) -> tuple[int, int] | None:
    """(columns, rows) of a GLSL `mat3`/`mat3x4` or WGSL `mat3x4<f32>`/`mat3x4f` (GLSL and WGSL
    both write columns first); None for anything else. An HLSL floatRxC arrives as matRxC: the
    front end makes each HLSL row a column."""
    m = re.fullmatch(r"mat([234])(?:x([234]))?(?:<f32>|f)?", type_)
    if not m:
        return None
    return int(m.group(1)), int(m.group(2) or m.group(1))


@dataclass
class Texture:
    name: str            # the sampler (GL) or texture (WGSL) name in the target's code
    hlsl_name: str
    unit: int            # GL texture unit to bind; WGSL texture binding
    sampler_binding: int | None
    group: int | None
    state: dict[str, object]   # filter, wrap, mips, colour space, format


@dataclass
class Interface:
    name: str
    location: int
    type: str


@dataclass
class StageReflection:
    file: str
    shader: str
    variant: str
    target: str
    stage: str
    defines: dict[str, int]
    fp16emu: bool
    uniform_block: str | None
    uniform_block_binding: int | None
    uniform_block_size: int | None
    # A plain struct uniform (`uniform _Global _Globals;`), set member by member by name (GL targets).
    uniform_struct: str | None = None
    uniforms: list[Uniform] = field(default_factory=list)
    textures: list[Texture] = field(default_factory=list)
    inputs: list[Interface] = field(default_factory=list)
    outputs: list[Interface] = field(default_factory=list)
    meta: dict[str, object] = field(default_factory=dict)
    sha256: str = ""

    def to_json(self) -> dict[str, object]:
        # Which validators ran depends on the machine (tint is optional), so it is not part of the
        # committed manifest; `lutao build` reports it. A uniform's array fields appear only on
        # arrays, so that a manifest without arrays is what it was before they were reflected.
        d = asdict(self)
        d["uniforms"] = [{k: v for k, v in u.items()
                          if v is not None or k not in ("count", "stride", "matrix_order", "matrix_stride")}
                         for u in d["uniforms"]]
        return d

    @classmethod
    def from_json(cls, d: dict[str, object]) -> StageReflection:
        d = dict(d)
        d["uniforms"] = [Uniform(**u) for u in d.get("uniforms", [])]  # type: ignore[union-attr]
        d["textures"] = [Texture(**t) for t in d.get("textures", [])]  # type: ignore[union-attr]
        d["inputs"] = [Interface(**i) for i in d.get("inputs", [])]  # type: ignore[union-attr]
        d["outputs"] = [Interface(**i) for i in d.get("outputs", [])]  # type: ignore[union-attr]
        return cls(**d)  # type: ignore[arg-type]


def spirv_reflect(spv: Path, what: str) -> dict:
    """SPIRV-Cross's JSON reflection of a module: types, inputs, outputs, textures, ubos."""
    return json.loads(run("spirv-cross", [str(spv), "--reflect"], what=what).stdout)


def block_members(refl: dict) -> tuple[str | None, int | None, int | None, list[tuple[str, str, int]]]:
    ubos = refl.get("ubos", [])
    if not ubos:
        return None, None, None, []
    ubo = ubos[0]
    members = [(m["name"], m["type"], m["offset"]) for m in refl["types"][ubo["type"]]["members"]]
    return ubo["name"], ubo["binding"], ubo["block_size"], members


def load_manifest(path: Path) -> dict[str, StageReflection]:
    from ..errors import LutaoError
    from ..files import read_json
    fix = "rebuild it with `lutao build` (with --out for a build folder)"
    data = read_json(path, fix)
    made_by = data.get("generator") if isinstance(data, dict) else None
    if made_by in ("lutao build --shader", "lutao build --src"):
        # A user's build keeps the manifest shape the conformance run reads; the readers of lutao's
        # own catalog (run, cost, bench) need the catalog's (one shape for both is issue #30's).
        raise LutaoError(f"{path}: a `{made_by}` output (a user's shader); this command reads a build of lutao's "
                         "own catalog (`lutao build --out DIR`). Judge a user's build with "
                         f"`lutao matrix --programs {path.parent.parent}`")
    try:
        return {k: StageReflection.from_json(v) for k, v in data["stages"].items()}  # type: ignore[index]
    except (KeyError, TypeError, AttributeError, ValueError) as e:
        raise LutaoError(f"{path}: not a lutao manifest ({type(e).__name__}: {e}); {fix}") from None
