"""The reflection of an emitted program, as a user's manifest gives it: the declarations of the
generated text itself (reflect_text: the names a driver reports), with each uniform block's layout,
each matrix's upload order and each combined sampler's HLSL texture and sampler from SPIRV-Cross's
reflection of the module the text was translated from."""

from __future__ import annotations

from pathlib import Path

from .. import targets
from . import reflect_text
from .reflection import spirv_reflect
from .variants import Shader


def reflect(text: str, target: targets.Target, shader: Shader, spv: Path, what: str, front: Path | None = None) -> dict:
    """`front`: the front end's module, whose cbuffer arrays keep the element type the user sets
    (spirv.widen_uniform_arrays makes a WGSL module's float and 2-vector arrays 4-vectors)."""
    if target.lang.family == "wgsl":
        r = reflect_text.wgsl(text, shader.stage)
    else:
        r = reflect_text.glsl(text, shader.stage)
        r["entry_point"] = "main"     # GLSL's entry point is always main; HLSL's name is `hlsl_entry`
        r["incompatibilities"] = reflect_text.incompatibilities(target.language, r)
        _combined_origins(r["samplers"], module := spirv_reflect(spv, what))
        for b in r["uniform_blocks"]:
            _block_layout(b, module, target)
        _matrix_orders(r["uniforms"], module, target)
        return r
    module = spirv_reflect(spv, what)
    names = {b["name"] for b in r["bindings"]}
    for b in r["bindings"]:
        if b["kind"] == "uniform_buffer" and "members" in b:
            _block_layout(b, module, target)
            if front is not None and any(m.get("count") and m["type"].startswith("vec4") for m in b["members"]):
                _unwidened(b, spirv_reflect(front, what))
        if b["kind"] in ("texture", "sampler"):
            b["hlsl"] = hlsl_name(b["name"], names)
    return r


def matrix_order(target: targets.Target, row_major: bool) -> str:
    """How a target's code reads a matrix uniform, as what the uploaded columns are: `rows` (the
    HLSL matrix row after row) or `columns` (column after column). glslang makes each HLSL row a
    SPIR-V column and marks the member RowMajor (HLSL's default column_major packing), ColMajor
    under `row_major`. naga follows the decoration's memory order; SPIRV-Cross's ES 3.00 reads a
    struct member as the SPIR-V matrix itself, its ES 1.00 swaps the product for a RowMajor one
    (no transpose() there). Measured with a non-symmetric matrix: tests/test_hlsl_uniforms.py."""
    if target.translator == "spirv-cross" and target.lang.version == 300:
        return "rows"
    return "columns" if row_major else "rows"


def _matrix_orders(uniforms: list[dict], module: dict, target: targets.Target) -> None:
    """Each matrix uniform of a GL struct with the order its upload takes (matrix_order)."""
    members = {m["name"]: m for t in module.get("types", {}).values() for m in t.get("members", [])}
    for u in uniforms:
        leaf = u["member"].rsplit(".", 1)[-1]      # a struct's member: its own name in the module
        if u["type"].startswith("mat") and leaf in members:
            u["matrix_order"] = matrix_order(target, bool(members[leaf].get("row_major")))


def _flat(module: dict, type_id: str, prefix: str = "", base: int = 0) -> dict[str, dict]:
    """A block type's members by path (`key.colour` for a struct inside a cbuffer), each with its
    offset from the block's start; an array of structs stays one member."""
    out: dict[str, dict] = {}
    for m in module["types"][type_id].get("members", []):
        path, off = prefix + m["name"], base + m["offset"]
        inner = module["types"].get(m["type"], {})
        if inner.get("members") and not m.get("array"):
            out.update(_flat(module, m["type"], path + ".", off))
        else:
            out[path] = m | {"offset": off}
    return out


def _path(name: str, flat: dict[str, dict]) -> str | None:
    """The module path of a reflected member name: the name less any leading components the target
    adds (naga's GL `_group_0_binding_0_fs.`), and less the `_` naga appends to a name that ends in a
    digit (`Mix2` -> `Mix2_`, kept apart from its own numbered names)."""
    comps = name.split(".")
    for k in range(len(comps)):
        tail = comps[k:]
        for cand in (".".join(tail), ".".join(c[:-1] if c.endswith("_") else c for c in tail)):
            if cand in flat:
                return cand
    return None


