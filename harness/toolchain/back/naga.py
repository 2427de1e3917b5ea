"""WGSL, and GLSL ES 3.00 as a second translator, by naga (after splitting combined samplers)."""

from __future__ import annotations

import re
from pathlib import Path

from .. import spirv
from ..proc import run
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
        # WGSL only too: its float and 2-vector arrays stride 4 and 8, a uniform array 16 (GLSL's std140
        # takes the stride as it is).
        logic = [spirv.lower_vector_logic, spirv.widen_uniform_arrays] if self.suffix == ".wgsl" else []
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


class WgslBackend(_Naga):
    suffix = ".wgsl"


class NagaGlslBackend(_Naga):
    suffix = ""

    def naga_args(self, shader: Shader) -> list[str]:
        # The source is HLSL: D3D clip space already matches GL's orientation, so no y flip.
        return ["--profile", "es300", "--entry-point", shader.entry, "--shader-stage", shader.stage,
                "--keep-coordinate-space"]
