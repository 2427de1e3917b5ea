"""Static cost of a variant from its SPIR-V: ALU instructions and texture fetches, per loop iteration
and in total -- a platform-independent view, since mobile GPUs are not here.

The total counts the SPIR-V the ES 1.00 back end emits (its own preparation: the loop unrolled, the
integer `%` lowered), i.e. the program a GLES2 phone such as the paper's Mali-400 is given."""

from __future__ import annotations

import dataclasses
import functools
import re
import tempfile
from pathlib import Path

from .. import targets
from ..toolchain import front, spirv
from ..toolchain.back import backend_for
from ..toolchain.variants import catalog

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
    sh = catalog()[shader]
    # The fp16 emulation is the harness's stand-in for a mediump GPU, not work the phone does.
    v = dataclasses.replace(sh.variants[variant], fp16emu=False)
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        front.compile_hlsl(sh, v, t / "base.spv")
        spirv.optimize(t / "base.spv", t / "rolled.spv", ["-O"], shader)
        rolled = spirv.disassemble(t / "rolled.spv", shader)
        backend_for(targets.get("es100")).prepare(t / "base.spv", t / "unrolled.spv", v, shader)
        unrolled = spirv.disassemble(t / "unrolled.spv", shader)
    alu, fetch = _counts(unrolled)
    loop_alu, loop_fetch = _counts(_loop_region(rolled))
    n = v.samples
    return {"static_alu": alu, "static_fetches": fetch, "loop_iterations": n if loop_alu or loop_fetch else 0,
            "static_alu_per_iteration": loop_alu, "static_fetches_per_iteration": loop_fetch}
