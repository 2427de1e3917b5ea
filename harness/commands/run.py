"""`lutao run`: the main job: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_run(a: argparse.Namespace) -> int:
    from ..run import run
    return run(Path(a.out))

