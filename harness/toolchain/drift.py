"""Drift: committed generated outputs against a fresh build of the same sources (`lutao build
--check`), byte for byte, in the folders a build writes (glsl_es/, wgsl/)."""

from __future__ import annotations

from pathlib import Path

from .. import targets


def _files(root: Path) -> dict[str, Path]:
    folders = sorted({t.folder for t in targets.TARGETS.values()})
    return {str(p.relative_to(root)): p for f in folders if (root / f).is_dir()
            for p in sorted((root / f).rglob("*")) if p.is_file()}


def compare(fresh: Path, committed: Path) -> list[str]:
    """One line per file that differs, is missing from `committed`, or is there but no longer built."""
    new, old = _files(fresh), _files(committed)
    lines = [f"missing: {committed / r} (the build writes it)" for r in sorted(set(new) - set(old))]
    lines += [f"stale: {committed / r} (the build no longer writes it)" for r in sorted(set(old) - set(new))]
    lines += [f"differs: {committed / r}" for r in sorted(set(new) & set(old))
              if new[r].read_bytes() != old[r].read_bytes()]
    return lines
