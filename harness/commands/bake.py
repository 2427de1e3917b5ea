"""`lutao bake`: lutgen's own command line: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse


def cmd_bake(a: argparse.Namespace) -> int:
    from ..bake_cmd import bake
    path = bake(a.output, a.encoding, a.format, a.seed, a.samples, a.noise_size)
    print(f"wrote {path}")
    return 0

