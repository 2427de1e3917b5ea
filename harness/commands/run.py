"""`lutao run`: the main job: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_run(a: argparse.Namespace) -> int:
    from ..files import ready_out
    from ..run import run
    return run(ready_out(Path(a.out)))     # before the build, the bake and the matrix, not after

