"""Reflection of a generated program read from the program itself -- the GLSL ES or WGSL that
SPIRV-Cross or naga wrote -- so that it names what a driver will report: every uniform under its
real name (struct instance and member), each sampler, texture and sampler binding, the interface
variables with their locations, and the extensions the code requires. Used for shaders of the
user's own (`lutao build --shader`), where lutao's naming conventions do not hold; checked against
the drivers by driver_check.py."""

from __future__ import annotations

import re

SCALARS = {"float", "int", "uint", "bool"}
def _precision(text: str) -> str:
    """A precision qualifier, or a macro the program itself defines as one (lutao's GLES2 guard
    `#define LUTAO_HIGHP highp`, any other program's own)."""
    macros = re.findall(r"^\s*#define\s+(\w+)\s+(?:lowp|mediump|highp)\s*$", text, re.M)
    return rf"(?:(?:{'|'.join(['lowp', 'mediump', 'highp', *dict.fromkeys(macros)])})\s+)?"


def _top_level(body: str, sep: str) -> list[str]:
    """`body` split at `sep` outside <...> (a WGSL `array<vec4<f32>, 3>` is one member)."""
    parts, depth, cur = [], 0, ""
    for ch in body:
        depth += (ch == "<") - (ch == ">")
        if ch == sep and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return [*parts, cur]


def _structs(text: str, wgsl: bool) -> dict[str, list[tuple[str, str, int | None]]]:
    """struct name -> [(member, element type, array count or None)] in declaration order."""
    prec = _precision(text)
    out = {}
    for name, body in re.findall(r"struct\s+(\w+)\s*\{(.*?)\}", text, re.S):
        members = []
        for line in _top_level(body, ";" if not wgsl else ","):
            line = line.strip()
            if not line:
                continue
            if wgsl:
                m = re.match(r"(?:@\w+\([^)]*\)\s*)*(\w+)\s*:\s*(.+)$", line)
                if m:
                    a = re.fullmatch(r"array<(.+),\s*(\d+)>", m.group(2).strip())
                    members.append((m.group(1), a.group(1).strip(), int(a.group(2))) if a
                                   else (m.group(1), m.group(2).strip(), None))
            else:
                m = re.match(rf"{prec}(\w+)\s+(\w+)(?:\[(\d+)\])?$", line)
                if m:
                    members.append((m.group(2), m.group(1), int(m.group(3)) if m.group(3) else None))
        out[name] = members
    return out


def _leaves(typ: str, structs: dict, prefix: str = "") -> list[tuple[str, str, int | None]]:
    """A struct's members as a GL driver reports them: a member that is itself a struct (an HLSL
    cbuffer holding a struct) by its members, `outer.inner`; an array of structs stays whole."""
    out = []
    for m, t, c in structs[typ]:
        if t in structs and not c:
            out += _leaves(t, structs, f"{prefix}{m}.")
        else:
            out.append((f"{prefix}{m}", t, c))
    return out


def _counted(entry: dict, count: int | None) -> dict:
    """An array member carries its element count; a GL driver names it without `[...]`."""
    return entry | {"count": count} if count else entry


def glsl(text: str, stage: str = "frag") -> dict:
    """GLSL ES 1.00/3.00 as SPIRV-Cross or naga writes it. In a vertex stage an ES 1.00 `varying`
    is an output (`attribute` the input); in a fragment stage it is an input."""
    structs = _structs(text, wgsl=False)
    prec = _precision(text)
    uniforms, samplers = [], []
    for typ, name, arr in re.findall(rf"^\s*(?:layout\([^)]*\)\s*)?uniform\s+{prec}(\w+)\s+(\w+)(?:\[(\d+)\])?\s*;", text, re.M):
        if typ.startswith(("sampler", "isampler", "usampler")):
            samplers.append({"name": name, "type": typ})
        elif typ in structs:
            uniforms += [_counted({"name": f"{name}.{m}", "member": m, "type": t, "struct": typ, "instance": name}, c)
                         for m, t, c in _leaves(typ, structs)]
        else:
            uniforms.append(_counted({"name": name, "member": name, "type": typ}, int(arr) if arr else None))
    blocks = []
    for block, body, inst in re.findall(r"uniform\s+(\w+)\s*\{(.*?)\}\s*(\w*)\s*;", text, re.S):
        members = []
        for t, n, c in re.findall(rf"{prec}(\w+)\s+(\w+)(?:\[(\d+)\])?\s*;", body):
            prefix = f"{inst}.{n}" if inst else n
            # A struct member of a block is reported member by member (block.struct.member).
            members += ([_counted({"name": f"{prefix}.{m}", "type": mt}, mc) for m, mt, mc in _leaves(t, structs)]
                        if t in structs else [_counted({"name": prefix, "type": t}, int(c) if c else None)])
        blocks.append({"block": block, "instance": inst or None, "members": members})
    inputs, outputs = [], []
    interp = r"((?:(?:smooth|flat|noperspective|centroid)\s+)*)"
    for loc, how, q, typ, name, count in re.findall(rf"^\s*(?:layout\(location\s*=\s*(\d+)\)\s*)?{interp}"
                                                    rf"(in|varying|attribute|out)\s+{prec}(\w+)\s+(\w+)\s*(?:\[(\d+)\])?\s*;",
                                                    text, re.M):
        # A flat (nointerpolation) varying links only to a flat one: the stage that feeds it says so too.
        entry = {"name": name, "type": typ, "location": int(loc) if loc else None} | ({"flat": True} if "flat" in how else {})
        if count:
            entry["count"] = int(count)     # an array varying (`in vec4 v[3]`), linked whole
        (outputs if q == "out" or (q == "varying" and stage == "vert") else inputs).append(entry)
    if "gl_FragData[0]" in text or "gl_FragColor" in text:
        outputs.append({"name": "gl_FragData[0]" if "gl_FragData[0]" in text else "gl_FragColor", "type": "vec4",
                        "location": 0})
    exts = [{"name": n, "behaviour": b} for n, b in re.findall(r"^\s*#extension\s+(\w+)\s*:\s*(\w+)", text, re.M)]
    return {"uniforms": uniforms, "uniform_blocks": blocks, "samplers": samplers, "inputs": inputs,
            "outputs": outputs, "extensions": exts}


