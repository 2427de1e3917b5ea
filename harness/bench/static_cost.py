"""Static cost of a variant from its SPIR-V: ALU instructions and texture fetches, per loop iteration
and in total (loop fully unrolled) -- a platform-independent view, since mobile GPUs are not here."""

from __future__ import annotations

import functools
import re
import tempfile
from pathlib import Path

from ..toolchain import front, spirv
from ..toolchain.variants import load

FETCH = re.compile(r"= OpImage(Sample|Fetch|Gather)\w*")
# Arithmetic, conversions and GLSL.std.450 calls: the work an ALU does.
ALU = re.compile(r"= Op(F|I|S|U)(Add|Sub|Mul|Div|Mod|Rem|Negate|Ord|Unord|Less|Greater|Equal|NotEqual)\w*"
                 r"|= Op(Dot|VectorTimesScalar|ExtInst|Convert\w+|Select|LogicalAnd|LogicalOr|LogicalNot)\b"
                 r"|= OpBitcast\b")


def _counts(text: str) -> tuple[int, int]:
    body = text[text.index("OpFunction "):] if "OpFunction " in text else text
    return len(ALU.findall(body)), len(FETCH.findall(body))


def _loop_region(text: str) -> str:
    """Instructions from the first loop header to its merge block, in the rolled module."""
    m = re.search(r"OpLoopMerge (%[\w.\-]+) ", text)
    if not m:
        return ""
    merge = m.group(1)
    start = text.rfind("OpLabel", 0, m.start())
    end = text.find(f"{merge} = OpLabel", m.end())
    return text[start:end if end > 0 else len(text)]


@functools.cache
def static_cost(shader: str, variant: str) -> dict[str, float]:
    sh = load()[shader]
    v = sh.variants[variant]
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        front.compile_hlsl(sh, v, t / "base.spv")
        spirv.optimize(t / "base.spv", t / "rolled.spv", ["-O"], shader)
        rolled = spirv.disassemble(t / "rolled.spv", shader)
        marked = spirv.mark_unroll(rolled)
        spirv.assemble(marked, t / "marked.spv", shader)
        spirv.optimize(t / "marked.spv", t / "unrolled.spv", ["--loop-unroll", "-O"], shader)
        unrolled = spirv.disassemble(t / "unrolled.spv", shader)
    alu, fetch = _counts(unrolled)
    loop_alu, loop_fetch = _counts(_loop_region(rolled))
    n = int(v.defines.get("SAMPLES", 16))
    return {"static_alu": alu, "static_fetches": fetch, "loop_iterations": n if loop_alu or loop_fetch else 0,
            "static_alu_per_iteration": loop_alu, "static_fetches_per_iteration": loop_fetch}
