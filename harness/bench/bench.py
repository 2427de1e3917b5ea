"""`lutao bench`: frame time of each variant on each renderer, floors, static cost, accuracy, claims.

Every timing is the median of several runs after a warm-up, each run timed by the wall clock around
draw + finish and by the GPU's own timer (GL timer query, WebGPU timestamps); the runs of every
variant and floor of one renderer and resolution are interleaved rounds (`time_chains`). On llvmpipe the GL
timer query covers the draw only when draws of different programs alternate, as they do here (README,
"Things a user should know"), so a GPU timer is trusted only where it agrees with the wall clock; the
report prints both.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np

from .. import assets, programs, targets, tomlfile
from ..errors import LutaoError, writing
from ..files import atomic_write
from ..phones import estimate
from ..runners.common import DrawInputs, TextureInput
from ..stages import compare, inputs, oracle, render, score, verdict
from ..toolchain.variants import Variant, catalog
from .static_cost import static_cost

HERE = Path(__file__).parent


def trusted_clock(wall_ms: float, timer_ms: float | None) -> str:
    """Which clock a timing is quoted by: the GPU timer only where it agrees with the wall clock
    (within 20%); otherwise the wall clock around draw + finish is the measurement."""
    if timer_ms is None:
        return "wall (no GPU timer)"
    if abs(timer_ms - wall_ms) <= 0.2 * wall_ms:
        return "wall, confirmed by GPU timer"
    return "wall (GPU timer does not cover the draw)"


def config() -> dict:
    return tomlfile.load(HERE / "bench.toml", "bench")


def _variant(p: dict) -> Variant:
    return catalog()[p["shader"]].variants[p["variant"]]


def pass_inputs(p: dict, target: str, scene: str, frame: tuple[int, int], prev: np.ndarray | None,
            renderer_name: str) -> DrawInputs:
    """A pass's textures and uniforms. A pass drawn at `scale` of the frame sees the scene at its own
    resolution (the downsampled G-buffer), unless it is the downsample itself (`gbuffer = "frame"`)."""
    v = _variant(p)
    res = _pass_res(p, frame)
    si = inputs.for_variant(scene, *(frame if p.get("gbuffer") == "frame" else res), v)
    lut_tex = None
    if p["shader"] in ("ssao_lut", "floor_fetch"):
        # floor_fetch reads the same LUT the paper's variant does.
        spec = inputs.LutSpec(p.get("lut_encoding", "paper"), p.get("lut_format", "rgba8"))
        runtime = targets.get(target).runtime
        lut = inputs.lut_for(spec, v.samples, renderer_name, runtime, v.noise_size)
        lut_tex = inputs.upload(lut, spec.format, runtime)
    d = inputs.draw_inputs(si, lut_tex)
    d.width, d.height = res
    if prev is not None:
        # The previous pass's image as this shader declares its AO texture (format, filter).
        decl = catalog()[p["shader"]].textures["_AOTex"]
        dtype = np.float16 if decl.format == "rgba16f" else np.float32
        d.textures["_AOTex"] = TextureInput(np.ascontiguousarray(prev.astype(dtype)), filter=decl.filter)
        ph, pw = prev.shape[:2]
        d.uniforms["_AOTexelSize"] = (1.0 / pw, 1.0 / ph, float(pw), float(ph))
    if p.get("scale") and p.get("noise") == "screen":
        # The same noise density per screen pixel as at full resolution (the LUT's tile).
        d.uniforms["_NoiseFactor"] = float(d.uniforms["_NoiseFactor"]) * p["scale"]
    return d


def _pass_res(p: dict, res: tuple[int, int]) -> tuple[int, int]:
    s = p.get("scale", 1.0)
    return (max(1, int(res[0] * s)), max(1, int(res[1] * s)))


def render_passes(passes: list[dict], target: str, scene: str, res: tuple[int, int], renderer_name: str,
                  root: Path = assets.ROOT) -> np.ndarray:
    """The chain's last image; `root` is the build root its programs are loaded from."""
    prev = None
    for p in passes:
        if p.get("timing_only"):
            continue
        prog = programs.load(p["shader"], p["variant"], target, root)
        run = render.run_class(prog.target.runtime)(prog, pass_inputs(p, target, scene, res, prev, renderer_name))
        try:
            run.draw()
            prev = run.read()
        finally:
            run.release()
    assert prev is not None
    return prev


