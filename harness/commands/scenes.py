"""`lutao scenes export` and `lutao score`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import LutaoError


def cmd_scenes_export(a: argparse.Namespace) -> int:
    from .. import scenes
    from ..scenes.export import export
    names = a.scene or scenes.list_scenes()
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise LutaoError(f"--scene {', '.join(twice)} is given twice; give each scene once")
    w, h = parse_resolution(a.resolution)
    files = [f for n in names for f in export(scenes.load(n), w, h, Path(a.out))]
    print(f"exported {len(names)} scenes at {w}x{h}: {len(files)} files in {a.out}")
    return 0


def cmd_score(a: argparse.Namespace) -> int:
    from ..score_cmd import run
    print(run(a.image, a.scene, parse_resolution(a.resolution) if a.resolution else None, a.json))
    return 0


def parse_resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
        if w < 1 or h < 1 or w * h > 4096 * 4096:
            raise ValueError
    except ValueError:
        raise LutaoError(f"--resolution {text!r}: give WxH, each >= 1, at most 4096x4096, e.g. 1280x720") from None
    return w, h
