"""A manifest checked against the drivers: each GL program linked on the machine's GL (llvmpipe here)
and its active uniforms and samplers compared with the manifest's names; each WGSL program's bind
group layout made from the manifest and a render pipeline built with it on wgpu (lavapipe here). A
name the driver reports that the manifest lacks, or a binding the pipeline refuses, is a mismatch."""

from __future__ import annotations

import re
from pathlib import Path

from .. import languages, targets
from ..errors import LutaoError
from . import reflect_text


class NotRunnable(Exception):
    """A program this machine's driver cannot run for a reason the manifest states."""


# Each varying is fed from the vertex attribute, not a constant: a driver that links the stages
# propagates a constant varying into the fragment stage (Mesa does), folding away the uniforms it
# multiplies, and then reports them inactive: the check would see nothing.
_FED = {"float": "lutao_pos.x", "vec2": "lutao_pos", "vec3": "vec3(lutao_pos, 1.0)", "vec4": "vec4(lutao_pos, 0.5, 1.0)",
        "int": "int(lutao_pos.x)", "ivec2": "ivec2(lutao_pos)", "ivec3": "ivec3(lutao_pos, 1.0)",
        "ivec4": "ivec4(lutao_pos, 1.0, 1.0)", "uint": "uint(lutao_pos.x + 1.0)", "uvec2": "uvec2(lutao_pos + 1.0)",
        "uvec3": "uvec3(lutao_pos + 1.0, 1.0)", "uvec4": "uvec4(lutao_pos + 1.0, 1.0, 1.0)", "bool": "lutao_pos.x > 0.0"}


def _dims(i: dict) -> str:
    return f"[{i['count']}]" if i.get("count") else ""


def _vertex_glsl(refl: dict, language: str) -> str:
    """A vertex stage that feeds the fragment stage's inputs, by name (they link by name)."""
    ins = refl["inputs"]
    if languages.get(language).version == 100:
        decl = "".join(f"varying highp {i['type']} {i['name']};\n" for i in ins)
        body = "".join(f"  {i['name']} = {_FED.get(i['type'], 'lutao_pos.x')};\n" for i in ins)
        return f"#version 100\nattribute vec2 lutao_pos;\n{decl}void main() {{\n{body}  gl_Position = vec4(lutao_pos, 0.0, 1.0);\n}}\n"
    def one(i: dict) -> str:
        loc = f"layout(location = {i['location']}) " if i["location"] is not None else ""
        flat = "flat " if i.get("flat") or i["type"].startswith(("int", "ivec", "uint", "uvec")) else ""
        return f"{loc}{flat}out highp {i['type']} {i['name']}{_dims(i)};\n"

    def fill(i: dict) -> str:
        fed = _FED.get(i["type"], "lutao_pos.x")
        return "".join(f"  {i['name']}[{k}] = {fed};\n" for k in range(i["count"])) if i.get("count") \
            else f"  {i['name']} = {fed};\n"
    decl = "".join(one(i) for i in ins)
    body = "".join(fill(i) for i in ins)
    return f"#version 300 es\nin vec2 lutao_pos;\n{decl}void main() {{\n{body}  gl_Position = vec4(lutao_pos, 0.0, 1.0);\n}}\n"


def check_gl(frag_text: str, refl: dict, where: str) -> list[str]:
    """Mismatches between the driver's active uniforms of the linked program and the manifest."""
    import moderngl

    from ..runners import gl
    ctx = gl.context()
    lacking = [e["name"] for e in refl.get("extensions", []) if e["behaviour"] == "require" and e["name"] not in ctx.extensions]
    if lacking:
        # Not a mismatch: the program needs what this GL lacks, as the manifest's incompatibilities say.
        raise NotRunnable(f"{where}: not linked here: it requires {', '.join(lacking)}, which this GL lacks")
    try:
        prog = ctx.program(vertex_shader=_vertex_glsl(refl, refl["language"]), fragment_shader=frag_text)
    except moderngl.Error as e:
        return [f"{where}: the GL driver does not link it: {str(e).splitlines()[0]}"]
    declared = {u["name"] for u in refl["uniforms"]} | {s["name"] for s in refl["samplers"]}
    for b in refl.get("uniform_blocks", []):
        declared |= {m["name"] for m in b["members"]} | {b["block"]}
    active = {name for name in prog if not isinstance(prog[name], moderngl.Attribute)}
    missing = sorted(n for n in active if n not in declared and n.split("[")[0] not in declared)
    prog.release()
    return [f"{where}: the driver reports {n}, which the manifest does not name" for n in missing]