def _wgsl_locations(params: str) -> list[dict]:
    """`@location(N) [@interpolate(flat)] name: type` entries, flat ones marked."""
    return [{"name": n, "location": int(loc), "type": t} | ({"flat": True} if how.startswith("flat") else {})
            for loc, how, n, t in re.findall(r"@location\((\d+)\)\s+(?:@interpolate\((\w+)[^)]*\)\s*)?(\w+)\s*:\s*([\w<>]+)",
                                             params)]


def writes_depth(text: str) -> bool:
    """Whether a fragment stage writes depth (HLSL SV_Depth: WGSL frag_depth, GLSL gl_FragDepth):
    WebGPU makes a pipeline of it only with a depth attachment (the manifest's `writes_depth`)."""
    return "@builtin(frag_depth)" in text or re.search(r"\bgl_FragDepth(EXT)?\b", text) is not None


def wgsl(text: str, stage: str) -> dict:
    """WGSL as naga writes it."""
    structs = _structs(text, wgsl=True)
    bindings = []
    for g, b, space, name, typ in re.findall(
            r"@group\((\d+)\)\s*@binding\((\d+)\)\s*var(<[\w, ]+>)?\s+(\w+)\s*:\s*([^;]+);", text):
        typ = typ.strip()
        kind = ("uniform_buffer" if space and "uniform" in space else "storage_buffer" if space and "storage" in space
                else "sampler" if typ.startswith("sampler") else "storage_texture" if typ.startswith("texture_storage")
                else "texture")
        entry = {"group": int(g), "binding": int(b), "name": name, "type": typ, "kind": kind}
        if kind == "storage_buffer":
            # var<storage> is read-only; var<storage, read_write> a buffer the shader writes.
            entry["access"] = "read_write" if "read_write" in space else "read"
        if kind == "uniform_buffer" and typ in structs:
            entry["members"] = [_counted({"name": m, "type": t}, c) for m, t, c in _leaves(typ, structs)]
        bindings.append(entry)
    attr = "fragment" if stage == "frag" else "vertex"
    m = re.search(rf"@{attr}\s*\n?\s*fn\s+(\w+)\s*\((.*?)\)\s*(->\s*([^{{]*))?\{{", text, re.S)
    entry_point, ins, outs = None, [], []
    if m:
        entry_point = m.group(1)
        ins = _wgsl_locations(m.group(2))
        for sname, body in re.findall(r"struct\s+(\w+)\s*\{(.*?)\}", text, re.S):
            if sname in m.group(2):
                ins += _wgsl_locations(body)
        ret = (m.group(4) or "").strip()
        rm = re.match(r"@location\((\d+)\)\s+([\w<>]+)", ret)
        if rm:
            outs.append({"name": "return", "location": int(rm.group(1)), "type": rm.group(2)})
        elif ret in structs:
            body = re.search(rf"struct\s+{re.escape(ret)}\s*\{{(.*?)\}}", text, re.S).group(1)  # type: ignore[union-attr]
            outs = [{"name": n, "location": int(loc), "type": t}
                    for loc, n, t in re.findall(r"@location\((\d+)\)\s+(\w+)\s*:\s*([\w<>]+)", body)]
    return {"entry_point": entry_point, "bindings": bindings, "inputs": ins, "outputs": outs}


# Which API levels can run what a GLSL ES program requires: WebGL 1 without an extension a program
# requires cannot run it (a listed incompatibility, not a build failure).
EXTENSION_APIS = {"GL_EXT_shader_texture_lod": "webgl1 with EXT_shader_texture_lod; gles2 with GL_EXT_shader_texture_lod",
                  "GL_OES_standard_derivatives": "webgl1 with OES_standard_derivatives; gles2 with it",
                  "GL_EXT_draw_buffers": "webgl1 with WEBGL_draw_buffers"}


def incompatibilities(language: str, refl: dict) -> list[str]:
    from ..languages import get
    out = []
    if get(language).version == 100:
        for e in refl.get("extensions", []):
            if e["behaviour"] == "require":
                out.append(f"{e['name']} is required: WebGL 1 and GLES 2 only where the device has it "
                           f"({EXTENSION_APIS.get(e['name'], 'an extension')})")
    return out
