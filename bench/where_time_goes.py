"""Where a variant's time goes: each part of it removed on its own and timed (harness/bench/ablation.toml).

`lutao bench` (full) runs this at the plan's resolution; this script runs it alone, for one variant or
another resolution, and prints the tables it writes to OUT/ablation.md and OUT/ablation.json.

    .venv/bin/python bench/where_time_goes.py [--out out] [--runs 7] [--resolution 1920x1080] [--variant original]...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from harness.bench import ablation
from harness.commands.scenes import parse_resolution
from harness.errors import LutaoError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out")
    p.add_argument("--runs", type=int, default=None, help="default: the plan's")
    p.add_argument("--resolution", default=None, help="WxH; default: the plan's")
    p.add_argument("--variant", action="append", help="a bench variant the plan ablates (repeatable)")
    a = p.parse_args(argv)
    try:
        res = parse_resolution(a.resolution) if a.resolution else None
        recs = ablation.run(Path(a.out), a.runs, res, a.variant)
    except LutaoError as e:
        print(f"where_time_goes: {e}", file=sys.stderr)
        return e.exit_code
    print("\n".join(ablation.markdown(recs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
