"""Frame time in the browser: bench chains (bench.toml's pass lists) drawn in headless Chromium's
WebGL 2 through the bundles' own module, in interleaved rounds (runners/browser_page/timing.js).

Each pass's inputs are the bench's own (bench.pass_inputs: the scene's G-buffer, noise, LUT); a pass
that reads `_AOTex` takes the previous pass's output on the GPU. Two clocks: the wall clock around
the draws with a one-pixel read-back that waits for them, and the timer query where the browser has
one (SwiftShader does not). Medians of the rounds."""

from __future__ import annotations

import statistics

import numpy as np

from .. import programs
from ..runners import browser
from ..toolchain.variants import catalog
from . import bench

TARGET = "es300"


def _chain(passes: list[dict], scene: str, res: tuple[int, int], renderer_name: str) -> dict:
    out = []
    prev = None
    for p in passes:
        if p.get("timing_only"):
            continue
        prog = programs.load(p["shader"], p["variant"], TARGET)
        d = bench.pass_inputs(p, TARGET, scene, res, prev, renderer_name)
        used = {t.hlsl_name for t in prog.frag.textures}
        tex = []
        for name, t in d.textures.items():
            if name not in used:
                continue
            if name == "_AOTex":
                tex.append({"name": name, "from": len(out) - 1})
                continue
            tex.append(browser._texture(name, t))
        out.append({"program": prog.contract, "sources": {"vertex": prog.vert_src, "fragment": prog.frag_src},
                    "textures": tex, "width": d.width, "height": d.height,
                    "uniforms": {k: (list(v) if isinstance(v, tuple) else float(v)) for k, v in d.uniforms.items()}})
        # The next pass's _AOTex size and texel size follow this pass's output.
        prev = np.zeros((d.height, d.width, 4), np.float32)
    return {"passes": out}


def time_chains(chains: dict[str, list[dict]], scene: str, res: tuple[int, int], rounds: int = 7,
                frames: int = 3) -> dict[str, dict]:
    """{name: {ms_median, ms (every round), gpu_ms_median or None, renderer}} for each chain."""
    s = browser.session()
    s.page.wait_for_function("typeof window.lutaoTime === 'function'", timeout=600_000)
    renderer_name = browser.renderer_string("webgl2")
    arg = {"width": res[0], "height": res[1], "rounds": rounds, "frames": frames,
           "chains": [{"name": n, **_chain(p, scene, res, renderer_name)} for n, p in chains.items()]}
    r = s.call("lutaoTime", arg)
    out = {}
    for n in chains:
        wall = r["wall"][n]
        gpu = (r["gpu"] or {}).get(n) or []
        out[n] = {"ms_median": statistics.median(wall), "ms": wall, "gpu_ms_median": statistics.median(gpu) if gpu else None,
                  "renderer": f"{r['renderer']} ({renderer_name})", "rounds": rounds, "frames_per_round": frames}
    return out


def variant_chain(name: str, blur: bool = True) -> list[dict]:
    """The chain an exported bundle of `name` (shader[.variant]) runs for its AO: the program and the blur."""
    shader, _, variant = name.partition(".")
    v = catalog()[shader].variants[variant or "default"]
    p = {"shader": shader, "variant": variant or "default"}
    if v.lut_encodings:
        p["lut_encoding"] = v.lut_encodings[0]
    return [p] + ([{"shader": "ssao_blur", "variant": "default"}] if blur else [])
