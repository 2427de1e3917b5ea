"""Where the phone compilers are (built by scripts/mesa_tools/build.sh into a cache outside the clone)
and how each is run on a generated program. I/O edge of the phones stage."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .. import assets
from ..errors import CompileError, ToolMissing
from .disasm import Cost, DisasmError, parse_ir3, parse_lima

BUILD_SCRIPT = assets.path("scripts", "mesa_tools", "build.sh")
INSTALL = "bash scripts/mesa_tools/build.sh"
TIMEOUT_S = 120


@dataclass(frozen=True)
class Compiled:
    cost: Cost
    stdout: str       # the full disassembly (with the tool's NIR dumps)
    stderr: str
    command: list[str]


@functools.cache
def tools_dir() -> Path | None:
    """$LUTAO_MESA_TOOLS, else the build script's cache folder for the pinned version and patches."""
    env = os.environ.get("LUTAO_MESA_TOOLS")
    if env:
        return Path(env)
    bash = shutil.which("bash") or "/bin/bash"
    try:
        res = subprocess.run([bash, str(BUILD_SCRIPT), "--locate"], capture_output=True, text=True)
    except OSError:
        return None
    return Path(res.stdout.strip()) if res.returncode == 0 and res.stdout.strip() else None


def executable(name: str) -> str:
    d = tools_dir()
    path = d / "bin" / name if d else None
    if path is None or not os.access(path, os.X_OK):
        where = f" (looked in {d / 'bin'})" if d else ""
        # The variable that chose where to look, named: a stale or mistyped one reads as "not built".
        for var in ("LUTAO_MESA_TOOLS", "LUTAO_CACHE"):
            if os.environ.get(var):
                where += (f"; lutao looked where {var}={os.environ[var]} points: unset it to use the "
                          "default cache, or build into it")
                break
        raise ToolMissing(f"{name} not found{where}. Build it with `{INSTALL}` (`make setup` runs it; "
                          "about 7 minutes once per machine on 2 cores).")
    return str(path)


def build_info() -> str:
    d = tools_dir()
    p = d / "BUILDINFO" if d else None
    return p.read_text().splitlines()[0] if p and p.is_file() else "unknown"


def _run(cmd: list[str], what: str) -> subprocess.CompletedProcess:
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as e:
        raise CompileError(f"{what}: {Path(cmd[0]).name} ran past {TIMEOUT_S} s") from e
    if res.returncode != 0:
        tail = "\n".join((res.stderr or res.stdout).strip().splitlines()[-5:])
        raise CompileError(f"{what}: {Path(cmd[0]).name} exited {res.returncode}:\n{tail}")
    return res


def lima(frag: Path) -> Compiled:
    """Mali-400 PP: the fragment shader alone (lima_compiler takes one unlinked stage)."""
    cmd = [executable("lima_compiler"), str(frag)]
    res = _run(cmd, str(frag))
    if "ppir codegen" not in res.stdout:
        # lima exits 0 when its PP back end gives up (an unsupported NIR op, say); stderr says why.
        why = "; ".join(ln.strip() for ln in res.stderr.splitlines() if ln.strip())[-300:] or "no reason given"
        raise CompileError(f"{frag}: lima_compiler produced no PP code: {why}")
    return Compiled(_parsed(parse_lima, frag, res.stdout, res.stderr), res.stdout, res.stderr, cmd)


def ir3(vert: Path, frag: Path, gpu: str) -> Compiled:
    """Adreno: ir3_compiler links the vertex stage with the fragment stage (fragment last)."""
    cmd = [executable("ir3_compiler"), "--gpu", gpu, str(vert), str(frag)]
    res = _run(cmd, str(frag))
    return Compiled(_parsed(parse_ir3, frag, res.stdout), res.stdout, res.stderr, cmd)


def _parsed(parse, frag: Path, *text: str) -> Cost:
    try:
        return parse(*text)
    except DisasmError as e:
        raise CompileError(f"{frag}: the compiler's output is not what lutao reads ({e}); is {tools_dir()} "
                           f"built by {BUILD_SCRIPT}?") from None
