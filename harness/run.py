"""`lutao run`, the README's main job: build, bake, quick matrix, quick bench and stability, report."""

from __future__ import annotations

import time
from pathlib import Path

from . import assets
from .bake_cmd import bake
from .matrix import expectations
from .matrix.cells import expand
from .matrix.runner import run_matrix
from .matrix.shards import run_info
from .report import render
from .toolchain.build import build


def run(out: Path, with_bench: bool = True) -> int:
    t0 = time.perf_counter()
    if assets.REPO_ROOT is not None:
        res = build(assets.REPO_ROOT)
        print(f"[1/5] build: {len(res.outputs)} shaders ({res.cached} cached), every one validated")
    else:
        # An installed lutao runs the programs its wheel carries (built and checked when it was made).
        print(f"[1/5] build: lutao's packaged programs in {assets.ROOT} (`lutao build --out DIR` rebuilds them)")
    for enc, fmt in (("paper", "rgba8"), ("normalized", "rgba8"), ("biased", "rgba8"), ("signed", "rgba16f")):
        p = bake(str(out / "luts" / f"lut_{enc}_{fmt}{'.exr' if fmt == 'rgba16f' else '.png'}"), enc, fmt, 0, 16, 16)
    print(f"[2/5] bake: LUTs in {p.parent}")
    cells = expand(True)
    # The main job owns out/matrix: each `make run` replaces the last one's (kept as .prev).
    s = run_matrix(out / "matrix", cells, resume=False, force=True, run_info=run_info(cells, cells, (1, 1)))
    outcome = expectations.judge(s.records)
    print("[3/5] matrix --quick: " + ", ".join(f"{k} {v}" for k, v in s.counts.items() if v))
    for line in outcome.lines():
        print("      " + line)
    if with_bench:
        from .bench import bench, stability
        b = bench.run(out, quick=True)
        print(f"[4/5] bench --quick: {len(b)} timings; stability --quick: ", end="")
        st = stability.run(out, quick=True)
        print(f"{len(st)} sweeps")
    from .phones import cost, estimate
    why = estimate.unavailable()
    if why:
        print(f"      cost: skipped, {why}")
    else:
        rows = cost.run(out / "cost")
        print(f"      cost: {len(rows)} programs on lima and ir3 --gpu 330 -> {out / 'cost' / cost.FILE}")
    page, summary = render(out)
    print(f"[5/5] report: {page}\n      summary: {summary}\n(done in {time.perf_counter() - t0:.0f} s)")
    return 0 if outcome.clean else 1
