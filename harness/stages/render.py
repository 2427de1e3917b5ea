"""Stage 2: draw a generated program on the runtime its target names, and read the image back."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import numpy as np

from .. import REPO_ROOT, programs, targets
from ..runners.common import DrawInputs, Program


def runner(runtime: str) -> ModuleType:
    """The runner module of a runtime; imported on demand, so a missing runtime costs only its cells."""
    if runtime == "gl":
        from ..runners import gl
        return gl
    from ..runners import wgpu_runner
    return wgpu_runner


def renderer(runtime: str) -> str:
    """The renderer's own name (GL_RENDERER, the Vulkan adapter); raises LutaoError when absent."""
    return runner(runtime).renderer_string()


def run_class(runtime: str) -> type:
    """The runner's class for repeated draws of one program (bench): GLRun or WgpuRun."""
    return runner(runtime).Run


def draw(program: Program, inputs: DrawInputs) -> np.ndarray:
    """One pass; the AO channel (H, W), row 0 = bottom."""
    return runner(program.target.runtime).render(program, inputs)[..., 0]


def draw_variant(shader: str, variant: str, target: str, inputs: DrawInputs, root: Path = REPO_ROOT) -> np.ndarray:
    """A shader variant as generated for `target` under `root` (the repository or a build folder)."""
    targets.get(target)
    return draw(programs.load(shader, variant, target, root), inputs)
