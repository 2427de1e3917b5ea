"""The one registry of runtimes: what draws a generated program, the languages it takes and the
API conventions it shares. The matrix, the bench, the conformance run of a user's shader and
`lutao doctor` read it; adding a runtime is adding a record here (and a runner in runners/)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from .errors import LutaoError


@dataclass(frozen=True)
class Runtime:
    name: str
    languages: tuple[str, ...]   # the target languages (targets.py) it runs
    browser: bool                # drawn in headless Chromium through the bundles' modules
    webgpu_api: bool             # WebGPU's limits: its formats, no mipmap generator
    doc: str
    # A native runtime's runner module, relative to this package (render(program, inputs),
    # renderer_string()); every browser runtime draws through runners/browser.py.
    module: str = ""


RUNTIMES: dict[str, Runtime] = {r.name: r for r in (
    Runtime("gl", ("es100", "es300"), False, False, "moderngl over EGL: Mesa llvmpipe here, any EGL GPU elsewhere",
            ".runners.gl"),
    Runtime("wgpu", ("wgsl",), False, True, "wgpu-py over Vulkan: Mesa lavapipe here", ".runners.wgpu_runner"),
    Runtime("webgl1", ("es100",), True, False, "WebGL 1 in headless Chromium (SwiftShader here)"),
    Runtime("webgl2", ("es300",), True, False, "WebGL 2 in headless Chromium (SwiftShader here)"),
    Runtime("webgpu", ("wgsl",), True, True, "WebGPU in headless Chromium (SwiftShader here)"),
    Runtime("threejs", ("es300",), True, False, "three.js's WebGLRenderer in headless Chromium, the bundle's pass"),
)}

BROWSER = tuple(n for n, r in RUNTIMES.items() if r.browser)


def get(name: str) -> Runtime:
    if name not in RUNTIMES:
        raise LutaoError(f"unknown runtime {name!r}; valid: {', '.join(RUNTIMES)}")
    return RUNTIMES[name]


def runner(name: str) -> object:
    """The runner of a runtime (renderer_string(), render(program, inputs), Run for repeated
    draws); imported on demand, so a missing runtime costs only its own cells."""
    r = get(name)
    if r.browser:
        from .runners import browser
        return browser.BrowserRunner(name)
    if not r.module:
        raise LutaoError(f"runtime {name!r} names no runner module (harness/runtimes.py: Runtime.module)")
    return importlib.import_module(r.module, __package__)


def for_language(language: str, browsers: bool = True) -> list[str]:
    """The runtimes that run a target language, native first; three.js is an engine, not a
    runtime of its own language, so a conformance run leaves it out."""
    return [n for n, r in RUNTIMES.items() if language in r.languages and (browsers or not r.browser)
            and n != "threejs"]
