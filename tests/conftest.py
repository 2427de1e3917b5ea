from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from harness import cache
from harness.errors import RendererUnavailable, ToolMissing

from .checkout import REPO_ROOT

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
# A cap against a hung subprocess, not a margin: no healthy command in the suite comes within 10x.
HANG_CAP = 1800


def pytest_configure(config: pytest.Config) -> None:
    """One cache for this session, made empty at its start and shared by its xdist workers and the
    CLI processes they start: no test sees what a developer's run or an earlier session left, and
    since a cache only saves time (every entry is keyed by its inputs), no outcome depends on what
    another test of the session put there first."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        os.environ[cache.ENV] = tempfile.mkdtemp(prefix="lutao-test-cache-")
        config._lutao_cache = os.environ[cache.ENV]  # type: ignore[attr-defined]


def pytest_unconfigure(config: pytest.Config) -> None:
    path = getattr(config, "_lutao_cache", None)
    if path:
        shutil.rmtree(path, ignore_errors=True)


def require(probe: Callable[[], object], what: str) -> None:
    """Skip when `probe` finds `what` absent from this machine (RendererUnavailable or ToolMissing),
    and only then; any other exception is a bug and fails the test. In CI (CI=true), where setup
    installs everything, an absent renderer or tool fails too: a skip there would hide it."""
    try:
        probe()
    except (RendererUnavailable, ToolMissing) as e:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(f"{what} is missing in CI: {e}")
        pytest.skip(f"{what} unavailable: {e}")


def lutao(*args: str, env: dict[str, str] | None = None, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess[str]:
    """The CLI as a user runs it, in its own process."""
    return subprocess.run([sys.executable, "-m", "harness.cli", *args], capture_output=True, text=True,
                          env=env or os.environ.copy(), cwd=cwd, timeout=HANG_CAP)


@pytest.fixture(scope="session")
def gl_ok() -> None:
    from harness.runners import gl
    require(gl.context, "moderngl over EGL")


@pytest.fixture(scope="session")
def wgpu_ok() -> None:
    from harness.runners import wgpu_runner
    require(wgpu_runner.device, "wgpu with a Vulkan adapter")


@pytest.fixture(scope="session")
def browser_ok() -> None:
    from harness.runners import browser
    require(lambda: browser.renderer_string("webgl2"), "headless Chromium")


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
    """The frame side at which the slow shader needs `margin` times the render deadline the matrix
    gives a cell of that size (runner.deadline: timeout x side / 96 CPU seconds for a highp cell), by
    calibration in CPU time, which another process's load does not change: the shader's CPU time
    grows with the pixel count, measured here at 32x32 (after a first draw that compiles it)."""
    from harness import programs
    from harness.stages import inputs, render
    prog = programs.load("ssao_reflect", "default", "es300", root)
    di = inputs.draw_inputs(inputs.scene_inputs("crease", 32, 32))
    render.draw(prog, di)
    t0 = time.process_time()
    render.draw(prog, di)
    per_pixel = (time.process_time() - t0) / (32 * 32)
    side = int(margin * timeout / (96 * per_pixel)) + 1
    return min(2048, max(96, side + (-side) % 16))


class Installed:
    """lutao as a user has it: the lutgen and lutao wheels built from this checkout's files, installed
    into a fresh virtual environment outside it, run from an empty folder. The third-party
    dependencies come from the checkout's .venv through a .pth (no download per test session); an
    audit hook in the new environment's sitecustomize fails any process of it (matrix workers
    included) that opens a file of the checkout other than those dependencies."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.venv = root / "venv"
        self.home = root / "user"
        self.python = self.venv / "bin" / "python"

    def lutao(self, *args: str, cwd: Path | None = None, env: dict[str, str] | None = None,
              input: str | None = None) -> subprocess.CompletedProcess[str]:
        e = (env or os.environ.copy()) | {"PYTHONPATH": "", "PYTHONNOUSERSITE": "1"}
        e["PATH"] = f"{self.venv / 'bin'}{os.pathsep}{e.get('PATH', '')}"
        return subprocess.run([str(self.venv / "bin" / "lutao"), *args], capture_output=True, text=True, env=e,
                              cwd=cwd or self.home, timeout=HANG_CAP, input=input)


AUDIT_HOOK = '''
import sys
_CHECKOUT, _DEPS = {checkout!r}, {deps!r}


def _guard(event, args):
    if event == "open" and args and isinstance(args[0], (str, bytes)):
        p = args[0].decode() if isinstance(args[0], bytes) else args[0]
        if p.startswith(_CHECKOUT + "/") and not p.startswith(_DEPS):
            raise RuntimeError("installed lutao opened a file of the checkout: " + p)


sys.addaudithook(_guard)
'''


def _sources(dst: Path) -> Path:
    """This checkout's files as a clean clone has them (tracked, plus new ones git does not ignore)."""
    res = subprocess.run(["git", "-C", str(REPO_ROOT), "ls-files", "-z", "-co", "--exclude-standard"],
                         capture_output=True, check=True)
    for rel in filter(None, res.stdout.decode().split("\0")):
        src = REPO_ROOT / rel
        if src.is_file():
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / rel)
    return dst


@pytest.fixture(scope="session")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    import site
    if shutil.which("git") is None:
        pytest.fail("git is needed to build the wheels from the checkout's files")
    inst = Installed(tmp_path_factory.mktemp("installed"))
    src = _sources(inst.root / "src")
    dist = inst.root / "dist"
    for project in (src / "lutgen", src):
        subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "-o", str(dist), str(project)],
                       check=True, capture_output=True, timeout=HANG_CAP)
    subprocess.run([sys.executable, "-m", "venv", str(inst.venv)], check=True, timeout=HANG_CAP)
    subprocess.run([str(inst.python), "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    *map(str, sorted(dist.glob("*.whl")))], check=True, capture_output=True, timeout=HANG_CAP)
    purelib = subprocess.run([str(inst.python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    deps = site.getsitepackages()[0]
    (Path(purelib) / "lutao_test_deps.pth").write_text(deps + "\n")
    (Path(purelib) / "sitecustomize.py").write_text(AUDIT_HOOK.format(checkout=str(REPO_ROOT), deps=deps))
    inst.home.mkdir()
    return inst