def _open_chain(passes: list[dict], target: str, scene: str, res: tuple[int, int], renderer_name: str,
                root: Path, live: list) -> list:
    """Each pass's run, drawn once (compile, upload, first-touch) and its image fed to the next pass.
    A timing-only pass (the depth downsample) feeds nothing forward: the next pass reads the scene at
    its own resolution, the image that downsample stands for."""
    prev, runs_ = None, []
    for p in passes:
        prog = programs.load(p["shader"], p["variant"], target, root)
        run = render.run_class(prog.target.runtime)(prog, pass_inputs(p, target, scene, res, prev, renderer_name))
        live.append(run)
        runs_.append(run)
        run.timed_draw()
        if not p.get("timing_only"):
            prev = run.read()
    return runs_


def time_chains(chains: dict[str, tuple], scene: str, res: tuple[int, int], runs: int,
                renderer_name: str, root: Path = assets.ROOT) -> dict[str, dict | inputs.Unsupported]:
    """name -> timing of each chain of passes (on its target), timed in interleaved rounds: each round
    draws every chain once in turn, so that a drift of the machine's speed over the minutes a bench
    takes falls on all of them alike rather than on whichever was timed then. Per chain: the median,
    min and max over rounds of the summed passes' wall clock, and the median of the GPU timer's sums
    (None where a pass has no timer), and each round's wall clock (`ms_runs`, for paired comparisons);
    a chain is (passes, target) or (passes, target, build root); one a runtime cannot draw is its
    Unsupported."""
    live: list = []
    out: dict[str, dict | inputs.Unsupported] = {}
    try:
        opened = {}
        for name, (passes, target, *own_root) in chains.items():
            try:
                opened[name] = _open_chain(passes, target, scene, res, renderer_name, own_root[0] if own_root
                                           else root, live)
            except inputs.Unsupported as e:
                out[name] = e
        walls = {n: np.zeros(runs) for n in opened}
        timers: dict[str, np.ndarray | None] = {n: np.zeros(runs) for n in opened}
        for i in range(runs):
            for name, chain in opened.items():
                for run in chain:
                    w, t = run.timed_draw()
                    walls[name][i] += w
                    tn = timers[name]
                    if t is None or tn is None:
                        timers[name] = None
                    else:
                        tn[i] += t
        for name in opened:
            w, tn = walls[name], timers[name]
            out[name] = {"ms_median": float(np.median(w)), "ms_min": float(w.min()), "ms_max": float(w.max()),
                         "timer_query_ms": float(statistics.median(tn)) if tn is not None else None,
                         "ms_runs": [float(x) for x in w]}
    finally:
        for run in live:
            run.release()
    return {n: out[n] for n in chains}


def _scene_accuracy(img: np.ndarray, ref: np.ndarray, si: inputs.SceneInputs) -> dict:
    """One scene: the headline score against ground truth, and the difference from the original
    judged against the noise floor, raw and after the pipeline's blur (as the matrix judges cells)."""
    to = verdict.thresholds()["vs_original"]
    g, mask = si.gbuffer.encoded, si.gbuffer.mask
    gt = score.ground_truth(si.scene, si.width, si.height)
    s = score.score(img, gt.ao, gt.stderr, g, gt.mask, to["blur_size"])
    floor = oracle.noise_floor(catalog()["ssao_reflect"].variants["default"], si, to["floor_seeds"], to["blur_size"])
    fs = compare.floor_stats(floor.images, floor.blurred, mask)
    v = verdict.vs_original(img, ref, score.blur(img, g, to["blur_size"]), score.blur(ref, g, to["blur_size"]), mask, fs)
    raw, blurred, v = v["raw"], v["blurred"], v["verdicts"]
    return {"scene": si.scene.name, "score": s.score, "mean_abs_vs_gt": s.mean_abs, "bias_vs_gt": s.bias,
            "vs_original": raw["mean"], "vs_original_blurred": blurred["mean"], "bias_vs_original": raw["bias"],
            "floor_raw": fs["bound_raw"], "floor_blurred": fs["bound_blurred"], "verdict_raw": v["raw"],
            "verdict_blurred": v["blurred"]}


