"""Stage 1: canonical HLSL/Cg (DX9 sampler2D/tex2D) -> SPIR-V, by glslang."""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import CompileError
from .proc import run
from .variants import Shader, Variant

GLSLANG_ARGS = ["-D", "-V", "--hlsl-dx9-compatible", "--auto-map-bindings", "--auto-map-locations",
                "-e", "main"]


def compile_hlsl(shader: Shader, variant: Variant, out: Path) -> list[Path]:
    """Compile to `out`; the files glslang read (the source and every include, nested ones too)."""
    defines = [f"-D{k}={v}" for k, v in sorted(variant.defines.items())]
    depfile = out.with_suffix(".d")
    try:
        run("glslangValidator",
            [*GLSLANG_ARGS, "-S", shader.stage, f"-I{shader.root}", *defines, shader.source, "-o", str(out),
             "--depfile", str(depfile)],
            what=f"{shader.path} ({variant.shader}.{variant.name})", cwd=shader.root)
    except CompileError as e:
        # glslang prints the file name first, then ERROR lines; keep only what names file and line.
        msg = str(e).splitlines()
        lines = [ln for ln in msg if re.search(r"ERROR|error", ln)] or msg
        raise CompileError(msg[0] + "\n" + "\n".join(lines[:20])) from None
    return read_depfile(depfile, Path(shader.root))


def read_depfile(path: Path, cwd: Path) -> list[Path]:
    """glslang's Makefile-style `out: dep dep ...`, paths relative to the folder it ran in."""
    text = path.read_text().replace("\\\n", " ")
    _, _, deps = text.partition(": ")
    return sorted({(cwd / d).resolve() for d in deps.split()})