_VS_WGSL = "struct O {{ @builtin(position) p: vec4<f32>, {outs} }};\n@vertex fn vs(@builtin(vertex_index) i: u32) -> O {{\n  var o: O;\n  o.p = vec4<f32>(0.0, 0.0, 0.0, 1.0);\n  return o;\n}}\n"


def texture_layout(typ: str) -> dict:
    """A bind group layout's texture entry from the WGSL type: its sample type and dimension."""
    dim = next((d for d in ("2d_array", "cube_array", "cube", "3d", "1d") if f"_{d}" in typ), "2d")
    if "depth" in typ:
        sample = "depth"
    else:
        sample = "sint" if "<i32>" in typ else "uint" if "<u32>" in typ else "float"
    return {"sample_type": sample, "view_dimension": dim.replace("_", "-"), "multisampled": "multisampled" in typ}


def _layout_entry(b: dict) -> dict | None:
    """A bind group layout entry for one manifest binding (None for a kind lutao does not check)."""
    import wgpu
    e: dict = {"binding": b["binding"], "visibility": wgpu.ShaderStage.FRAGMENT}
    typ = b.get("type", "")
    if b["kind"] == "texture":
        e["texture"] = texture_layout(typ)
    elif b["kind"] == "sampler":
        e["sampler"] = {"type": "comparison" if typ == "sampler_comparison" else "filtering"}
    elif b["kind"] == "uniform_buffer":
        e["buffer"] = {"type": wgpu.BufferBindingType.uniform}
    elif b["kind"] == "storage_buffer":
        e["buffer"] = {"type": wgpu.BufferBindingType.storage if b.get("access") == "read_write"
                       else wgpu.BufferBindingType.read_only_storage}
    elif b["kind"] == "storage_texture":
        m = re.fullmatch(r"texture_storage_(\w+)<(\w+),\s*(\w+)>", typ)
        if m is None:
            return None
        access = {"read": "read-only", "write": "write-only", "read_write": "read-write"}.get(m.group(3), m.group(3))
        e["storage_texture"] = {"access": access, "format": m.group(2),
                                "view_dimension": m.group(1).replace("_", "-")}
    else:
        return None
    return e


# A colour target format for each WGSL output type: WebGPU takes an output into a format of no more
# channels than it has, of its own kind (an i32 SV_Target into r32sint, a float2 into rg32float).
_OUT_FORMATS = {"f32": "r32float", "vec2<f32>": "rg32float", "vec3<f32>": "rg32float", "vec4<f32>": "rgba8unorm",
                "i32": "r32sint", "vec2<i32>": "rg32sint", "vec3<i32>": "rg32sint", "vec4<i32>": "rgba32sint",
                "u32": "r32uint", "vec2<u32>": "rg32uint", "vec3<u32>": "rg32uint", "vec4<u32>": "rgba32uint"}


def colour_targets(outputs: list[dict]) -> list[dict | None]:
    """The pipeline's colour targets, one per output location (a gap: none), each in a format the
    output's type can be written to."""
    located = {o["location"]: o for o in outputs if o.get("location") is not None}
    if not located:
        return [{"format": "rgba8unorm"}]
    return [{"format": _OUT_FORMATS.get(located[k]["type"], "rgba8unorm")} if k in located else None
            for k in range(max(located) + 1)]