def accuracy(passes: list[dict], scenes_: list[str], res: tuple[int, int], original: list[dict],
             target: str, renderer_name: str) -> dict:
    per = []
    for sc in scenes_:
        si = inputs.scene_inputs(sc, *res)
        img = render_passes(passes, target, sc, res, renderer_name)[..., 0]
        ref = render_passes(original, target, sc, res, renderer_name)[..., 0]
        per.append(_scene_accuracy(img, ref, si))
    worst = lambda k: max((p[k] for p in per), key=verdict.RANK.__getitem__)  # noqa: E731
    mean = lambda k: float(np.mean([p[k] for p in per]))  # noqa: E731
    return {"error_vs_ground_truth": mean("score"), "mean_abs_vs_ground_truth": mean("mean_abs_vs_gt"),
            "error_vs_original": mean("vs_original"), "error_vs_original_blurred": mean("vs_original_blurred"),
            "floor_raw": mean("floor_raw"), "floor_blurred": mean("floor_blurred"),
            "verdict_raw": worst("verdict_raw"), "verdict_blurred": worst("verdict_blurred"), "per_scene": per}


def ao_pass(passes: list[dict]) -> dict:
    """The pass that computes the AO (a timing-only depth downsample may come before it)."""
    return next(p for p in passes if not p.get("timing_only"))


def _samples(passes: list[dict]) -> int:
    return _variant(ao_pass(passes)).samples


def fetch_floor(cfg: dict, v: dict) -> dict:
    """The floor_fetch variant with a bench variant's fetch pattern: its own `fetch_floor`, else its
    algorithm's at its sample count (bench.toml [floors.fetch])."""
    name = v.get("fetch_floor") or cfg["floors"]["fetch"].get(f"{v['algorithm']}-{_samples(v['passes'])}")
    if name is None:
        raise LutaoError(f"bench.toml: variant {v['name']} has no fetch floor; give it fetch_floor = \"...\"")
    return {"shader": "floor_fetch", "variant": name}


def _renderers(cfg: dict, records: list[dict]) -> dict[str, str]:
    """target -> renderer name for the bench's targets; a missing runtime is a record, not a crash."""
    out = {}
    for t in cfg["targets"]:
        runtime = targets.get(t).runtime
        try:
            out[t] = render.renderer(runtime)
        except LutaoError as e:
            records.append({"runtime": runtime, "status": "unsupported", "explanation": str(e)})
    return out


def _record(v: dict, target: str, rname: str, res: tuple[int, int], t: dict, floors: dict[str, dict], key: str,
            runs: int, accuracy_: dict) -> dict:
    sc = [static_cost(p["shader"], p["variant"]) for p in v["passes"]]
    k = v["passes"].index(ao_pass(v["passes"]))
    return {"variant": v["name"], "algorithm": v["algorithm"], "samples": _samples(v["passes"]), "renderer": rname,
            "runtime": targets.get(target).runtime, "target": target, "resolution": list(res), **t,
            "clock": trusted_clock(t["ms_median"], t["timer_query_ms"]), "runs": runs,
            "floor_empty_ms": floors["empty"]["ms_median"], "floor_fetch_ms": floors[key]["ms_median"],
            "fetch_bound_ratio": t["ms_median"] / floors[key]["ms_median"],
            "empty_pass_ratio": t["ms_median"] / floors["empty"]["ms_median"],
            "static_alu": sum(s["static_alu"] for s in sc), "static_fetches": sum(s["static_fetches"] for s in sc),
            "static_alu_per_iteration": sc[k]["static_alu_per_iteration"],
            "static_fetches_per_iteration": sc[k]["static_fetches_per_iteration"],
            "paper": bool(v.get("paper")), "beyond_paper": bool(v.get("beyond")), "doc": v.get("doc", ""),
            # The paper's phones as Mesa's compilers and the cost model see this chain of passes.
            "phones": estimate.columns(v["passes"]), **accuracy_}


