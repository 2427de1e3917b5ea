"""The whole frame (the scene + its AO) on a heavy scene, lutao beside its peers, in their engines.

A 128x128-segment ground and 400 instanced spheres (about 0.2 M triangles; bench/web/heavy_frame.js
builds the same arrays in both engines), at 640x360 by default, drawn in headless Chromium:

- three.js 0.187: the scene alone (RenderPass into a target with a float DepthTexture), lutao reading
  that depth (the README's path: no second scene render), lutao rendering its own normals and depth
  (`depthSource: 'own'`), N8AO (draws the scene itself), GTAOPass (its own G-buffer render);
- Babylon.js 9.35: the scene alone, lutao on the scene's PrePassRenderer, lutao on its own depth
  render, SSAO2RenderingPipeline (ssaoRatio 1, blurRatio 1).

Each entry has its own WebGL context; every round times every entry once (the order rotated each
round) by two clocks: the wall clock around `frames` frames and a 1-pixel read-back that waits for
them, and the timer query (EXT_disjoint_timer_query_webgl2) where the browser has it (SwiftShader has
not). Medians of the rounds. A benchmark, not a test: it prints a table and writes OUT/heavy_frame.json.

    .venv/bin/python bench/heavy_frame.py [--out out] [--rounds 7] [--frames 2] [--resolution 640x360]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from harness.commands.scenes import parse_resolution
from harness.errors import LutaoError

WEB = Path(__file__).with_name("web")
ENTRIES = {
    "three": [("scene alone", "scene"), ("lutao (composer's depth)", "lutao"), ("lutao (own render)", "lutao-own"),
              ("N8AO", "n8ao"), ("GTAOPass", "gtao")],
    "babylon": [("scene alone", "scene"), ("lutao (prepass)", "lutao"), ("lutao (own render)", "lutao-own"),
                ("SSAO2", "ssao2")],
}
BUNDLE = {"three": "threejs", "babylon": "babylonjs"}


def run(res: tuple[int, int], rounds: int, frames: int, scene: dict) -> dict:
    from harness.export import default_variant, export
    from harness.runners import browser
    out = {}
    with tempfile.TemporaryDirectory(prefix="lutao-heavy-") as tmp:
        root = Path(tmp)
        for f in ("heavy_frame.html", "heavy_frame.js"):
            shutil.copy(WEB / f, root / f)
        for engine, b in BUNDLE.items():
            export(b, default_variant(), root / engine, None, True)
        s = browser.session()
        s.mount(root)
        page = s.browser.new_page()
        try:
            page.goto(f"http://127.0.0.1:{s.server.server_address[1]}/bundle/heavy_frame.html")
            page.wait_for_function("window.lutaoHeavyReady === true", timeout=600_000)
            renderer = page.evaluate("(() => { const c = document.createElement('canvas').getContext('webgl2');"
                                     "const i = c.getExtension('WEBGL_debug_renderer_info');"
                                     "return c.getParameter(i ? i.UNMASKED_RENDERER_WEBGL : c.RENDERER); })()")
            spec = {"width": res[0], "height": res[1], **scene}
            for engine, entries in ENTRIES.items():
                r = page.evaluate("(a) => window.lutaoHeavyTime(a)", {
                    "spec": spec, "engine": engine, "rounds": rounds, "frames": frames,
                    "entries": [{"name": n, "kind": k, "base": f"/bundle/{engine}/"} for n, k in entries]})
                base = r["wall"]["scene alone"]
                rows = {}
                for n, _ in entries:
                    wall, gpu = r["wall"][n], r["gpu"][n]
                    rows[n] = {"frame_ms_median": statistics.median(wall), "frame_ms": wall,
                               "over_scene_ms_median": statistics.median(a - b for a, b in zip(wall, base, strict=True)),
                               "gpu_ms_median": statistics.median(gpu) if gpu else None}
                out[engine] = {"entries": rows, "triangles": r["triangles"]}
        finally:
            page.close()
    return {"renderer": renderer, "resolution": list(res), "rounds": rounds, "frames_per_round": frames,
            "scene": scene, "engines": out}


def markdown(r: dict) -> list[str]:
    w, h = r["resolution"]
    lines = [f"Whole frame on the heavy scene ({next(iter(r['engines'].values()))['triangles']:,} triangles), "
             f"{w}x{h}, {r['renderer']}, {r['rounds']} interleaved rounds of {r['frames_per_round']} frames, medians:", "",
             "| engine | entry | frame ms (wall) | over the scene alone ms | GPU timer ms |", "|---|---|---|---|---|"]
    for engine, e in r["engines"].items():
        for n, row in e["entries"].items():
            gpu = "n/a (no timer query)" if row["gpu_ms_median"] is None else f"{row['gpu_ms_median']:.1f}"
            lines.append(f"| {engine} | {n} | {row['frame_ms_median']:.1f} | {row['over_scene_ms_median']:+.1f} | {gpu} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--frames", type=int, default=2)
    p.add_argument("--resolution", default="640x360")
    p.add_argument("--instances", type=int, default=400)
    a = p.parse_args(argv)
    try:
        res = parse_resolution(a.resolution)
        r = run(res, a.rounds, a.frames, {"grid": 128, "rings": 12, "segments": 16, "instances": a.instances})
    except LutaoError as e:
        print(f"heavy_frame: {e}", file=sys.stderr)
        return e.exit_code
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "heavy_frame.json").write_text(json.dumps(r, indent=1) + "\n")
    print("\n".join(markdown(r)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