def check_wgsl(text: str, refl: dict, where: str) -> list[str]:
    """The manifest's bindings as a bind group layout; a pipeline wgpu accepts with it, or why not."""
    import wgpu

    from ..runners import wgpu_runner
    _, dev = wgpu_runner.device()
    groups: dict[int, list[dict]] = {}
    for b in refl["bindings"]:
        e = _layout_entry(b)
        if e is None:
            return [f"{where}: binding {b['name']} ({b['kind']}) is not checked here"]
        groups.setdefault(b["group"], []).append(e)
    outs = ", ".join(f"@location({i['location']}){' @interpolate(flat)' if i.get('flat') else ''} v{i['location']}: "
                     f"{i['type']}" for i in refl["inputs"])
    try:
        # Every group up to the last the program binds (an empty layout for a gap, as wgpu requires).
        layout = dev.create_pipeline_layout(bind_group_layouts=[
            dev.create_bind_group_layout(entries=groups.get(g, [])) for g in range(max(groups, default=-1) + 1)])
        fs = dev.create_shader_module(code=text)
        vs = dev.create_shader_module(code=_VS_WGSL.format(outs=outs + ("," if outs else "")))
        # A program that writes SV_Depth (frag_depth) needs a depth attachment to be a pipeline at all.
        depth = ({"format": wgpu.TextureFormat.depth32float, "depth_write_enabled": True,
                  "depth_compare": wgpu.CompareFunction.always} if reflect_text.writes_depth(text) else None)
        dev.create_render_pipeline(layout=layout, vertex={"module": vs, "entry_point": "vs"},
                                   fragment={"module": fs, "entry_point": refl["entry_point"],
                                             "targets": colour_targets(refl.get("outputs", []))},
                                   primitive={"topology": wgpu.PrimitiveTopology.triangle_list}, depth_stencil=depth)
    except Exception as e:
        return [f"{where}: wgpu refuses the manifest's bind group layout: {wgpu_runner.gpu_reason(e)[:300]}"]
    return []


def _manifests(root: Path, catalog: bool | None = None):
    """(folder, manifest) of a build folder; `catalog`: only lutao's catalog form (True) or only a
    user's (False)."""
    import json
    for folder in ("glsl_es", "wgsl"):
        mp = root / folder / "manifest.json"
        if mp.is_file():
            m = json.loads(mp.read_text())
            if catalog is None or (m.get("generator") == "lutao build") == catalog:
                yield folder, m


def _fragment_stages(root: Path, only: set[str] | None = None):
    """(manifest entry, program text, its path, whether in lutao's catalog form) of every fragment
    stage of a build folder's manifests (`only`: those files, as folder/name)."""
    for folder, m in _manifests(root):
        for name, st in m["stages"].items():
            if st["stage"] == "frag" and (only is None or f"{folder}/{name}" in only):
                yield st, (root / folder / name).read_text(), str(root / folder / name), m.get("generator") == "lutao build"


def _on_driver(text: str, refl: dict, where: str, notes: list[str]) -> list[str]:
    """One program against its driver; a program the driver cannot run for a reason the manifest
    lists goes to `notes`, not to the mismatches."""
    try:
        wgsl = languages.get(refl["language"]).family == "wgsl"
        return check_wgsl(text, refl, where) if wgsl else check_gl(text, refl, where)
    except NotRunnable as e:
        notes.append(str(e))
        return []


def check(root: Path, notes: list[str] | None = None, only: set[str] | None = None) -> list[str]:
    """Every fragment stage of a build folder, whichever way it was built (`only`: those files, as
    folder/name), against its program's text and the drivers here, and every vertex + fragment pair
    linked. A user's stage is the emitted program's own reflection; a stage of lutao's catalog (its
    conventions) is first compared with the text, then put in that form, so that one check serves
    both. A program the driver cannot run for a reason the manifest lists goes to `notes`."""
    notes = [] if notes is None else notes
    problems = []
    for st, text, where, catalog in _fragment_stages(root, only):
        if catalog:
            problems += convention_vs_text(st, text, where)
            st = _as_text_reflection(st, text)
        problems += _on_driver(text, st, where, notes)
    return problems + [p for vs, fs in pairs(root) for p in check_pair(vs, fs, notes)]


