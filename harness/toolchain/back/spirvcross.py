"""GLSL ES 1.00 and 3.00 by SPIRV-Cross, with loose uniforms so both GL targets bind alike."""

from __future__ import annotations

import re
from pathlib import Path

from .. import spirv
from ..proc import run
from ..variants import Shader, Variant
from .base import Backend

VARYING = "scrPos"        # the one varying, by the same name in both stages (ES 1.00 links by name)
FRAG_OUT = "fragColor"
GLOBALS = "_Globals"
VERSIONS = {"es100": 100, "es300": 300}


HIGHP_GUARD = """#ifdef GL_FRAGMENT_PRECISION_HIGH
#define LUTAO_HIGHP highp
#else
#define LUTAO_HIGHP mediump
#endif
"""


def guard_highp(body: str) -> str:
    """A GLES2 fragment stage without GL_FRAGMENT_PRECISION_HIGH (Mali-400) may reject `highp`
    (GLSL ES 1.00 4.5.4), so every highp of a mediump variant's ES 1.00 fragment shader becomes
    LUTAO_HIGHP: highp where the device has it, mediump where it has not.

    Not plain mediump everywhere: Mesa's llvmpipe then lowers part of the shader to fp16 -- the paper
    LUT at 160x90 moves 0.009 mean AO from the float32 model and 0.001 from the binary16 one, so no
    model predicts it -- while the guarded shader computes on a desktop exactly what it did before.
    SPIRV-Cross 2021 has no option for either."""
    return HIGHP_GUARD + re.sub(r"\bhighp\b", "LUTAO_HIGHP", body)


class SpirvCrossBackend(Backend):
    @property
    def version(self) -> int:
        return VERSIONS[self.target.language]

    @property
    def legalise_es100(self) -> bool:
        return self.version == 100

    def prepare(self, src: Path, dst: Path, variant: Variant, what: str) -> None:
        # The loop is unrolled first (target.unroll); the integer `%` is lowered after unrolling.
        super().prepare(src, dst, variant, what)
        if self.legalise_es100:
            text = spirv.lower_int_mod(spirv.dedupe_decorations(spirv.disassemble(dst, what)))
            spirv.assemble(text, dst, what)

    def translate(self, spv: Path, shader: Shader, variant: Variant, out: Path, what: str) -> str:
        io = "out" if shader.stage == "vert" else "in"
        args = [str(spv), "--es", "--version", str(self.version), "--glsl-emit-ubo-as-plain-uniforms"]
        if not shader.foreign:
            # lutao's own stages link by one varying name in both stages (ES 1.00 links by name).
            args += ["--rename-interface-variable", io, "0", VARYING]
            if shader.stage == "frag" and self.version >= 300:
                args += ["--rename-interface-variable", "out", "0", FRAG_OUT]
        text = run("spirv-cross", args, what=what).stdout.decode()
        first, rest = text.split("\n", 1)
        if self.legalise_es100 and shader.stage == "frag" and variant.settings.get("PRECISION_MEDIUMP"):
            rest = guard_highp(rest)
        return f"{first}\n{self.header(shader, variant)}\n{rest}"
