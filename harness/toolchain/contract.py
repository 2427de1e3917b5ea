"""The manifest as a contract: each program (vertex + fragment stage of one variant on one target)
with everything an engine needs to run it -- entry points, what to draw, every active uniform with
how it is set and what it means, every texture slot with its image, size, row order, storage per
API and sampler state, the output and the pass graph. Pure: stage reflections + hlsl_src/contract.toml
in, JSON-ready dicts out (schema/manifest.schema.json)."""

from __future__ import annotations

import functools
from pathlib import Path

from .. import assets, targets, tomlfile
from ..errors import LutaoError
from .variants import HLSL_DIR, catalog

CONTRACT_FILE = HLSL_DIR / "contract.toml"
SCHEMA_FILE = assets.path("schema", "manifest.schema.json")
MANIFEST_VERSION = 2
APIS = {"es100": ["webgl1", "gles2"], "es300": ["webgl2", "gles3"], "wgsl": ["webgpu"]}


@functools.cache
def data(path: Path = CONTRACT_FILE) -> dict:
    return tomlfile.load(path, "contract")


def program_key(shader: str, variant: str, target: str) -> str:
    return f"{shader}.{variant}.{target}"


def _uniforms(frag: dict, target: targets.Target, c: dict) -> dict:
    if not frag["uniforms"]:
        return {"set_by": "none", "members": [], "how": "this program reads no uniforms"}
    members = []
    for u in frag["uniforms"]:
        meaning = c["uniforms"].get(u["member"])
        if meaning is None:
            raise LutaoError(f"{CONTRACT_FILE}: uniform {u['member']} of {frag['file']} has no entry; "
                             "add its meaning, unit, formula, default and range")
        m = {"name": u["name"], "member": u["member"], "type": u["type"], **meaning}
        if target.uniforms != "struct":
            m["offset"] = u["offset"]
        members.append(m)
    out: dict = {"set_by": target.uniforms, "members": members}
    if target.uniforms == "struct":
        out["struct"] = frag.get("uniform_struct")
        out["how"] = "gl.uniform* on each member's name (a plain struct uniform: no block, no offsets)"
    elif target.uniforms == "block":
        out |= {"block": frag["uniform_block"], "size": frag["uniform_block_size"], "layout": "std140",
                "how": "a uniform buffer bound to the block (getUniformBlockIndex + uniformBlockBinding)"}
    else:
        out |= {"group": 0, "binding": frag["uniform_block_binding"], "size": frag["uniform_block_size"],
                "layout": "WGSL uniform address space (std140-like)",
                "how": "one uniform buffer at @group(0) @binding(binding), members at their offsets"}
    return out


def _textures(frag: dict, target: targets.Target, c: dict) -> list[dict]:
    out = []
    for t in frag["textures"]:
        meaning = c["textures"].get(t["hlsl_name"])
        if meaning is None:
            raise LutaoError(f"{CONTRACT_FILE}: texture {t['hlsl_name']} of {frag['file']} has no entry")
        st = t["state"]
        fmt = meaning.get("format_by_decode", {}).get(frag["meta"].get("lut_decode"), meaning["format"])
        slot = {"name": t["name"], "hlsl_name": t["hlsl_name"], "image": meaning["image"], "size": meaning["size"],
                "row_order": c["texture_rules"]["row_order"], "data_not_colour": c["texture_rules"]["data_not_colour"],
                "storage": {"format": fmt, **{api: c["formats"][fmt][api] for api in ("webgl1", "webgl2", "webgpu")
                                              if fmt in c["formats"]}},
                "sampler": {"filter": st.get("filter"), "wrap": st.get("wrap"), "mips": st.get("mips"),
                            "colour_space": st.get("colour_space")}}
        if target.lang.family == "wgsl":
            slot |= {"group": t["group"], "texture_binding": t["unit"], "sampler_binding": t["sampler_binding"]}
        else:
            slot["unit"] = t["unit"]
        out.append(slot)
    return out


def program(vert: dict, frag: dict, c: dict | None = None, shaders: dict | None = None) -> dict:
    """One program's contract from its two stage reflections (manifest `stages` entries); `shaders`:
    the catalog the stages were built from (default: the repository's)."""
    c = c or data()
    t = targets.get(frag["target"])
    v = (shaders or catalog())[frag["shader"]].variants[frag["variant"]]
    attr = vert["inputs"][0]
    entry = "main"
    out = frag["outputs"][0]
    return {
        "shader": frag["shader"], "variant": frag["variant"], "target": t.name, "language": t.language,
        "apis": APIS[t.language], "doc": v.doc, "precision": v.precision, "samples": v.samples,
        "noise_size": v.noise_size, "defines": frag["defines"], "meta": frag["meta"],
        "stages": {"vertex": {"file": vert["file"], "entry_point": entry},
                   "fragment": {"file": frag["file"], "entry_point": entry}},
        "draw": {**c["draw"], "attribute": {"name": attr["name"], "location": attr["location"]}},
        "uniforms": _uniforms(frag, t, c),
        "textures": _textures(frag, t, c),
        "output": {"name": out["name"], "location": out["location"],
                   **c.get("outputs", {}).get(frag["shader"], c["output"])},
    }


def programs(stages: dict[str, dict], c: dict | None = None, shaders: dict | None = None) -> dict[str, dict]:
    """Every fragment stage with its target's full-screen vertex stage, keyed shader.variant.target."""
    c = c or data()
    out = {}
    for frag in stages.values():
        if frag["stage"] != "frag":
            continue
        t = targets.get(frag["target"])
        vname = Path(t.output_name("fullscreen", "default", "vert")).name
        if vname not in stages:
            continue
        out[program_key(frag["shader"], frag["variant"], t.name)] = program(stages[vname], frag, c, shaders)
    return dict(sorted(out.items()))


def pipelines(c: dict | None = None) -> list[dict]:
    return (c or data())["pipelines"]


def effect(c: dict | None = None) -> dict:
    """The AO effect an engine runs (contract.toml [effect]): its companion passes and parameters."""
    return (c or data())["effect"]