def pairs(root: Path) -> list[tuple[dict, dict]]:
    """(vertex, fragment) manifest entries that are one program: the same HLSL source, variant and
    target (a VSMain/PSMain pair of one file, as engines write them), each with its `path`."""
    out = []
    # lutao's catalog pairs its stages by its contract's programs, not by source (contract.py).
    for folder, m in _manifests(root, catalog=False):
        stages = m["stages"]
        for vname, vs in stages.items():
            for fname, fs in stages.items():
                if vs["stage"] == "vert" and fs["stage"] == "frag" and pair_of(fs, stages) == vname:
                    out.append((vs | {"path": str(root / folder / vname)}, fs | {"path": str(root / folder / fname)}))
    return out


def pair_of(fs: dict, stages: dict) -> str | None:
    """The manifest name of the vertex stage a fragment stage is one program with: the one its package
    names (`vertex`, same target; its variant of the same name, else its default), else the vertex
    stage of the same HLSL source and target (a VSMain/PSMain file), of the same variant, else its default."""
    verts = {n: v for n, v in stages.items() if v["stage"] == "vert" and v["target"] == fs["target"]}
    if fs.get("vertex_shader"):
        named = {v["variant"]: n for n, v in verts.items() if v["shader"] == fs["vertex_shader"]}
        return named.get(fs["variant"]) or named.get("default")
    same = {v["variant"]: n for n, v in verts.items() if v.get("source") is not None and v.get("source") == fs.get("source")}
    # A fragment variant the vertex stage does not have is drawn with its default (`hot` of a
    # PSMain whose VSMain has only `default`), never silently with lutao's full-screen stage.
    return same.get(fs["variant"]) or same.get("default")


WGSL_FORMATS = {"f32": "float32", "vec2<f32>": "float32x2", "vec3<f32>": "float32x3", "vec4<f32>": "float32x4",
                "i32": "sint32", "vec2<i32>": "sint32x2", "vec3<i32>": "sint32x3", "vec4<i32>": "sint32x4",
                "u32": "uint32", "vec2<u32>": "uint32x2", "vec3<u32>": "uint32x3", "vec4<u32>": "uint32x4"}


def check_pair(vs: dict, fs: dict, notes: list[str]) -> list[str]:
    """A vertex and a fragment program linked as one: GL links them (varyings by name), wgpu makes
    a pipeline of them (varyings by location, one bind group layout for both)."""
    where = f"{vs['path']} + {Path(fs['path']).name}"
    vtext, ftext = Path(vs["path"]).read_text(), Path(fs["path"]).read_text()
    try:
        if languages.get(vs["language"]).family == "glsl":
            import moderngl

            from ..runners import gl
            ctx = gl.context()
            try:
                ctx.program(vertex_shader=vtext, fragment_shader=ftext).release()
            except moderngl.Error as e:
                msg = " ".join(ln.strip() for ln in str(e).splitlines() if "error" in ln.lower())[:400]
                return [f"{where}: the vertex and fragment stages do not link: {msg or str(e).splitlines()[0]}"]
            return []
        import wgpu

        from ..runners import wgpu_runner
        _, dev = wgpu_runner.device()
        attrs = [{"format": WGSL_FORMATS.get(i["type"], "float32x4"), "offset": 0, "shader_location": i["location"]}
                 for i in vs.get("inputs", [])]
        buffers = [{"array_stride": 16, "attributes": [a]} for a in attrs]
        dev.create_render_pipeline(
            layout="auto", vertex={"module": dev.create_shader_module(code=vtext), "entry_point": vs["entry_point"],
                                   "buffers": buffers},
            fragment={"module": dev.create_shader_module(code=ftext), "entry_point": fs["entry_point"],
                      "targets": [{"format": wgpu.TextureFormat.rgba8unorm}]},
            primitive={"topology": wgpu.PrimitiveTopology.triangle_list})
        return []
    except NotRunnable as e:
        notes.append(str(e))
        return []
    except Exception as e:
        if type(e).__name__ in ("RendererUnavailable", "ToolMissing"):
            raise
        from ..runners.wgpu_runner import gpu_reason
        return [f"{where}: wgpu makes no pipeline of the two stages: {gpu_reason(e)}"]


