"""Stage 4: every output checked by a validator independent of the translator that wrote it.

GLSL ES 1.00 is checked against GLES2/WebGL 1 rules: glslang with a limits file that turns off
non-inductive loops, while/do-while and general indexing (Appendix A) and sets GLES2's minimum
resource limits. WGSL is checked by naga and, where one can be had, by Tint (a second WGSL
implementation: the `tint` executable, Dawn's compiler).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from ..errors import CompileError
from ..targets import Target
from . import proc
from .proc import TIMEOUT_S, run

APPENDIX_A_CONF = Path(__file__).with_name("gles2_appendix_a.conf")


@dataclass
class Check:
    validator: str
    ok: bool
    skipped: str | None = None   # the reason, when the validator is not available


def glsl_es(path: Path, language: str) -> list[Check]:
    from ..languages import get
    args = [str(path)]
    if get(language).appendix_a:
        args = [str(APPENDIX_A_CONF), *args]
    run("glslangValidator", args, what=f"{path} ({language}, glslangValidator)")
    return [Check("glslangValidator" + (" + Appendix A limits" if get(language).appendix_a else ""), True)]


def unguarded_highp(text: str) -> list[str]:
    """Lines that ask for highp outside `#ifdef GL_FRAGMENT_PRECISION_HIGH` (GLSL ES 1.00 4.5.4): what
    a GLES2 fragment stage without high precision (Mali-400) may refuse to compile."""
    stack: list[bool] = []        # per open #if: is this branch guarded by GL_FRAGMENT_PRECISION_HIGH?
    bad = []
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if s.startswith("#if"):
            stack.append(bool(re.match(r"#if(def\s+|\s+defined\s*\(?\s*)GL_FRAGMENT_PRECISION_HIGH\b", s)))
        elif s.startswith("#else") or s.startswith("#elif"):
            if stack:
                stack[-1] = False
        elif s.startswith("#endif"):
            if stack:
                stack.pop()
        elif re.search(r"\bhighp\b", s.split("//")[0]) and not any(stack):
            bad.append(f"line {n}: {s}")
    return bad


def gles2_fragment_precision(path: Path) -> list[Check]:
    bad = unguarded_highp(path.read_text())
    if bad:
        raise CompileError(f"{path} (GLES2 fragment precision): highp without #ifdef GL_FRAGMENT_PRECISION_HIGH, "
                           "which a Mali-400 may reject:\n" + "\n".join(bad[:10]))
    return [Check("GLES2 fragment precision (no unguarded highp)", True)]


def tint_path() -> str | None:
    return shutil.which("tint")


def wgsl(path: Path) -> list[Check]:
    run("naga", [str(path)], what=f"{path} (naga validator)")
    checks = [Check("naga", True)]
    tint = tint_path()
    if tint is None:
        checks.append(Check("tint", True, skipped="no `tint` executable on PATH (Dawn's WGSL compiler); "
                                                  "wgpudawn cannot open an adapter on this Mesa"))
    else:
        try:
            res = subprocess.run([tint, str(path), "--format", "wgsl", "-o", "/dev/null"],
                                 capture_output=True, text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise CompileError(f"{path} (tint validator): ran past {TIMEOUT_S:.0f} s and was stopped") from None
        if res.returncode != 0:
            raise CompileError(f"{path} (tint validator): {proc.plain(res.stdout + res.stderr).strip()}")
        checks.append(Check("tint", True))
    return checks


def validate(path: Path, target: Target) -> list[Check]:
    return wgsl(path) if target.lang.family == "wgsl" else glsl_es(path, target.language)
