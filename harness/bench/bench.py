"""`lutao bench`: frame time of each variant on each renderer, floors, static cost, accuracy, claims.

Every timing is the median of several runs after a warm-up, each run timed by the wall clock around
draw + finish and by the GPU's own timer (GL timer query, WebGPU timestamps). On llvmpipe and
lavapipe the GPU is this CPU: the GL timer query returns when the draw is queued, not when it is
done (DESIGN.md: 1.4 ms by query against 258 ms by wall clock), so the wall clock is the one trusted
there; the report prints both and the ratio between them.
"""

from __future__ import annotations

import json
import statistics
import tomllib
from pathlib import Path

import numpy as np

from .. import programs, scenes
from ..matrix import execute
from ..matrix.cells import Cell
from ..matrix.compare import compare
from ..runners.common import DrawInputs, TextureInput
from ..toolchain.variants import load as load_variants
from .static_cost import static_cost

HERE = Path(__file__).parent
RUNTIMES = {"gl": "es300", "wgpu": "wgsl"}


def trusted_clock(wall_ms: float, timer_ms: float | None) -> str:
    """Which clock a timing is quoted by: the GPU timer only where it agrees with the wall clock.

    On llvmpipe the GL timer query brackets the queueing, not the rasterisation (0.2 ms against
    50 ms), so the wall clock around draw + finish is the measurement there."""
    if timer_ms is None:
        return "wall (no GPU timer)"
    if abs(timer_ms - wall_ms) <= 0.2 * wall_ms:
        return "wall, confirmed by GPU timer"
    return "wall (GPU timer does not cover the draw)"


def config() -> dict:
    return tomllib.loads((HERE / "bench.toml").read_text())


def _cell(p: dict, target: str, scene: str, res: tuple[int, int]) -> Cell:
    lut = p["shader"] == "ssao_lut"
    return Cell(p["shader"], p["variant"], target, p.get("lut_encoding") if lut else None,
                p.get("lut_format") if lut else None, "nearest" if lut else None, False, scene, res)


def _inputs(p: dict, runtime: str, scene: str, res: tuple[int, int], prev: np.ndarray | None,
            renderer_name: str) -> DrawInputs:
    w, h = res
    defines = load_variants()[p["shader"]].variants[p["variant"]].defines
    ns = int(defines.get("NOISE_SIZE", 16))
    _, gb, params = execute._scene_inputs(scene, w, h, ns)
    tex = {"_CameraDepthNormalsTexture": TextureInput(gb.encoded),
           "_NoiseTex": TextureInput(execute._noise_bytes(ns), wrap="repeat")}
    uniforms = dict(params)
    if p["shader"] in ("ssao_lut", "floor_fetch"):
        # floor_fetch reads the same LUT the paper's variant does.
        c = _cell({**p, "shader": "ssao_lut", "lut_encoding": p.get("lut_encoding", "paper"), "lut_format": p.get("lut_format", "rgba8")},
                  RUNTIMES[runtime], scene, res)
        samples = int(defines.get("SAMPLES", 16))
        tex["_SampleTex"] = execute._upload(c, execute.lut_for(c, samples, renderer_name, ns))
    if prev is not None:
        tex["_AOTex"] = TextureInput(np.ascontiguousarray(prev.astype(np.float32)))
        ph, pw = prev.shape[:2]
        uniforms["_AOTexelSize"] = (1.0 / pw, 1.0 / ph, float(pw), float(ph))
    if p.get("scale"):
        # The AO pass of a half-resolution variant: same noise density per screen pixel.
        uniforms["_NoiseFactor"] = float(uniforms["_NoiseFactor"]) * p["scale"]
    return DrawInputs(w, h, tex, uniforms)


def _run_cls(runtime: str):
    if runtime == "gl":
        from ..runners.gl import GLRun
        return GLRun
    from ..runners.wgpu_runner import WgpuRun
    return WgpuRun


def _pass_res(p: dict, res: tuple[int, int]) -> tuple[int, int]:
    s = p.get("scale", 1.0)
    return (max(1, int(res[0] * s)), max(1, int(res[1] * s)))


def render_passes(passes: list[dict], runtime: str, scene: str, res: tuple[int, int], renderer_name: str,
                  ) -> np.ndarray:
    prev = None
    for p in passes:
        prog = programs.load(p["shader"], p["variant"], RUNTIMES[runtime])
        run = _run_cls(runtime)(prog, _inputs(p, runtime, scene, _pass_res(p, res), prev, renderer_name))
        try:
            run.draw()
            prev = run.read()
        finally:
            run.release()
    assert prev is not None
    return prev