def _block_layout(block: dict, module: dict, target: targets.Target) -> None:
    """Each member's byte offset (and an array's stride) and the block's size, from the emitted
    module's own layout (what the runtime's buffer must hold): the module's block whose members are
    these. The size is rounded up to 16: a WGSL uniform struct's size is a multiple of its alignment
    and GL's block data size a multiple of a vec4, which the SPIR-V block's end (28 for
    `float3 + float`) is not; wgpu refuses a binding smaller than the struct."""
    for ubo in module.get("ubos", []):
        flat = _flat(module, ubo["type"])
        paths = [_path(m["name"], flat) for m in block["members"]]
        if None in paths:
            continue
        block["size"] = -(-ubo["block_size"] // 16) * 16
        for m, path in zip(block["members"], paths, strict=True):
            src = flat[path]  # type: ignore[index]
            if path != m["name"].rsplit(".", 1)[-1]:
                m["member"] = path       # what a user sets: the HLSL name, a struct member by its path
            m["offset"] = src["offset"]
            if "array_stride" in src:
                m["stride"] = src["array_stride"]
            if "matrix_stride" in src:
                m["matrix_stride"] = src["matrix_stride"]
                m["matrix_order"] = matrix_order(target, bool(src.get("row_major")))
        return


_WGSL_SPELLING = {"float": "f32", "int": "i32", "uint": "u32", "vec2": "vec2<f32>", "ivec2": "vec2<i32>",
                  "uvec2": "vec2<u32>"}


def _unwidened(block: dict, front: dict) -> None:
    """A member the WGSL module reads as an array of 4-vectors that the HLSL declares as an array of
    floats or 2-vectors (spirv.widen_uniform_arrays) is set as the HLSL declares it: its element
    type, at the 16-byte stride both layouts give it (one element in each 16-byte register)."""
    declared = {p: m for u in front.get("ubos", []) for p, m in _flat(front, u["type"]).items()}
    for m in block["members"]:
        src = declared.get(m.get("member") or m["name"])
        if m.get("count") and src is not None and src.get("array") and src["type"] in _WGSL_SPELLING:
            m["type"] = _WGSL_SPELLING[src["type"]]


def hlsl_name(name: str, names: set[str]) -> str:
    """The HLSL name of a texture or sampler: lutao's naga path splits an HLSL `sampler2D X` (one
    combined image-sampler in SPIR-V) into X_image and X_sampler, and both are X."""
    for own, other in (("_image", "_sampler"), ("_sampler", "_image")):
        if name.endswith(own) and name[: -len(own)] + other in names:
            return name[: -len(own)]
    return name


def _combined_origins(samplers: list[dict], module: dict) -> None:
    """Which HLSL texture and sampler each GLSL sampler is: SPIRV-Cross names a combined pair
    `SPIRV_Cross_Combined<texture><sampler>`, from the module's separate images and samplers; naga
    names one by its texture's binding, `_group_<set>_binding_<binding>_<stage>` (its sampler is not
    in the name); a sampler2D declared as such keeps its own name for both."""
    images, smps = module.get("separate_images", []), module.get("separate_samplers", [])
    pairs: dict[str, tuple[str, str | None]] = {
        f"SPIRV_Cross_Combined{i['name']}{s['name']}": (i["name"], s["name"]) for i in images for s in smps}
    # Texture2D.Load has no sampler: SPIRV-Cross pairs the image with a dummy of its own.
    pairs.update({f"SPIRV_Cross_Combined{i['name']}SPIRV_Cross_DummySampler": (i["name"], None) for i in images})
    names = {i["name"] for i in images} | {s["name"] for s in smps}
    for i in images:
        for st in ("fs", "vs"):
            pairs[f"_group_{i.get('set', 0)}_binding_{i.get('binding', 0)}_{st}"] = (hlsl_name(i["name"], names), None)
    for smp in samplers:
        smp["texture"], smp["sampler"] = pairs.get(smp["name"], (smp["name"], smp["name"]))


def manifest_entry(job, text: str, spv: Path, checks: list, what: str, front: Path | None = None) -> dict:
    """A user's manifest entry for one emitted program: its reflection and what it was built from."""
    import hashlib

    from . import precision
    shader, v, target = job.shader, job.variant, targets.get(job.target)
    policy = v.meta.get("precision", "highp")
    refl = reflect(text, target, shader, spv, what, front) | {
        "file": Path(job.rel).name, "target": job.target, "language": target.language, "stage": shader.stage,
        "hlsl_entry": shader.entry, "source": shader.source, "shader": shader.name, "variant": v.name,
        "defines": v.defines, "precision_policy": policy, "sha256": hashlib.sha256(text.encode()).hexdigest(),
        # What the translators lowered themselves (min16float, a default statement): the conformance
        # run fails any lowered declaration of the file beyond these (harness/toolchain/precision.py).
        "lowered_precision": precision.record(text, target.language, policy, shader.stage),
        "validated_by": sorted({c.validator for c in checks if not getattr(c, "skipped", None)})}
    if shader.stage == "frag":
        # A runtime gives it a depth attachment by this, not by reading the program (WebGPU needs one).
        refl["writes_depth"] = reflect_text.writes_depth(text)
    if "vertex" in v.meta:
        refl["vertex_shader"] = v.meta["vertex"]      # the pair it is drawn with (driver_check.pairs)
    return refl
