"""WGSL, and GLSL ES 3.00 as a second translator, by naga (after splitting combined samplers)."""

from __future__ import annotations

import re
from pathlib import Path

from .. import spirv
from ..proc import run
from ..reflection import Interface, StageReflection, Texture, Uniform, block_members, spirv_reflect
from ..variants import Shader, Variant
from .base import Backend, relax_passes


class _Naga(Backend):
    suffix: str

    def spirv_opt_passes(self, variant: Variant) -> list[str]:
        # naga's SPIR-V reader rejects combined image-samplers ("invalid id"); SPIRV-Tools 2025.x
        # splits them (Debian's SPIRV-Tools is too old for the pass).
        return [*relax_passes(variant), *spirv.WGSL_PASSES]

    def spirv_text_passes(self, variant: Variant) -> list:
        # naga takes only WGSL's uniform layout; HLSL's cbuffer packing is re-laid out to it first.
        # Its reader takes a bool-vector && or || for WGSL's scalar one: lowered to a select.
        # (WGSL only: naga's GLSL writes that select as a bool mix(), which GLSL ES 3.00 lacks.)
        logic = [spirv.lower_vector_logic] if self.suffix == ".wgsl" else []
        # Its reader types an int result of a uint operation as a uint: the operand is bitcast first.
        return [*super().spirv_text_passes(variant), spirv.relayout_uniform_blocks, spirv.bitcast_mixed_sign, *logic]

    def naga_args(self, shader: Shader) -> list[str]:
        return []

    def translate(self, spv: Path, shader: Shader, variant: Variant, out: Path, what: str) -> str:
        # naga picks its back end from the output's extension.
        dst = out.parent / f"naga_out{self.suffix or '.' + shader.stage}"
        run("naga", [str(spv), str(dst), *self.naga_args(shader)], what=what)
        text = dst.read_text()
        if self.suffix == ".wgsl" and shader.stage == "vert" and variant.meta.get("foreign"):
            text = _semantic_member_names(text, spirv.disassemble(spv, what))
        if text.startswith("#version"):
            first, rest = text.split("\n", 1)
            return f"{first}\n{self.header(shader, variant)}\n{rest}"
        return f"{self.header(shader, variant)}\n{text}"

    def _textures(self, refl: dict, shader: Shader, name_of) -> list[Texture]:
        samplers = {s["name"].removesuffix("_sampler"): s for s in refl.get("separate_samplers", [])}
        out = []
        for unit, img in enumerate(sorted(refl.get("separate_images", []), key=lambda t: t["binding"])):
            hlsl = img["name"].removesuffix("_image")
            smp = samplers.get(hlsl)
            out.append(Texture(name_of(img), hlsl, img["binding"] if self.target.runtime == "wgpu" else unit,
                               smp["binding"] if smp else None, img["set"],
                               shader.textures[hlsl].as_dict() if hlsl in shader.textures else {}))
        return out


def _semantic_member_names(wgsl: str, spirv_text: str) -> str:
    """naga names a vertex stage's output members member_1, member_2, ...; each takes the name of
    the varying at its location (v_TEXCOORD0: spirv.link_by_semantic), as the fragment stage's
    parameters already do."""
    names = dict(re.findall(r'OpName (%[\w.\-]+) "(v_\w+)"', spirv_text))
    by_loc = {int(loc): names[v] for v, loc in re.findall(r"OpDecorate (%[\w.\-]+) Location (\d+)", spirv_text)
              if v in names}
    for loc, member in re.findall(r"@location\((\d+)\)\s+(member(?:_\d+)?)\s*:", wgsl):
        if int(loc) in by_loc and not re.search(rf"\b{by_loc[int(loc)]}\b", wgsl):
            wgsl = re.sub(rf"\b{member}\b", by_loc[int(loc)], wgsl)
    return wgsl


LOC_RE = re.compile(r"@location\((\d+)\)\s+(\w+)\s*:\s*([\w<>]+)")