def time_passes(passes: list[dict], runtime: str, scene: str, res: tuple[int, int], runs: int,
                renderer_name: str) -> dict[str, float | None]:
    """Median over runs of the summed passes, by wall clock and by the GPU timer."""
    prev = None
    walls = np.zeros(runs)
    timers: list[float] | None = [0.0] * runs
    for p in passes:
        prog = programs.load(p["shader"], p["variant"], RUNTIMES[runtime])
        run = _run_cls(runtime)(prog, _inputs(p, runtime, scene, _pass_res(p, res), prev, renderer_name))
        try:
            run.timed_draw()                  # warm-up: compile, upload, first-touch
            for i in range(runs):
                w, t = run.timed_draw()
                walls[i] += w
                if t is None or timers is None:
                    timers = None
                else:
                    timers[i] += t
            prev = run.read()
        finally:
            run.release()
    return {"ms_median": float(np.median(walls)), "ms_min": float(walls.min()), "ms_max": float(walls.max()),
            "timer_query_ms": float(statistics.median(timers)) if timers else None}


def accuracy(passes: list[dict], scenes_: list[str], res: tuple[int, int], original: list[dict],
             renderer_name: str) -> dict[str, float]:
    gts, origs = [], []
    for sc in scenes_:
        s, gb, _ = execute._scene_inputs(sc, *res)
        img = render_passes(passes, "gl", sc, res, renderer_name)[..., 0]
        ref = render_passes(original, "gl", sc, res, renderer_name)[..., 0]
        gt = scenes.ground_truth(s, *res)
        gts.append(compare(img, gt.ao.astype(np.float32), 0.1, 0.05, gb.mask)["mean"])
        origs.append(compare(img, ref, 0.1, 0.05, gb.mask)["mean"])
    return {"error_vs_ground_truth": float(np.mean(gts)), "error_vs_original": float(np.mean(origs))}


def _samples(passes: list[dict]) -> int:
    p = passes[0]
    return int(load_variants()[p["shader"]].variants[p["variant"]].defines.get("SAMPLES", 16))


def _fetch_floor(cfg: dict, algorithm: str, n: int) -> dict:
    name = cfg["floors"]["fetch"].get(f"{algorithm}-{n}")
    return {"shader": "floor_fetch", "variant": name}


def run(out: Path, quick: bool = False) -> list[dict]:
    cfg = config()
    out.mkdir(parents=True, exist_ok=True)
    variants = [v for v in cfg["variant"] if v.get("quick") or not quick]
    resolutions = [tuple(r) for r in (cfg["quick_resolutions"] if quick else cfg["resolutions"])]
    runs = cfg["quick_runs"] if quick else cfg["runs"]
    acc_scenes = cfg["quick_accuracy_scenes"] if quick else cfg["accuracy_scenes"]
    acc_res = tuple(cfg["accuracy_resolution"])
    original = next(v for v in cfg["variant"] if v["name"] == "original")["passes"]
    records: list[dict] = []
    renderers = {}
    for runtime in RUNTIMES:
        try:
            renderers[runtime] = execute.renderer(runtime)
        except Exception as e:  # a missing runtime is a skip with its reason, not a crash
            records.append({"runtime": runtime, "status": "unsupported", "explanation": str(e)})
    gl_name = renderers.get("gl", "")
    acc_cache: dict[str, dict] = {}
    for runtime, rname in renderers.items():
        for res in resolutions:
            floors = {"empty": time_passes([cfg["floors"]["empty"]], runtime, "crease", res, runs, rname)}
            for v in variants:
                n = _samples(v["passes"])
                key = f"fetch-{v['algorithm']}-{n}"
                if key not in floors:
                    floors[key] = time_passes([_fetch_floor(cfg, v["algorithm"], n)], runtime, "crease", res, runs, rname)
                try:
                    t = time_passes(v["passes"], runtime, "crease", res, runs, rname)
                except execute.Unsupported as e:
                    records.append({"variant": v["name"], "runtime": runtime, "renderer": rname,
                                    "resolution": list(res), "status": "unsupported", "explanation": str(e)})
                    continue
                sc = [static_cost(p["shader"], p["variant"]) for p in v["passes"]]
                if v["name"] not in acc_cache and "gl" in renderers:
                    acc_cache[v["name"]] = accuracy(v["passes"], acc_scenes, acc_res, original, gl_name)
                rec = {"variant": v["name"], "algorithm": v["algorithm"], "samples": n, "renderer": rname,
                       "runtime": runtime, "resolution": list(res), **t, "clock": trusted_clock(t["ms_median"], t["timer_query_ms"]),
                       "runs": runs, "floor_empty_ms": floors["empty"]["ms_median"],
                       "floor_fetch_ms": floors[key]["ms_median"],
                       "fetch_bound_ratio": t["ms_median"] / floors[key]["ms_median"],
                       "static_alu": sum(s["static_alu"] for s in sc), "static_fetches": sum(s["static_fetches"] for s in sc),
                       "static_alu_per_iteration": sc[0]["static_alu_per_iteration"],
                       "static_fetches_per_iteration": sc[0]["static_fetches_per_iteration"],
                       "paper": bool(v.get("paper")), "beyond_paper": bool(v.get("beyond")), "doc": v.get("doc", ""),
                       **acc_cache.get(v["name"], {}), "accuracy_scenes": acc_scenes,
                       "accuracy_resolution": list(acc_res)}
                records.append(rec)
    (out / "bench.json").write_text(json.dumps(records, indent=1) + "\n")
    from .chart import claims, pareto
    pareto(records, out)
    claims(records, out)
    return records

