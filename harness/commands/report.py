"""`lutao report`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_report(a: argparse.Namespace) -> int:
    from ..report import render
    page, summary = render(Path(a.out))
    print(f"report: {page}\nsummary: {summary}")
    return 0

