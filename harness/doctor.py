"""`lutao doctor`: each external tool and runtime, its version, or the command that installs it."""

from __future__ import annotations

import os
from dataclasses import dataclass

from . import tools
from .errors import LutaoError
from .toolchain import validate

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")


@dataclass
class Finding:
    name: str
    ok: bool
    detail: str      # version or renderer string when ok, install command otherwise
    required: bool = True
    untested: str = ""   # the version lutao is tested with, when the one found is another


def _split_sampler_pass() -> Finding:
    path = tools.find("spirv-opt")
    if not path:
        return Finding("spirv-opt --split-combined-image-sampler", False, tools.TOOLS["spirv-opt"].install)
    import subprocess
    res = subprocess.run([path, "--help"], capture_output=True, text=True)
    ok = "--split-combined-image-sampler" in res.stdout
    return Finding("spirv-opt --split-combined-image-sampler", ok,
                   tools.version("spirv-opt") if ok else "needs SPIRV-Tools 2025.x: " + tools.TOOLS["spirv-opt"].install)


def egl_renderer() -> str:
    from .runners.gl import renderer_string
    return renderer_string()


def vulkan_adapter() -> str:
    from .runners.wgpu_runner import renderer_string
    return renderer_string()


def _phone_compilers() -> list[Finding]:
    """Mesa's lima and ir3 compilers (`lutao cost`); optional: only the phones' cost columns need them."""
    from .phones import compilers
    out = []
    for name, what in (("lima_compiler", "Mali-400, Galaxy Note 2"), ("ir3_compiler", "Adreno 330, Galaxy Note 3")):
        try:
            path = compilers.executable(name)
            out.append(Finding(f"{name} ({what})", True, f"{compilers.build_info()}: {path}", required=False))
        except LutaoError as e:
            out.append(Finding(f"{name} ({what})", False, f"optional, for `lutao cost`: {e}", required=False))
    return out


def _browser() -> list[Finding]:
    """Headless Chromium and its three runtimes (the matrix's browser cells, the bundles' tests)."""
    from .runners import browser
    out = []
    for rt in browser.RUNTIMES:
        try:
            out.append(Finding(f"browser {rt} (Playwright + Chromium)", True, browser.renderer_string(rt)))
        except LutaoError as e:
            out.append(Finding(f"browser {rt} (Playwright + Chromium)", False, f"{e} -- {browser.INSTALL}"))
    return out


def _npm() -> Finding:
    """The engines' npm packages (the browser paths): installed on first use, so only npm is needed."""
    import shutil

    from . import npm
    where = npm.folder() / "node_modules"
    if (npm.folder() / ".lutao-installed").is_file():
        return Finding("npm packages (three, babylonjs, n8ao)", True, str(where), required=False)
    if shutil.which("npm"):
        return Finding("npm packages (three, babylonjs, n8ao)", True, f"installed into {where} on first use",
                       required=False)
    return Finding("npm packages (three, babylonjs, n8ao)", False, f"optional, for the browser paths: {npm.INSTALL}",
                   required=False)


def check() -> list[Finding]:
    out = []
    for name in ("glslangValidator", "spirv-cross", "naga", "spirv-as", "spirv-dis", "spirv-val"):
        path = tools.find(name)
        out.append(Finding(name, path is not None, f"{tools.version(name)} ({path})" if path else tools.TOOLS[name].install,
                           untested="" if not path or tools.tested(name) else tools.TOOLS[name].tested))
    out.insert(1, _split_sampler_pass())
    tint = validate.tint_path()
    out.append(Finding("tint (second WGSL validator)", tint is not None,
                       tint or "optional: not on PyPI/apt; WGSL is then validated by naga only", required=False))
    out += _phone_compilers()
    out.append(_npm())
    out += _browser()
    for name, fn, hint in (("EGL (moderngl)", egl_renderer, "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"),
                           ("Vulkan adapter (wgpu)", vulkan_adapter,
                            f"VK_ICD_FILENAMES={os.environ['VK_ICD_FILENAMES']} chooses the driver: check that file, or unset it"
                            if os.environ.get("VK_ICD_FILENAMES") else "apt-get install mesa-vulkan-drivers libvulkan1")):
        try:
            out.append(Finding(name, True, fn()))
        except LutaoError as e:
            out.append(Finding(name, False, f"{' '.join(str(e).split())[:300]} -- {hint}"))   # one line per finding
    return out


def report(findings: list[Finding]) -> tuple[str, bool]:
    width = max(len(f.name) for f in findings)
    lines = []
    for f in findings:
        mark = ("ok  " if not f.untested else "warn") if f.ok else ("MISS" if f.required else "skip")
        lines.append(f"{mark} {f.name:<{width}}  {f.detail}"
                     + (f"  -- lutao is tested with {f.untested}: outputs may differ from the committed ones" if f.untested else ""))
    ok = all(f.ok or not f.required for f in findings)
    if not ok:
        lines.append("\nInstall what is missing with the commands above, or run `bash scripts/setup.sh`.")
    return "\n".join(lines), ok

