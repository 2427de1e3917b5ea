from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness import REPO_ROOT

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
os.environ["PATH"] = f"{REPO_ROOT / '.tools' / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"


def lutao(*args: str, env: dict[str, str] | None = None, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess[str]:
    """The CLI as a user runs it, in its own process."""
    return subprocess.run([sys.executable, "-m", "harness.cli", *args], capture_output=True, text=True,
                          env=env or os.environ.copy(), cwd=cwd, timeout=600)


def _gl_available() -> str | None:
    try:
        from harness.runners import gl
        gl.context()
        return None
    except Exception as e:
        return str(e)


def _wgpu_available() -> str | None:
    try:
        from harness.runners import wgpu_runner
        wgpu_runner.device()
        return None
    except Exception as e:
        return str(e)


@pytest.fixture(scope="session")
def gl_ok() -> None:
    why = _gl_available()
    if why:
        pytest.skip(f"moderngl over EGL unavailable: {why}")


@pytest.fixture(scope="session")
def wgpu_ok() -> None:
    why = _wgpu_available()
    if why:
        pytest.skip(f"wgpu Vulkan adapter unavailable: {why}")


def copy_programs(tmp_path: Path) -> Path:
    """A copy of the generated programs, as `lutao matrix --programs` takes it."""
    root = tmp_path / "programs"
    for d in ("glsl_es", "wgsl"):
        shutil.copytree(REPO_ROOT / d, root / d)
    return root


def plant(root: Path, rel: str, edit) -> None:
    src = (root / rel).read_text()
    bad = edit(src)
    assert bad != src, f"the planted edit did not change {rel}"
    (root / rel).write_text(bad)


def planted(tmp_path: Path, rel: str, edit) -> Path:
    """A copy of the generated programs with one file changed."""
    root = copy_programs(tmp_path)
    plant(root, rel, edit)
    return root


def slow(src: str) -> str:
    # llvmpipe stops a shader's loops after 65535 iterations in all (one counter per invocation, nested
    # loops included), so no shader hangs it for ever; this one runs the most it allows, 32 fetches each.
    fetches = " ".join(f"acc += texture(_CameraDepthNormalsTexture, vec2(float(a) * 1e-5, {k}.0 / 32.0)).w;"
                       for k in range(32))
    return src.replace("void main()\n{", "void main()\n{\n    float acc = 0.0;\n"
                       f"    for (int a = 0; a < 100000000; a++) {{ {fetches} }}\n"
                       "    if (acc == 12345.0) { discard; }", 1)


def hang_size(root: Path, timeout: float, margin: float = 20.0) -> int:
    """The frame side at which the slow shader needs `margin` times the deadline the matrix gives a
    cell of that size (runner.deadline: timeout x side / 96 for a highp cell), by calibration on
    this machine: its time grows with the pixel count, measured here at 32x32."""
    from harness import programs
    from harness.stages import inputs, render
    prog = programs.load("ssao_reflect", "default", "es300", root)
    t0 = time.perf_counter()
    render.draw(prog, inputs.draw_inputs(inputs.scene_inputs("crease", 32, 32)))
    per_pixel = (time.perf_counter() - t0) / (32 * 32)
    side = int(margin * timeout / (96 * per_pixel)) + 1
    return min(2048, max(96, side + (-side) % 16))