def require_clean(out: Path) -> None:
    problems = check(out)
    if problems:
        raise LutaoError("the manifest disagrees with the drivers:\n" + "\n".join(problems))


def _as_text_reflection(st: dict, text: str) -> dict:
    """A stage of lutao's own manifest (its conventions: StageReflection) in the form the program's
    own text gives (reflect_text.py), for the same driver checks as a user's program."""
    from . import reflect_text
    if targets.get(st["target"]).lang.family == "wgsl":
        b = [{"group": t["group"] or 0, "binding": t["unit"], "name": t["name"], "kind": "texture"} for t in st["textures"]]
        b += [{"group": t["group"] or 0, "binding": t["sampler_binding"], "name": t["name"] + ":sampler", "kind": "sampler"}
              for t in st["textures"] if t["sampler_binding"] is not None]
        if st["uniform_block"] is not None:
            b.append({"group": 0, "binding": st["uniform_block_binding"], "name": st["uniform_block"], "kind": "uniform_buffer"})
        return {"language": "wgsl", "bindings": b, "inputs": st["inputs"], "entry_point": "main"}
    own = reflect_text.glsl(text)
    blocks = ([{"block": st["uniform_block"], "members": [{"name": u["name"]} for u in st["uniforms"]]}]
              if st["uniform_block"] else [])
    return {"language": targets.get(st["target"]).language, "uniforms": [] if blocks else [{"name": u["name"]} for u in st["uniforms"]],
            "uniform_blocks": blocks, "samplers": [{"name": t["name"]} for t in st["textures"]],
            "inputs": [{"name": i["name"], "type": i["type"], "location": None}   # GL links by name
                       for i in st["inputs"]], "extensions": own["extensions"]}


def convention_vs_text(st: dict, text: str, where: str) -> list[str]:
    """lutao's manifest names (written by its conventions) against what the generated program
    itself declares: every uniform, sampler or texture binding and interface variable."""
    from . import reflect_text
    out = []
    if targets.get(st["target"]).lang.family == "wgsl":
        own = reflect_text.wgsl(text, "frag")
        said = {(t["name"], t["unit"]) for t in st["textures"]}
        has = {(b["name"], b["binding"]) for b in own["bindings"] if b["kind"] == "texture"}
        smp = {t["sampler_binding"] for t in st["textures"]} - {None}
        has_smp = {b["binding"] for b in own["bindings"] if b["kind"] == "sampler"}
        ubo = {st["uniform_block_binding"]} - {None}
        has_ubo = {b["binding"] for b in own["bindings"] if b["kind"] == "uniform_buffer"}
        # The uniform buffer's members by the names the program's struct gives them.
        said_m = {u["member"] for u in st["uniforms"]}
        has_m = {m["name"] for b in own["bindings"] if b["kind"] == "uniform_buffer" for m in b.get("members", [])}
        for what, a, b in (("textures", said, has), ("sampler bindings", smp, has_smp), ("uniform buffer", ubo, has_ubo),
                           ("uniform members", said_m, has_m)):
            if a != b:
                out.append(f"{where}: the manifest's {what} {sorted(a)} are not the program's {sorted(b)}")
        ins = {(i["name"], i["location"]) for i in st["inputs"]}
        has_in = {(i["name"], i["location"]) for i in own["inputs"]}
    else:
        own = reflect_text.glsl(text)
        names = {u["name"] for u in own["uniforms"]} | {m["name"] for b in own["uniform_blocks"] for m in b["members"]}
        said = {u["name"] for u in st["uniforms"]}
        if said != names:
            out.append(f"{where}: the manifest's uniforms {sorted(said ^ names)} differ from the program's")
        smp = {t["name"] for t in st["textures"]}
        has = {s["name"] for s in own["samplers"]}
        if smp != has:
            out.append(f"{where}: the manifest's samplers {sorted(smp)} are not the program's {sorted(has)}")
        ins = {i["name"] for i in st["inputs"]}
        has_in = {i["name"] for i in own["inputs"]}
    if ins != has_in:
        out.append(f"{where}: the manifest's inputs {sorted(ins)} are not the program's {sorted(has_in)}")
    return out
