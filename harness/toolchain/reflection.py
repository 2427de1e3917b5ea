"""Plain data types for what a generated stage declares; shared by every back end and runner."""

from __future__ import annotations

import dataclasses
import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..errors import LutaoError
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


CATALOG = "lutao build"                                     # lutao's own catalog's manifests
USER_BUILDS = ("lutao build --shader", "lutao build --src")   # a user's shaders' manifests


class Unrepresentable(LutaoError):
    """An emitted stage that a StageReflection cannot hold (two uniform blocks, a storage buffer):
    its manifest reads, and the stage is listed with this reason (Manifest.refused)."""


def _uniform(m: dict, member: str, offset: int | None) -> Uniform:
    return Uniform(m["name"], member, m["type"], offset, m.get("count"), m.get("stride"),
                   m.get("matrix_order"), m.get("matrix_stride"))


def _interfaces(entries: list[dict]) -> list[Interface]:
    return [Interface(i["name"], i.get("location") or 0, i["type"]) for i in entries]


def from_emitted(st: dict) -> StageReflection:
    """A user's manifest entry (toolchain/reflect_emitted.py: the emitted program's own reflection)
    as the StageReflection every runner takes. GL: one uniform block (its layout, bound by the
    runner at the point of its stage: fragment 0, vertex 1; GL text names no binding) or loose
    struct members; a texture per combined sampler, at the unit of its order. WGSL: group 0's
    textures at their bindings, one uniform buffer, the separate samplers by HLSL name in
    meta["samplers"] (which texture a sampler serves is not in the bindings)."""
    from ..languages import get
    stage = st["stage"]
    struct = None
    meta: dict[str, object] = {"entry": st["entry_point"]}
    if get(st["language"]).family == "wgsl":
        binds = st.get("bindings", [])
        ubo = [b for b in binds if b["kind"] == "uniform_buffer"]
        other = [b["name"] for b in binds if b["kind"] not in ("texture", "sampler", "uniform_buffer")]
        if other or len(ubo) > 1:
            raise Unrepresentable(f"it binds {', '.join(other) or 'two uniform buffers'}; one uniform buffer, "
                                  "textures and samplers are what lutao's runners bind")
        tex = [b for b in binds if b["kind"] == "texture"]
        textures = [Texture(b["name"], b.get("hlsl", b["name"]), b["binding"], None, b["group"], {}) for b in tex]
        meta["samplers"] = {b.get("hlsl", b["name"]): b["binding"] for b in binds if b["kind"] == "sampler"}
        uniforms = [_uniform(m, m.get("member") or m["name"], m["offset"]) for b in ubo for m in b["members"]]
        block, binding, size = (ubo[0]["name"], ubo[0]["binding"], ubo[0]["size"]) if ubo else (None, None, None)
    else:
        blocks = st.get("uniform_blocks", [])
        if len(blocks) > 1:
            raise Unrepresentable(f"{len(blocks)} uniform blocks (cbuffers); lutao's runners set one")
        textures = [Texture(s["name"], s["texture"], unit, None, None, {}) for unit, s in enumerate(st.get("samplers", []))]
        if blocks:
            b = blocks[0]
            uniforms = [_uniform(m, m.get("member") or m["name"].rsplit(".", 1)[-1], m["offset"]) for m in b["members"]]
            block, binding, size = b["block"], 0 if stage == "frag" else 1, b["size"]
        else:
            loose = st.get("uniforms", [])
            uniforms = [Uniform(u["name"], u["member"], u["type"], None, u.get("count"), None, u.get("matrix_order"))
                        for u in loose]
            block, binding, size = None, None, None
            # The struct every loose uniform is a member of (SPIRV-Cross's `uniform _Global _Globals;`).
            instances = {u.get("instance") for u in loose}
            struct = instances.pop() if len(instances) == 1 else None
    return StageReflection(st["file"], st["shader"], st["variant"], st["target"], stage, dict(st["defines"]),
                           bool(st.get("fp16emu", False)), block, binding, size, struct, uniforms, textures,
                           _interfaces(st["inputs"]), _interfaces(st["outputs"]), meta, st.get("sha256", ""))


def glsl_spelling(type_: str) -> str:
    """A type as GLSL (and SPIRV-Cross's reflection of a module) spells it: WGSL's f32 -> float,
    vec4<f32> or vec4f -> vec4, vec2<i32> -> ivec2, mat4x4<f32> -> mat4; a GLSL type as it is."""
    scalar = {"f32": "float", "i32": "int", "u32": "uint"}
    if type_ in scalar:
        return scalar[type_]
    m = re.fullmatch(r"vec([234])(?:<(f32|i32|u32|bool)>|([fiu]))", type_)
    if m:
        kind = m.group(2) or {"f": "f32", "i": "i32", "u": "u32"}[m.group(3)]
        return {"f32": "", "i32": "i", "u32": "u", "bool": "b"}[kind] + f"vec{m.group(1)}"
    m = re.fullmatch(r"mat([234])x([234])(?:<f32>|f)", type_)
    if m:
        return f"mat{m.group(1)}" if m.group(1) == m.group(2) else f"mat{m.group(1)}x{m.group(2)}"
    return type_


