"""The manifest as a contract: the JSON Schema accepts what `lutao build` writes and rejects what an
engine could not use; every program's uniforms, textures and attribute are what the drivers report."""

from __future__ import annotations

import copy
import json

import jsonschema
import pytest

from harness.errors import LutaoError
from harness.toolchain import contract

from .checkout import REPO_ROOT

SCHEMA = json.loads(contract.SCHEMA_FILE.read_text())
MANIFESTS = {f: json.loads((REPO_ROOT / f / "manifest.json").read_text()) for f in ("glsl_es", "wgsl")}


def _errors(doc: dict) -> list[str]:
    v = jsonschema.Draft202012Validator(SCHEMA)
    return [e.message for e in v.iter_errors(doc)]


@pytest.mark.parametrize("folder", sorted(MANIFESTS))
def test_committed_manifests_follow_the_schema(folder: str) -> None:
    assert _errors(MANIFESTS[folder]) == []
    progs = MANIFESTS[folder]["programs"]
    frags = [s for s in MANIFESTS[folder]["stages"].values() if s["stage"] == "frag"]
    assert len(progs) == len(frags)


def _program(folder: str, key: str) -> tuple[dict, dict]:
    doc = copy.deepcopy(MANIFESTS[folder])
    return doc, doc["programs"][key]


@pytest.mark.parametrize("plant", ["offsets on a struct", "no row order", "no formula", "unknown mode",
                                   "wgsl slot without binding", "version 1"])
def test_schema_rejects_what_an_engine_could_not_use(plant: str) -> None:
    folder, key = ("wgsl", "ssao_lut.default.wgsl") if "wgsl" in plant else ("glsl_es", "ssao_lut.default.es300")
    doc, p = _program(folder, key)
    if plant == "offsets on a struct":
        p["uniforms"]["members"][0]["offset"] = 16
    elif plant == "no row order":
        del p["textures"][0]["row_order"]
    elif plant == "no formula":
        del p["uniforms"]["members"][1]["formula"]
    elif plant == "unknown mode":
        p["uniforms"]["set_by"] = "push_constant"
    elif plant == "wgsl slot without binding":
        del p["textures"][0]["sampler_binding"]
    else:
        doc["manifest_version"] = 1
    assert _errors(doc), plant


def test_a_uniform_without_a_contract_entry_stops_the_build() -> None:
    c = copy.deepcopy(contract.data())
    del c["uniforms"]["_Falloff"]
    with pytest.raises(LutaoError, match=r"contract\.toml: uniform _Falloff"):
        contract.programs(MANIFESTS["glsl_es"]["stages"], c)


def _gl_programs() -> list[str]:
    return sorted(MANIFESTS["glsl_es"]["programs"])


def test_gl_active_uniforms_are_what_the_driver_reports(gl_ok: None) -> None:
    from harness.runners import gl
    ctx = gl.context()
    man = MANIFESTS["glsl_es"]
    mismatches = []
    for key in _gl_programs():
        p = man["programs"][key]
        src = {s: (REPO_ROOT / "glsl_es" / p["stages"][s]["file"]).read_text() for s in ("vertex", "fragment")}
        prog = ctx.program(vertex_shader=src["vertex"], fragment_shader=src["fragment"])
        members = prog._members
        kinds: dict[str, set[str]] = {"Uniform": set(), "UniformBlock": set(), "Attribute": set()}
        for name, m in members.items():
            kinds.setdefault(type(m).__name__, set()).add(name)
        textures = {t["name"] for t in p["textures"]}
        u = p["uniforms"]
        want_uniforms = textures | ({m["name"] for m in u["members"]} if u["set_by"] == "struct" else set())
        want_blocks = {u["block"]} if u["set_by"] == "block" else set()
        got = (kinds["Uniform"], kinds["UniformBlock"], kinds["Attribute"])
        want = (want_uniforms, want_blocks, {p["draw"]["attribute"]["name"]})
        if got != want:
            mismatches.append(f"{key}: driver {got}, manifest {want}")
        elif u["set_by"] == "block" and members[u["block"]].size != u["size"]:
            mismatches.append(f"{key}: block size driver {members[u['block']].size}, manifest {u['size']}")
        prog.release()
    assert not mismatches, "\n".join(mismatches[:10])


