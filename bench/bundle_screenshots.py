"""Screenshots and per-frame times of each bundle's README code in a user's own scene (the test
scenes of tests/web/), headless Chromium, as a new user would see them: docs/screenshots/*.png and
docs/screenshots/frames.json.

    .venv/bin/python bench/bundle_screenshots.py [--size 800x600] [--frames 7]

A frame is the README's whole animation-frame callback (the user's scene, then lutao's passes),
timed by the wall clock around it and a one-pixel read of the canvas that waits for the GPU; the
median of --frames frames after two warm-up frames.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.files import atomic_path, atomic_write  # noqa: E402
from tests import bundle_pages as bp  # noqa: E402

PAGES = {"webgl2": ("webgl", "webgl_scene.js", ""), "webgl1": ("webgl", "webgl_scene.js", "&gl=1"),
         "webgpu": ("webgpu", "webgpu_scene.js", ""), "threejs": ("threejs", "three_scene.js", ""),
         "babylonjs": ("babylonjs", "babylon_scene.js", "")}


def _png(path: Path, rgb: np.ndarray) -> None:
    with atomic_path(path) as tmp:
        oiio.ImageBuf(np.ascontiguousarray(rgb[::-1])).write(str(tmp))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="800x600")
    p.add_argument("--frames", type=int, default=7)
    p.add_argument("--out", default=str(ROOT / "docs" / "screenshots"))
    a = p.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    out = Path(a.out)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (engine, scene, extra) in PAGES.items():
            work = Path(tmp) / name
            bundle = bp.export(work, engine)
            page = bp.open_page(bp.page_folder(work, bundle, scene), f"?w={w}&h={h}{extra}", viewport=(w, h))
            try:
                for _ in range(2):
                    page.step()
                times = []
                for _ in range(a.frames):
                    t0 = time.perf_counter()
                    page.step()
                    page.js("(async () => { await lutaoTest.pixels(); })()")
                    times.append((time.perf_counter() - t0) * 1000)
                _png(out / f"{name}-composited.png", page.canvas()[..., :3])
                ao = page.image("ao_blurred")[..., 0]
                _png(out / f"{name}-ao.png", np.repeat(np.round(ao * 255).astype(np.uint8)[..., None], 3, axis=2))
                renderer = page.js("navigator.userAgent")
                results[name] = {"ms_per_frame_median": statistics.median(times), "ms": times, "size": [w, h],
                                 "variant": page.js("lutaoDebug.instances[0].contract.ssao"), "user_agent": renderer}
                print(f"{name:10} {statistics.median(times):7.1f} ms per frame at {w}x{h}", flush=True)
            finally:
                page.close()
    atomic_write(out / "frames.json", json.dumps({"renderer": "SwiftShader (headless Chromium, no GPU)",
                                                 "pages": results}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
