"""`lutao doctor`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse


def cmd_doctor(a: argparse.Namespace) -> int:
    from ..doctor import check, report
    text, ok = report(check())
    print(text)
    return 0 if ok else 3