def _bind_group(dev, wgpu, p: dict, shift: int = 0):
    src = {s: (REPO_ROOT / "wgsl" / p["stages"][s]["file"]).read_text() for s in ("vertex", "fragment")}
    vs, fs = (dev.create_shader_module(code=src[s]) for s in ("vertex", "fragment"))
    d = p["draw"]
    pipe = dev.create_render_pipeline(
        layout="auto",
        vertex={"module": vs, "entry_point": p["stages"]["vertex"]["entry_point"],
                "buffers": [{"array_stride": 8, "attributes": [
                    {"format": d["attribute_format"], "offset": 0, "shader_location": d["attribute"]["location"]}]}]},
        fragment={"module": fs, "entry_point": p["stages"]["fragment"]["entry_point"],
                  "targets": [{"format": "rgba8unorm"}]},
        primitive={"topology": d["primitive"]})
    entries = []
    for t in p["textures"]:
        tex = dev.create_texture(size=(4, 4, 1), format=t["storage"]["webgpu"]["format"],
                                 usage=wgpu.TextureUsage.TEXTURE_BINDING)
        entries += [{"binding": t["texture_binding"] + shift, "resource": tex.create_view()},
                    {"binding": t["sampler_binding"] + shift, "resource": dev.create_sampler()}]
    u = p["uniforms"]
    if u["members"]:
        buf = dev.create_buffer(size=max(16, -(-u["size"] // 16) * 16), usage=wgpu.BufferUsage.UNIFORM)
        entries.append({"binding": u["binding"] + shift, "resource": {"buffer": buf, "offset": 0, "size": buf.size}})
    return dev.create_bind_group(layout=pipe.get_bind_group_layout(u.get("group", 0)), entries=entries)


def test_wgsl_bindings_are_what_the_pipeline_asks_for(wgpu_ok: None) -> None:
    import wgpu

    from harness.runners import wgpu_runner
    dev = wgpu_runner.device()[1]
    progs = MANIFESTS["wgsl"]["programs"]
    for key in sorted(k for k in progs if progs[k]["variant"] in ("default", "tiled", "signed")):
        # Every program the full-screen pass can draw, bound exactly as the manifest says.
        _bind_group(dev, wgpu, progs[key])
    # A binding off by one is refused by the pipeline's own layout.
    with pytest.raises(Exception, match=r"(?i)binding"):
        _bind_group(dev, wgpu, progs["ssao_lut.default.wgsl"], shift=1)


def test_webgl_active_uniforms_are_what_angle_reports(browser_ok: None) -> None:
    """The same check in Chromium's WebGL 1/2 (ANGLE over SwiftShader): what a web engine sees."""
    from harness.runners import browser
    man = MANIFESTS["glsl_es"]
    progs = []
    for key, p in sorted(man["programs"].items()):
        src = {s: (REPO_ROOT / "glsl_es" / p["stages"][s]["file"]).read_text() for s in ("vertex", "fragment")}
        progs.append({"key": key, "target": p["target"], **src})
    got = browser.session().call("lutaoActiveUniforms", progs)
    mismatches = []
    for key, p in sorted(man["programs"].items()):
        g = got[key]
        u = p["uniforms"]
        want = {"uniforms": sorted({t["name"] for t in p["textures"]}
                                   | ({m["name"] for m in u["members"]} if u["set_by"] == "struct" else set())),
                "blocks": [u["block"]] if u["set_by"] == "block" else [],
                "attributes": [p["draw"]["attribute"]["name"]]}
        have = {"uniforms": sorted(g.get("uniforms", [])), "blocks": g.get("blocks", []),
                "attributes": g.get("attributes", []), **({"error": g["error"]} if "error" in g else {})}
        if have != want:
            mismatches.append(f"{key}: ANGLE {have}, manifest {want}")
    assert not mismatches, "\n".join(mismatches[:10])
