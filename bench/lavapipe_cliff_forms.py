"""What lavapipe does with the original's 16-sample loop, measured by rewriting one thing at a time.

Debian's Mesa is a release build: NIR_DEBUG and GALLIVM_DEBUG print nothing, so the driver's own
dumps are not available here, and GALLIVM_PERF's switches (no_aos_sampling, no_quad_lod, nopt) move
the looped shader by under 15%. What naga's WGSL of the original does inside its loop is visible in
the source: the 16-entry kernel is a function-local array re-initialised on every iteration and
indexed by the loop counter, and the noise fetch is repeated per iteration. This script writes four
forms of the same program into a temporary build root -- the array initialised once before the
loop, a module-scope `const` array, the kernel vector chosen by selects (no array at all), and
lutao's SPIR-V unroll (`wgsl-unroll`) -- checks each image is bit-identical to naga's, and times
them on the wgpu runtime (median of N after a warm-up, wall clock and the render pass's timestamps).

    .venv/bin/python bench/lavapipe_cliff_forms.py [--runs 7] [--resolution 1920x1080]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from harness import programs
from harness.assets import ROOT as REPO_ROOT
from harness.bench.bench import trusted_clock
from harness.commands.scenes import parse_resolution
from harness.errors import LutaoError
from harness.stages import inputs, render

INIT = re.compile(r"            local = (array<vec3<f32>, 16>\((.*?)\));\n")
DECL = "    var local: array<vec3<f32>, 16>;\n"


def forms(src: str) -> dict[str, str]:
    """naga's WGSL of ssao_reflect and the three rewrites, each changing one thing."""
    m = INIT.search(src)
    if m is None or DECL not in src or "local[_e110]" not in src:
        raise LutaoError("wgsl/ssao_reflect.wgsl no longer has the in-loop kernel array this script rewrites")
    arr, vecs = m.group(1), re.findall(r"vec3<f32>\([^)]*\)", m.group(2))
    no_init = src.replace(m.group(0), "")
    sel = "".join(f"    v = select(v, {v}, i == {k}i);\n" for k, v in enumerate(vecs) if k)
    return {
        "naga (array re-initialised in the loop)": src,
        "array initialised once, before the loop": no_init.replace(DECL, f"    var local: array<vec3<f32>, 16> = {arr};\n"),
        "module-scope const array": f"const KERNEL = {arr};\n" + no_init.replace(DECL, "").replace("local[_e110]",
                                                                                                  "KERNEL[_e110]"),
        "no array: kernel vector by 15 selects": (f"fn kernel_at(i: i32) -> vec3<f32> {{\n    var v = {vecs[0]};\n{sel}"
                                                  "    return v;\n}\n" + no_init.replace(DECL, "").replace(
                                                      "local[_e110]", "kernel_at(_e110)")),
    }


def time_program(prog: programs.Program, d: inputs.DrawInputs, runs: int) -> tuple[dict, np.ndarray]:
    run = render.run_class("wgpu")(prog, d)
    try:
        run.timed_draw()
        walls, gpus = zip(*(run.timed_draw() for _ in range(runs)), strict=True)
        img = run.read()[..., 0]
    finally:
        run.release()
    wall = sorted(walls)[len(walls) // 2]
    gpu = None if None in gpus else sorted(gpus)[len(gpus) // 2]
    return {"ms_median": wall, "gpu_ms_median": gpu, "clock": trusted_clock(wall, gpu)}, img


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--resolution", default="1920x1080")
    a = p.parse_args(argv)
    try:
        res = parse_resolution(a.resolution)
        d = inputs.draw_inputs(inputs.scene_inputs("crease", *res))
        rows, ref = [], None
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            for f in ("glsl_es", "wgsl"):
                shutil.copytree(REPO_ROOT / f, root / f)
            src = (REPO_ROOT / "wgsl" / "ssao_reflect.wgsl").read_text()
            for label, text in [*forms(src).items(), ("unrolled in SPIR-V (wgsl-unroll)", None)]:
                if text is None:
                    prog = programs.load("ssao_reflect", "default", "wgsl-unroll")
                else:
                    (root / "wgsl" / "ssao_reflect.wgsl").write_text(text)
                    prog = programs.load("ssao_reflect", "default", "wgsl", root)
                    prog = programs.Program(prog.target, prog.vert, prog.frag, prog.vert_src, text, prog.contract)
                t, img = time_program(prog, d, a.runs)
                ref = img if ref is None else ref
                rows.append({"form": label, **t, "max_abs_diff_vs_naga": float(np.abs(img - ref).max())})
                print(f"{label:42} {t['ms_median']:8.1f} ms  GPU {t['gpu_ms_median'] or float('nan'):8.1f} ms  "
                      f"image max |diff| {rows[-1]['max_abs_diff_vs_naga']:.1e}")
        print(json.dumps({"resolution": list(res), "runs": a.runs, "renderer": render.renderer("wgpu"),
                          "rows": rows}, indent=1))
    except LutaoError as e:
        print(f"lavapipe_cliff_forms: {e}", file=sys.stderr)
        return e.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
