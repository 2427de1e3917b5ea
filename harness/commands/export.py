"""`lutao export`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_export(a: argparse.Namespace) -> int:
    from ..export import default_variant, export
    variant = a.variant or default_variant()
    files = export(a.engine, variant, Path(a.out), a.lut_encoding, a.force)
    print(f"exported {a.engine} bundle of {variant}: {len(files)} files in {a.out} (README.md first)")
    return 0

