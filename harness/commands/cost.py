"""`lutao cost`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import assets


def cmd_cost(a: argparse.Namespace) -> int:
    from ..phones import compilers, cost
    out = Path(a.out)
    rows = cost.run(out, Path(a.root) if a.root else assets.ROOT, set(a.program) if a.program else None)
    for r in rows:
        if "error" in r:
            print(f"{r['compiler']:4} {r['gpu']:12} {r['target']:5} {r['variant']:28} does not compile: "
                  f"{r['error'].split(': ', 1)[-1]}")
            continue
        dyn = "n/a" if r["dynamic_instructions"] is None else r["dynamic_instructions"]
        print(f"{r['compiler']:4} {r['gpu']:12} {r['target']:5} {r['variant']:28} {r['instructions']:5} instr "
              f"{r['texture_fetches']:3} fetches {r['loops']} loops {r['spills']}:{r['fills']} spills:fills "
              f"dynamic {dyn}")
    print(f"cost: {out / cost.FILE}, {out / 'cost.md'}, disassembly in {out / 'disasm'} "
          f"({compilers.build_info()})")
    return 0

