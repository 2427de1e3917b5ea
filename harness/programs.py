"""Generated programs (glsl_es/, wgsl/ under a build root) and their manifests, as runners load them."""

from __future__ import annotations

import functools
from pathlib import Path

from . import assets, targets
from .errors import LutaoError
from .runners.common import Program
from .toolchain.reflection import Manifest, StageReflection, read_manifest


@functools.cache
def _read(folder: Path) -> Manifest:
    path = folder / "manifest.json"
    if not path.is_file():
        raise LutaoError(f"{path} is missing; run `lutao build` first")
    return read_manifest(path)


def _manifest(folder: Path) -> dict[str, StageReflection]:
    return _read(folder).stages


def stages(target: str, root: Path | None = None) -> dict[str, StageReflection]:
    """Every stage the manifest of `target`'s folder under `root` lists (all targets sharing it)."""
    return _manifest((root or assets.root()) / targets.get(target).folder)


def _contracts(folder: Path) -> dict[str, dict]:
    progs = _read(folder).data.get("programs", {})
    if not isinstance(progs, dict):
        raise LutaoError(f"{folder / 'manifest.json'}: its `programs` is not a table; rebuild it with `lutao build`")
    return progs


def check_root(root: Path) -> None:
    """Every manifest under a programs root reads: a corrupt one is refused before any cell runs."""
    for folder in sorted({t.folder for t in targets.TARGETS.values()}):
        if (root / folder).is_dir():
            _manifest(root / folder)
            _contracts(root / folder)


def stage_path(root: Path, shader: str, variant: str, target: str, stage: str) -> Path:
    return root / targets.get(target).output_name(shader, variant, stage)


def load(shader: str, variant: str, target: str, root: Path | None = None) -> Program:
    """fullscreen (vertex) + shader.variant (fragment) for one target, as built under `root`.

    `root` is lutao's own programs (the default: the packaged or committed outputs) or any
    `lutao build --out` folder, such as a copy in which a test has planted a bug.
    """
    root = root or assets.root()
    t = targets.get(target)
    folder = root / t.folder
    m = _read(folder)
    man = m.stages
    fpath = stage_path(root, shader, variant, target, "frag")
    vpath = stage_path(root, "fullscreen", "default", target, "vert")
    for p in (fpath, vpath):
        if p.name not in man and m.user:
            # A build of the user's own shaders reads like any other, and has none of lutao's.
            raise LutaoError(f"{root}: a `{m.generator}` build of your own shaders, which has no {shader}.{variant} "
                             f"for {target} ({p.name} is not in {m.path}); this command draws lutao's own programs: "
                             "give it a build of lutao's catalog (`lutao build --out DIR`), or judge your shaders with "
                             f"`lutao matrix --programs {root}`")
        if p.name not in man:
            raise LutaoError(f"{p} is not in {folder / 'manifest.json'}; run `lutao build`")
        if not p.is_file():
            raise LutaoError(f"{p} is missing; run `lutao build`")
    contract = _contracts(folder).get(f"{shader}.{variant}.{target}")
    return Program(t, man[vpath.name], man[fpath.name], vpath.read_text(), fpath.read_text(), contract)
