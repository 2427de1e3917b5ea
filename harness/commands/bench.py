"""`lutao bench` and `lutao stability`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_bench(a: argparse.Namespace) -> int:
    from ..bench import bench
    recs = bench.run(Path(a.out), quick=a.quick)
    for r in recs:
        if "ms_median" in r:
            tq = "-" if r["timer_query_ms"] is None else f"{r['timer_query_ms']:.1f}"
            print(f"{r['runtime']:5} {r['resolution'][0]}x{r['resolution'][1]:<5} {r['variant']:26} "
                  f"{r['ms_median']:8.1f} ms (min {r['ms_min']:.1f}, max {r['ms_max']:.1f}; GPU timer {tq} ms) "
                  f"x{r['fetch_bound_ratio']:.2f} of fetch floor, error vs GT {r.get('error_vs_ground_truth', float('nan')):.3f}")
        else:
            print(f"{r['runtime']} {r.get('variant', '')}: {r['status']}: {r['explanation']}")
    from ..bench.chart import fastest_at_original_accuracy, speedup_text
    for d in fastest_at_original_accuracy([r for r in recs if "ms_median" in r], bench.config()["score_tolerance"]):
        res = "x".join(map(str, d["resolution"]))
        bm = d["best_mean"]
        print(f"{d['runtime']:5} {res:9} fastest at the original's accuracy on every scene: "
              + (f"{d['best']} {speedup_text(d['speedup'])}" if d["best"] else
                 f"none; fastest {d['fastest']} {speedup_text(d['fastest_speedup'])} at score {d['fastest_score']:.3f} "
                 f"against {d['original_score']:.3f}")
              + (f"; at the mean score: {bm['variant']} {speedup_text(bm['speedup'])}" if bm else ""))
    print(f"bench: {Path(a.out) / 'bench.json'}, {Path(a.out) / 'pareto.png'}, {Path(a.out) / 'claims.md'}")
    return 0


def cmd_stability(a: argparse.Namespace) -> int:
    from ..bench import stability
    from ..files import ready_out
    data = stability.run(ready_out(Path(a.out)), quick=a.quick)     # refused before the sweep (N04), not after
    for s in data:
        print(f"{s['name']:10} boundary ({s['metric']} > {s['threshold']}): {s['boundary']}")
    print(f"stability: {Path(a.out) / 'stability.json'}, {Path(a.out) / 'stability.png'}")
    return 0

