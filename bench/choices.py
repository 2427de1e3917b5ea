"""What each AO program a user may export costs, measured: accuracy and browser frame time, and the
default export it implies -- the most accurate program not slower than the original in the browser.

Writes harness/export/choices.json (committed; the bundles' READMEs quote it line by line).

    .venv/bin/python bench/choices.py [--rounds 7] [--resolution 640x360]

Accuracy: the bench's headline score (structural error against ray-cast ground truth, lower is
better), mean and worst of the five scenes at 96x96, the GPU images of Mesa's llvmpipe. Time: the AO
program plus the 4x4 blur the bundles run after it, in headless Chromium's WebGL 2 (SwiftShader
here), interleaved rounds, median, wall clock with a read-back, beside the timer query.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness import tools  # noqa: E402
from harness.bench import bench, browser_bench  # noqa: E402
from harness.export import bundle  # noqa: E402
from harness.files import atomic_write  # noqa: E402
from harness.stages import render  # noqa: E402

CANDIDATES = {
    "ssao_reflect": "the paper's original (figure 2)",
    "ssao_lut": "the paper's LUT (figure 6): one tile stretched over the screen, blocks after the blur",
    "ssao_lut.tiled": "the paper's LUT, tiled like the original's noise",
    "hbao": "horizon-based, 4 directions x 4 steps",
    "hbao.fast": "horizon-based, 2 x 2, directions from the noise",
    "hbao.d8": "horizon-based, 8 directions x 4 steps",
    "gtao": "ground-truth-based (visible arc), 4 slices x 4 steps",
}
ORIGINAL = "ssao_reflect"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--resolution", default="640x360")
    p.add_argument("--out", default=str(bundle.CHOICES))
    a = p.parse_args()
    w, h = (int(x) for x in a.resolution.split("x"))
    cfg = bench.config()
    scenes_, acc_res = cfg["accuracy_scenes"], tuple(cfg["accuracy_resolution"])
    gl = render.renderer("gl")
    original = browser_bench.variant_chain(ORIGINAL, blur=False)
    rows = []
    for name, doc in CANDIDATES.items():
        acc = bench.accuracy(browser_bench.variant_chain(name, blur=False), scenes_, acc_res, original, "es300", gl)
        per = {s["scene"]: s["score"] for s in acc["per_scene"]}
        rows.append({"variant": name, "doc": doc, "score": acc["error_vs_ground_truth"], "score_per_scene": per,
                     "verdict_vs_original": acc["verdict_blurred"]})
        print(f"{name:16} score {acc['error_vs_ground_truth']:.3f}", flush=True)
    times = browser_bench.time_chains({r["variant"]: browser_bench.variant_chain(r["variant"]) for r in rows},
                                      "crease", (w, h), rounds=a.rounds)
    base = times[ORIGINAL]["ms_median"]
    for r in rows:
        t = times[r["variant"]]
        r |= {"browser_ms": t["ms_median"], "browser_timer_ms": t["gpu_ms_median"], "x_original_time": t["ms_median"] / base}
        worse = [s for s, v in r["score_per_scene"].items() if v > rows[0]["score_per_scene"][s]]
        r["summary"] = (f"score {r['score']:.3f} (the original {rows[0]['score']:.3f}"
                        + (f"; worse than it on {', '.join(worse)}" if worse and r["variant"] != ORIGINAL else "")
                        + f"), {t['ms_median']:.0f} ms = {r['x_original_time']:.2f}x the original's time; {r['doc']}")
        print(f"{r['variant']:16} {t['ms_median']:6.1f} ms (timer {t['gpu_ms_median']}), x{r['x_original_time']:.2f}")
    eligible = [r for r in rows if r["browser_ms"] <= base]
    default = min(eligible, key=lambda r: r["score"])["variant"]
    browser_name = "SwiftShader" if "SwiftShader" in times[ORIGINAL]["renderer"] else times[ORIGINAL]["renderer"]
    chromium = times[ORIGINAL]["renderer"].rsplit("(Chromium ", 1)[-1].rstrip(")")
    measured = (f"score: error vs ray-cast ground truth, lower is better, mean of {len(scenes_)} scenes at "
                f"{acc_res[0]}x{acc_res[1]}, {gl.split(' (')[0]}; time: the program + blur at {w}x{h}, WebGL 2 on "
                f"{browser_name} (Chromium {chromium}), median of {a.rounds} rounds; bench/choices.py")
    data = {"default": default, "rule": "the most accurate program whose browser time is not above the original's",
            "measured": measured, "tools": tools.versions(), "choices": rows}
    atomic_write(a.out, json.dumps(data, indent=1) + "\n")
    print(f"default: {default}; {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