def wgsl_interface(text: str) -> tuple[list[Interface], list[Interface]]:
    """Entry-point inputs and outputs as WGSL names them; WGSL stages link by @location."""
    entry = re.search(r"@(vertex|fragment)\s*\n?fn main\((.*?)\)\s*(->\s*([^{]*))?\{", text, re.S)
    if not entry:
        raise ValueError("naga's WGSL has no @vertex/@fragment fn main")
    ins = [Interface(n, int(loc), t) for loc, n, t in LOC_RE.findall(entry.group(2))]
    ret = (entry.group(4) or "").strip()
    outs: list[Interface] = []
    m = re.match(r"@location\((\d+)\)\s+([\w<>]+)", ret)
    if m:
        outs.append(Interface("return", int(m.group(1)), m.group(2)))
    elif ret:
        struct = re.search(rf"struct {re.escape(ret)} \{{(.*?)\}}", text, re.S)
        outs = [Interface(n, int(loc), t) for loc, n, t in LOC_RE.findall(struct.group(1))] if struct else []
    return ins, outs


def padded(size: int | None) -> int | None:
    """A uniform block's size as the runtime must allocate it: a WGSL uniform struct's size is a
    multiple of its 16-byte alignment, and GL's std140 block data size a multiple of a vec4, which
    the SPIR-V block's end (52 for a float after three vec4s) is not (driver: 64)."""
    return None if size is None else -(-size // 16) * 16


class WgslBackend(_Naga):
    suffix = ".wgsl"

    def reflect(self, spv: Path, text: str, shader: Shader, variant: Variant, file: str,
                what: str) -> StageReflection:
        refl = spirv_reflect(spv, what)
        block, binding, size, members = block_members(refl)
        uniforms = [Uniform(n, n, t, off) for n, t, off in members]
        textures = self._textures(refl, shader, lambda img: img["name"])
        ins, outs = wgsl_interface(text)
        return self.reflection(file, shader, variant, block=block, binding=binding, size=padded(size),
                               uniforms=uniforms, textures=textures, inputs=ins, outputs=outs)


class NagaGlslBackend(_Naga):
    suffix = ""

    def naga_args(self, shader: Shader) -> list[str]:
        # The source is HLSL: D3D clip space already matches GL's orientation, so no y flip.
        return ["--profile", "es300", "--entry-point", shader.entry, "--shader-stage", shader.stage,
                "--keep-coordinate-space"]

    def reflect(self, spv: Path, text: str, shader: Shader, variant: Variant, file: str,
                what: str) -> StageReflection:
        refl = spirv_reflect(spv, what)
        _, binding, size, members = block_members(refl)
        st = "fs" if shader.stage == "frag" else "vs"
        m = re.search(r"uniform (\w+) \{ \w+ (\w+); \};", text)
        block, inst = (m.group(1), m.group(2)) if m else (None, None)
        uniforms = [Uniform(f"{inst}.{n}", n, t, off) for n, t, off in members] if inst else []
        textures = self._textures(refl, shader, lambda img: f"_group_{img['set']}_binding_{img['binding']}_{st}")
        pin, pout = ("p2vs", "vs2fs") if shader.stage == "vert" else ("vs2fs", "fs2p")
        ins = [Interface(f"_{pin}_location{i['location']}", i["location"], i["type"]) for i in refl.get("inputs", [])]
        outs = [Interface(f"_{pout}_location{o['location']}", o["location"], o["type"])
                for o in refl.get("outputs", [])]
        for itf in ins + outs:
            if not re.search(rf"\b{itf.name}\b", text):
                raise ValueError(f"{file}: naga's output has no {itf.name}; its naming scheme changed")
        return self.reflection(file, shader, variant, block=block, binding=binding, size=padded(size),
                               uniforms=uniforms, textures=textures, inputs=ins, outputs=outs)