def run(out: Path, quick: bool = False) -> list[dict]:
    cfg = config()
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    variants = [v for v in cfg["variant"] if v.get("quick") or not quick]
    resolutions = [tuple(r) for r in (cfg["quick_resolutions"] if quick else cfg["resolutions"])]
    runs = cfg["quick_runs"] if quick else cfg["runs"]
    acc_scenes = cfg["quick_accuracy_scenes"] if quick else cfg["accuracy_scenes"]
    acc_res = tuple(cfg["accuracy_resolution"])
    original = next(v for v in cfg["variant"] if v["name"] == "original")["passes"]
    records: list[dict] = []
    renderers = _renderers(cfg, records)
    acc_target = cfg["accuracy_target"]
    acc_cache: dict[str, dict] = {}
    for target, rname in renderers.items():
        for res in resolutions:
            # Every variant and floor of this renderer and resolution in the same interleaved rounds.
            floor_specs = {"empty": cfg["floors"]["empty"]}
            floor_key = {}
            for v in variants:
                fspec = fetch_floor(cfg, v)
                floor_key[v["name"]] = f"fetch-{fspec['variant']}"
                floor_specs[floor_key[v["name"]]] = fspec
            # A variant may run on another target of the same runtime (`target_for`): the original
            # unrolled, say -- the same program in another form.
            ptargets = {v["name"]: v.get("target_for", {}).get(target, target) for v in variants}
            chains = {f"floor {k}": ([f], target) for k, f in floor_specs.items()}
            chains |= {v["name"]: (v["passes"], ptargets[v["name"]]) for v in variants}
            timed = time_chains(chains, "crease", res, runs, rname)
            floors = {}
            for k in floor_specs:
                f = timed[f"floor {k}"]
                if isinstance(f, inputs.Unsupported):
                    raise LutaoError(f"bench.toml: the floor {k} cannot be drawn on {rname}: {f}")
                floors[k] = f
            for v in variants:
                t = timed[v["name"]]
                if isinstance(t, inputs.Unsupported):
                    records.append({"variant": v["name"], "runtime": targets.get(target).runtime, "renderer": rname,
                                    "resolution": list(res), "status": "unsupported", "explanation": str(t)})
                    continue
                if v["name"] not in acc_cache and acc_target in renderers:
                    at = v.get("target_for", {}).get(acc_target, acc_target)
                    acc_cache[v["name"]] = accuracy(v["passes"], acc_scenes, acc_res, original, at,
                                                    renderers[acc_target]) | {
                        "accuracy_scenes": acc_scenes, "accuracy_resolution": list(acc_res), "accuracy_target": at}
                records.append(_record(v, ptargets[v["name"]], rname, res, t, floors, floor_key[v["name"]], runs,
                                       acc_cache.get(v["name"], {})))
    with writing(out):
        atomic_write(out / "bench.json", json.dumps(records, indent=1) + "\n")
        from .chart import claims, pareto
        pareto(records, out)
        claims(records, out, cfg["score_tolerance"])
    if not quick:
        _beyond(out)
    return records


def _beyond(out: Path) -> None:
    """What the full bench adds: where the time goes (one part removed at a time) and the AO methods
    users pick today beside lutao's bundles in the browser (`lutao peers`), with its claims row."""
    from ..peers import compare
    from . import ablation
    ablation.run(out)
    peers = compare.measure()
    compare.write(peers, out)
    compare.add_to_claims(peers, out)