def catalog_stage(entry: dict, module: dict, textures: dict, variant_meta: dict, fp16emu: bool) -> StageReflection:
    """A stage of lutao's catalog: the emitted program's own reflection (`entry`, a user's manifest
    entry's reflection: from_emitted), with what the catalog adds on top -- each texture's sampler
    state (variants.toml, `textures`: HLSL name -> state), the variant's meta and emulation, and
    the numbering its contract publishes, from the SPIR-V module the program was translated from
    (`module`, spirv_reflect): GL textures at units in the module's binding order, the module's
    binding of a GL uniform block, a split sampler's set and sampler binding (a WGSL texture's
    sampler: the one of its HLSL name), the uniform buffer by the module's name, and every type
    spelt as GLSL spells it (one spelling for the contract's readers in every language)."""
    st = from_emitted(entry)
    wgsl = "bindings" in entry
    combined = {t["name"]: t for t in module.get("textures", [])}
    split = {i["name"].removesuffix("_image"): i for i in module.get("separate_images", [])}
    smp = {s["name"].removesuffix("_sampler"): s["binding"] for s in module.get("separate_samplers", [])}
    samplers = dict(st.meta.get("samplers", {}))  # type: ignore[call-overload]
    tex: list[tuple[int, Texture]] = []
    for t in st.textures:
        state = dict(textures[t.hlsl_name].as_dict()) if t.hlsl_name in textures else {}
        if wgsl:
            tex.append((t.unit, dataclasses.replace(t, sampler_binding=samplers.get(t.hlsl_name), state=state)))
            continue
        img = split.get(t.hlsl_name)
        tex.append(((img or combined.get(t.hlsl_name) or {}).get("binding", 0), dataclasses.replace(
            t, group=img.get("set", 0) if img else None, sampler_binding=smp.get(t.hlsl_name) if img else None,
            state=state)))
    # In the module's binding order; a GL texture's unit is its place in it (WGSL's is its binding).
    ordered = [t for _, t in sorted(tex, key=lambda x: x[0])]
    if not wgsl:
        ordered = [dataclasses.replace(t, unit=unit) for unit, t in enumerate(ordered)]
    ubo = module.get("ubos", [])
    block, binding = st.uniform_block, st.uniform_block_binding
    if ubo and block is not None:
        block, binding = (ubo[0]["name"], binding) if wgsl else (block, ubo[0]["binding"])
    return dataclasses.replace(
        st, uniform_block=block, uniform_block_binding=binding, fp16emu=fp16emu, meta=dict(variant_meta),
        uniforms=[dataclasses.replace(u, type=glsl_spelling(u.type)) for u in st.uniforms], textures=ordered)


@dataclass
class Manifest:
    """One manifest.json, either form: every stage as a StageReflection (`stages`), the entries as
    written (`entries`: a user's emitted reflection, for what only it says -- samplers by texture,
    flat varyings, precision records), and the stages a StageReflection cannot hold (`refused`)."""
    path: Path
    generator: str
    data: dict
    stages: dict[str, StageReflection]
    refused: dict[str, str] = field(default_factory=dict)

    @property
    def user(self) -> bool:
        """A build of the user's own shaders (`lutao build --shader/--src`), not lutao's catalog."""
        return self.generator in USER_BUILDS

    @property
    def entries(self) -> dict[str, dict]:
        return self.data["stages"]


def read_manifest(path: Path) -> Manifest:
    """The one reader of manifest files: lutao's catalog (StageReflection as written) or a user's
    build (each emitted entry converted by from_emitted). A malformed file or entry is one
    LutaoError naming the file (and the stage)."""
    from ..files import read_json
    fix = "rebuild it with `lutao build` (with --out for a build folder)"
    data = read_json(path, fix)
    if not isinstance(data, dict):
        raise LutaoError(f"{path}: not a lutao manifest (a {type(data).__name__}, not a table); {fix}")
    # Anything but a user's build is read in the catalog's form (a manifest from before `generator`).
    made_by = data.get("generator") if data.get("generator") in USER_BUILDS else CATALOG
    stages = data.get("stages")
    if not isinstance(stages, dict):
        raise LutaoError(f"{path}: not a lutao manifest (its `stages` is not a table); {fix}")
    out, refused = {}, {}
    for name, st in stages.items():
        try:
            if not isinstance(st, dict):
                raise TypeError(f"a {type(st).__name__}, not a table")
            out[name] = from_emitted(st) if made_by in USER_BUILDS else StageReflection.from_json(st)
        except Unrepresentable as e:
            refused[name] = str(e)
        except (KeyError, TypeError, AttributeError, ValueError) as e:
            what = f"missing {e}" if isinstance(e, KeyError) else f"{type(e).__name__}: {e}"
            raise LutaoError(f"{path}: stage {name} is not a `{made_by}` manifest entry ({what}); {fix}") from None
    return Manifest(path, made_by, data, out, refused)


def load_manifest(path: Path) -> dict[str, StageReflection]:
    """Every stage of a manifest of either form as a StageReflection (read_manifest)."""
    return read_manifest(path).stages
