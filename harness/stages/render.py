"""Stage 2: draw a generated program on the runtime its target names, and read the image back."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import numpy as np

from .. import assets, programs, targets
from ..runners.common import DrawInputs, Program


def runner(runtime: str) -> ModuleType | object:
    """The runner of a runtime (harness/runtimes.py, the one registry of them)."""
    from .. import runtimes
    return runtimes.runner(runtime)


def renderer(runtime: str) -> str:
    """The renderer's own name (GL_RENDERER, the Vulkan adapter); raises LutaoError when absent."""
    return runner(runtime).renderer_string()


def run_class(runtime: str) -> type:
    """The runner's class for repeated draws of one program (bench): GLRun or WgpuRun."""
    return runner(runtime).Run


def draw(program: Program, inputs: DrawInputs, runtime: str | None = None) -> np.ndarray:
    """One pass on `runtime` (default: the target's own); the AO channel (H, W), row 0 = bottom."""
    return runner(runtime or program.target.runtime).render(program, inputs)[..., 0]


def draw_variant(shader: str, variant: str, target: str, inputs: DrawInputs, root: Path = assets.ROOT,
                 runtime: str | None = None) -> np.ndarray:
    """A shader variant as generated for `target` under `root` (the repository or a build folder)."""
    targets.get(target)
    return draw(programs.load(shader, variant, target, root), inputs, runtime)
