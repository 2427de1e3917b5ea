"""Why the original falls off a cliff on lavapipe between 8 and 16 samples: the same WGSL program with
its loop left to the driver (`wgsl`) and unrolled in SPIR-V with the kernel folded into constants
(`wgsl-unroll`), timed at 1920x1080 on the wgpu runtime (median of 7 after a warm-up, wall clock
around draw + finish, and the render pass's GPU timestamps).

    .venv/bin/python bench/unroll_cliff.py [--runs 7] [--resolution 1920x1080]
"""

from __future__ import annotations

import argparse
import json
import sys

from harness import programs
from harness.bench.bench import trusted_clock
from harness.commands.scenes import parse_resolution
from harness.errors import LutaoError
from harness.stages import inputs, render


def time_program(variant: str, target: str, res: tuple[int, int], runs: int) -> dict:
    prog = programs.load("ssao_reflect", variant, target)
    run = render.run_class(prog.target.runtime)(prog, inputs.draw_inputs(inputs.scene_inputs("crease", *res)))
    try:
        run.timed_draw()
        walls, gpus = zip(*(run.timed_draw() for _ in range(runs)), strict=True)
    finally:
        run.release()
    wall = sorted(walls)[len(walls) // 2]
    gpu = None if None in gpus else sorted(gpus)[len(gpus) // 2]
    return {"variant": variant, "target": target, "ms_median": wall, "gpu_ms_median": gpu,
            "clock": trusted_clock(wall, gpu)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--resolution", default="1920x1080")
    a = p.parse_args(argv)
    try:
        if a.runs < 1:
            raise LutaoError(f"--runs {a.runs}: give at least 1")
        res = parse_resolution(a.resolution)
        print(f"renderer: {render.renderer('wgpu')}")
        rows = [time_program(v, t, res, a.runs) for v in ("s4", "s8", "default", "s32")
                for t in ("wgsl", "wgsl-unroll")]
    except LutaoError as e:
        print(f"unroll_cliff: {e}", file=sys.stderr)
        return e.exit_code
    for r in rows:
        gpu = "-" if r["gpu_ms_median"] is None else f"{r['gpu_ms_median']:.1f}"
        print(f"{r['variant']:8} {r['target']:12} {r['ms_median']:8.1f} ms wall, {gpu:>8} ms GPU  ({r['clock']})")
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
