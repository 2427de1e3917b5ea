"""Committed generated programs (glsl_es/, wgsl/) and their manifests, as runners load them."""

from __future__ import annotations

import functools
from pathlib import Path

from . import REPO_ROOT
from .errors import LutaoError
from .runners.common import Program
from .toolchain.reflection import StageReflection, load_manifest
from .toolchain.variants import TARGETS, output_name

RUNTIME = {"es100": "gl", "es300": "gl", "es300-naga": "gl", "wgsl": "wgpu"}


@functools.cache
def _manifest(folder: Path) -> dict[str, StageReflection]:
    path = folder / "manifest.json"
    if not path.is_file():
        raise LutaoError(f"{path} is missing; run `lutao build` first")
    return load_manifest(path)


def stage_path(root: Path, shader: str, variant: str, target: str, stage: str) -> Path:
    return root / output_name(shader, variant, target, stage)


def load(shader: str, variant: str, target: str, root: Path = REPO_ROOT, frag_override: Path | None = None,
         ) -> Program:
    """fullscreen (vertex) + shader.variant (fragment) for one target, exactly as committed.

    `frag_override` swaps in another fragment file (tests plant bugs in a copy) with the same manifest.
    """
    if target not in TARGETS:
        raise LutaoError(f"unknown target {target!r}; valid targets: {', '.join(TARGETS)}")
    folder = root / TARGETS[target]["dir"]
    man = _manifest(folder)
    fpath = stage_path(root, shader, variant, target, "frag")
    vpath = stage_path(root, "fullscreen", "default", target, "vert")
    for p in (fpath, vpath):
        if p.name not in man:
            raise LutaoError(f"{p} is not in {folder / 'manifest.json'}; run `lutao build`")
    src = frag_override or fpath
    if not src.is_file():
        raise LutaoError(f"{src} is missing; run `lutao build`")
    return Program(target, man[vpath.name], man[fpath.name], vpath.read_text(), src.read_text())
