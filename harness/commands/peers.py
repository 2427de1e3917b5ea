"""`lutao peers`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_peers(a: argparse.Namespace) -> int:
    from ..files import ready_out
    from ..peers import compare
    out = ready_out(Path(a.out))       # before minutes of measuring, not after
    data = compare.measure(a.quick, progress=lambda line: print(line, flush=True))
    files = compare.write(data, out)
    for c in compare.claim(data):
        print(f"{c['engine']}: {c['lutao']} ahead of every peer? " + ("yes" if c["ahead_of_every_peer"] else
                                                                     "no: " + "; ".join(c["reasons"])))
    print("peers: " + ", ".join(str(f) for f in files))
    return 1 if data["geometry_failed"] else 0

