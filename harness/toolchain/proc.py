"""Running an external tool: one place that turns a failed run into a LutaoError."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

from .. import tools
from ..errors import CompileError

# naga warns about every RelaxedPrecision decoration it ignores; keep only its errors.
_ENV = os.environ | {"RUST_LOG": "error"}
# Every tool call ends: glslang recurses without limit on an unguarded self-#include (and a tool can
# loop on a hostile input). No healthy compile of lutao's largest shader comes within 30x of this.
TIMEOUT_S = 120.0
# naga (and any tool that colours its diagnostics) writes ANSI escapes even into a pipe: lutao
# stores and prints tool output as plain text (.error.txt, results.json, the console).
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]|\x1b\][^\x07\x1b]*(?:\x07|\x1b\\)")


def plain(text: str) -> str:
    """`text` without its ANSI escape sequences (colours, styles, hyperlinks)."""
    return _ANSI.sub("", text)


def run(tool: str, args: list[str], *, what: str, cwd: Path | None = None, stdin: bytes | None = None,
        ) -> subprocess.CompletedProcess[bytes]:
    exe = tools.require(tool)
    try:
        res = subprocess.run([exe, *args], capture_output=True, cwd=cwd, input=stdin, env=_ENV, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise CompileError(f"{what}: {tool} ran past {TIMEOUT_S:.0f} s and was stopped; the input makes it loop "
                           "(an #include cycle, a huge unrolled loop): simplify it") from None
    if res.returncode != 0:
        log = "\n".join(ln for ln in plain((res.stdout + res.stderr).decode(errors="replace")).splitlines()
                        if "[WARN" not in ln).strip()
        raise CompileError(f"{what}: {tool} failed (exit {res.returncode}):\n{log}")
    return res
