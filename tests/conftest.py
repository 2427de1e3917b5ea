from __future__ import annotations

import os
import subprocess
import sys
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
