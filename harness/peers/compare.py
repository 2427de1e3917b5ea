"""`lutao peers`: every peer and lutao's bundles on every scene -- geometry checked, AO scored, frame
time measured -- then the table, one chart per browser runtime and the claim "ahead of every peer?"
answered scene by scene. Pure: the measuring is run.py's; files are written at the end."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np

from .. import scenes
from ..files import atomic_path, atomic_write
from ..stages import inputs, oracle, score, verdict
from ..toolchain.variants import catalog
from . import fit, run, scene_spec

DEFAULT = "hbao.d8"


def srgb_encode(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (three's sRGBTransferOETF): what N8AOPass applies to its output while
    its gammaCorrection is true. The harness reads every peer linearly; tests plant this mis-read."""
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def seed_spread(scene: scenes.Scene, res: tuple[int, int]) -> dict[str, float]:
    """What randomness alone does to a score: the original under the noise floor's seeds, scored."""
    to = verdict.thresholds()["vs_original"]
    si = inputs.scene_inputs(scene.name, *res)
    floor = oracle.noise_floor(catalog()["ssao_reflect"].variants["default"], si, to["floor_seeds"], to["blur_size"])
    s = [run.score_of(np.clip(img.astype(np.float64), 0, 1), scene, res)["score"] for img in floor.images]
    return {"std": float(np.std(s)), "range": float(max(s) - min(s)), "seeds": len(s)}


def fit_exponents(images: dict[str, dict[str, np.ndarray]], res: tuple[int, int]) -> dict[str, dict]:
    """Each method's one intensity exponent over its scenes (fit.py) against the scenes' ground truth."""
    size = verdict.thresholds()["vs_original"]["blur_size"]

    def target(sn: str) -> fit.Target:
        sc = scenes.load(sn)
        gt = score.ground_truth(sc, *res)
        return fit.Target.of(gt.ao, gt.mask, scenes.gbuffer(sc, *res).encoded, size)
    return fit.fit(images, target)


def measure(quick: bool = False, progress=print) -> dict:
    cfg = run.config()
    rc = cfg["run"]
    res, tres = tuple(rc["resolution"]), tuple(rc["time_resolution"])
    names = rc["quick_scenes"] if quick else scenes.list_scenes()
    page = run.Page()
    try:
        rows: dict[str, dict] = {}
        geometry: dict[str, dict] = {}
        spread: dict[str, dict] = {}
        images: dict[str, dict[str, np.ndarray]] = {}
        for sn in names:
            sc = scenes.load(sn)
            spread[sn] = seed_spread(sc, res)
            for e in run.entries(sc, *res, quick=quick):
                ao, g = run.render(page, sc, res, e)
                if g is not None and e.variant == DEFAULT and not e.settings:
                    geometry[f"{e.engine}:{sn}"] = run.geometry_error(g, sc, res)
                r = rows.setdefault(e.name, {"entry": e.name, "engine": e.engine, "kind": e.kind, "setting": e.setting,
                                             "settings": dict(e.settings), "variant": e.variant, "scores": {},
                                             "bias": {}})
                images.setdefault(e.name, {})[sn] = run.ao_of(ao).astype(np.float32)
                s = run.score_of(images[e.name][sn], sc, res)
                r["scores"][sn], r["bias"][sn] = s["score"], s["bias"]
                progress(f"{sn:8} {e.name:44} score {s['score']:.3f} bias {s['bias']:+.3f}")
        rounds = rc["quick_rounds"] if quick else rc["rounds"]
        times, heavy = time_all(page, quick, rounds, progress)
        renderer = page.renderer
        errors = list(page.errors)
    finally:
        page.close()
    bound = cfg["geometry"]
    bad = {k: g for k, g in geometry.items() if any(g[m] > bound[m] for m in bound)}
    progress("fitting each method's intensity exponent")
    fitted = fit_exponents(images, res)
    for r in rows.values():
        r["score_mean"] = statistics.fmean(r["scores"].values())
        r["bias_mean"] = statistics.fmean(r["bias"].values())
        r["fitted"] = fitted[r["entry"]]
        r |= _timing(times[r["engine"]][r["entry"]])
        r["heavy"] = _timing(heavy[r["engine"]][r["entry"]])
    return {"resolution": list(res), "time_resolution": list(tres), "time_scene": rc["time_scene"],
            "heavy_scene": {"name": f"{rc['time_scene']} (heavy)", "triangles": scene_spec.triangles(rc["heavy"]),
                            "config": dict(rc["heavy"])},
            "rounds": rounds, "renderer": renderer, "scenes": names, "seed_spread": spread,
            "geometry": geometry, "geometry_bound": bound, "geometry_failed": bad, "page_errors": errors,
            "scene_alone_ms": {en: times[en]["scene alone"]["ms_median"] for en in times},
            "scene_alone_ms_heavy": {en: heavy[en]["scene alone"]["ms_median"] for en in heavy},
            "rows": sorted(rows.values(), key=lambda r: (r["engine"], r["kind"] == "lutao", r["score_mean"]))}


def time_all(page: run.Page, quick: bool, rounds: int, progress) -> tuple[dict, dict]:
    """engine -> entry -> timing, on the time scene and on it made heavy (peers.toml [run.heavy]: tens
    of thousands of triangles more, so that a method's own second render of the scene counts)."""
    rc = run.config()["run"]
    tres = tuple(rc["time_resolution"])
    ts = scenes.load(rc["time_scene"])
    times: dict[str, dict] = {}
    heavy: dict[str, dict] = {}
    for engine in run.engines():
        chosen = run.entries(ts, *tres, (engine,), quick=quick)
        for label, sp, into in (("", scene_spec.spec(ts, *tres), times),
                                (" heavy", scene_spec.heavy(ts, *tres, rc["heavy"]), heavy)):
            into[engine] = run.time_entries(page, sp, engine, chosen, rounds, rc["frames"])
            for e in chosen:
                progress(f"time{label} {e.name:36} {into[engine][e.name]['ms_median']:7.1f} ms")
    return times, heavy


def _timing(t: dict) -> dict:
    """A row's timing fields from run.time_entries's record of it."""
    out = {"ms_median": t["ms_median"], "frame_ms_median": t["frame_ms_median"], "frame_ms": t["frame_ms"]}
    return out | ({"paired": t["paired"]} if "paired" in t else {})


def _tie(data: dict, scene: str, margin: float) -> str:
    """Said of a scene a peer wins by no more than twice the seed spread of the score."""
    sd = data.get("seed_spread", {}).get(scene, {}).get("std")
    return " (within twice the seed spread)" if sd is not None and margin <= 2 * sd else ""


def claim(data: dict) -> list[dict]:
    """Per engine: is lutao's default export better than every peer on every scene at no more frame
    time? Each peer's better setting is the one it is judged by; where not, the measured reason."""
    out = []
    for engine in run.engines():
        rows = [r for r in data["rows"] if r["engine"] == engine]
        mine = next(r for r in rows if r["kind"] == "lutao" and r["variant"] == DEFAULT and not r.get("settings"))
        reasons = []
        for peer in sorted({r["kind"] for r in rows if r["kind"] != "lutao"}):
            best = min((r for r in rows if r["kind"] == peer), key=lambda r: r["score_mean"])
            lost = [s for s in data["scenes"] if best["scores"][s] <= mine["scores"][s]]
            if lost:
                pairs = ", ".join(f"{s} {best['scores'][s]:.3f} vs {mine['scores'][s]:.3f}"
                                  f"{_tie(data, s, mine['scores'][s] - best['scores'][s])}" for s in lost)
                reasons.append(f"{best['entry']} scores better on {pairs}")
            if mine["ms_median"] > best["ms_median"]:
                reasons.append(f"{best['entry']} is faster ({best['ms_median']:.1f} vs {mine['ms_median']:.1f} ms)")
            h, hp = mine.get("heavy"), best.get("heavy")
            if h and hp and h["ms_median"] > hp["ms_median"]:
                reasons.append(f"{best['entry']} is faster on the heavy scene ({hp['ms_median']:.1f} vs "
                               f"{h['ms_median']:.1f} ms)")
        front = frontier(data, engine)
        out.append({"engine": engine, "lutao": mine["entry"], "ahead_of_every_peer": not reasons, "reasons": reasons,
                    "frontier": front,
                    "required_dominated": all(f["dominated_by"] for f in front if f["required"])})
    return out


def time_ratio(mine: dict, peer: dict, where: str | None = None) -> dict | None:
    """How lutao's whole frame (the scene and its effect) compares with the peer's: the per-round
    ratios of the interleaved rounds (the same round's scene, machine load and clock drift), their
    median and spread. A record timed before rounds were kept gives one ratio of the medians.
    `where` = "heavy": on the heavy scene (None where a record has no heavy timing)."""
    if where is not None:
        if not mine.get(where) or not peer.get(where):
            return None
        mine, peer = mine[where] | {"entry": mine["entry"]}, peer[where]
    # The peer's batch timed lutao's entries in the same rounds (run.time_entries): pair with those.
    a, b = peer.get("paired", {}).get(mine["entry"]) or mine.get("frame_ms"), peer.get("frame_ms")
    if a and b and len(a) == len(b):
        ratios = [x / y for x, y in zip(a, b, strict=True) if y > 0]
    else:
        fa, fb = mine.get("frame_ms_median"), peer.get("frame_ms_median")
        ratios = [fa / fb] if fa and fb else [mine["ms_median"] / peer["ms_median"]] if peer["ms_median"] > 0 else []
    if not ratios:
        return {"median": float("inf"), "min": float("inf"), "max": float("inf"), "rounds": 0}
    return {"median": statistics.median(ratios), "min": min(ratios), "max": max(ratios), "rounds": len(ratios)}


def _required(peer_row: dict, peers: dict[str, dict]) -> bool:
    """The settings the claim must beat: a peer's defaults, its matched radius and its fastest preset."""
    if peer_row.get("setting") in ("defaults", "matched"):
        return True
    fastest = peers.get(peer_row["kind"], {}).get("fastest", {})
    return bool(fastest) and all(peer_row.get("settings", {}).get(k) == v for k, v in fastest.items())


def frontier(data: dict, engine: str) -> list[dict]:
    """Every peer setting in `engine`, answered: the lutao entry that dominates it -- at most its score
    on every scene and a median per-round frame-time ratio of at most 1.0 on the time scene and on the
    heavy scene (where the record has it) -- or, where none does, the nearest one (as fast on both,
    fewest scenes lost) and by how much it loses."""
    rows = [r for r in data["rows"] if r["engine"] == engine]
    mine = [r for r in rows if r["kind"] == "lutao"]
    peers = {p["name"]: p for p in run.config()["peer"]}
    out = []
    for peer in (r for r in rows if r["kind"] != "lutao"):
        def lost(m: dict, peer: dict = peer) -> dict[str, list[float]]:
            return {s: [peer["scores"][s], m["scores"][s]] for s in data["scenes"] if m["scores"][s] > peer["scores"][s]}
        timed = [(m, time_ratio(m, peer), time_ratio(m, peer, "heavy")) for m in mine]
        fast = [x for x in timed if _worst(x) <= 1.0]
        winners = [x for x in fast if not lost(x[0])]
        row = {"peer": peer["entry"], "setting": peer.get("setting"), "required": _required(peer, peers),
               "peer_score_mean": peer["score_mean"]}
        if winners:
            m, t, th = min(winners, key=lambda x: (_worst(x), x[0]["score_mean"]))
            out.append(row | {"dominated_by": m["entry"], "ratio": t, "ratio_heavy": th, "lost": {}})
            continue
        m, t, th = (min(fast, key=lambda x: (len(lost(x[0])), x[0]["score_mean"])) if fast
                    else min(timed, key=_worst) if timed else (None, None, None))
        out.append(row | {"dominated_by": None, "nearest": m and m["entry"], "ratio": t, "ratio_heavy": th,
                          "lost": lost(m) if m else {}})
    return out


def _worst(timed: tuple) -> float:
    """The larger of an entry's median time ratios on the time scene and the heavy scene (if timed)."""
    _, t, th = timed
    return max(t["median"], th["median"] if th else 0.0)


def markdown(data: dict, claims: list[dict]) -> list[str]:
    sc = data["scenes"]
    hv = data.get("heavy_scene")
    on = data["time_scene"] + (f" and on {hv['name']}, {hv['triangles']:,} triangles more" if hv else "")
    lines = [f"## lutao beside the peers ({data['renderer']}; scored at {data['resolution'][0]}x{data['resolution'][1]}, "
             f"timed at {data['time_resolution'][0]}x{data['time_resolution'][1]} on {on})", "",
             "Score: lutao's structural error against ray-cast ground truth (lower is better), each method's AO "
             "read back alone after its own denoise/blur (lutao's: its 4x4 blur), as drawn (per scene, and their "
             "mean). Bias: mean (AO - ground truth) over the scenes (> 0 under-occludes). k: the one intensity "
             "exponent (AO^k, the same on every scene) that minimises the method's mean score, and that mean: "
             "its shape with the level set free. Time: the effect's frame time less the engine drawing the scene "
             "alone, median of interleaved rounds (wall clock with a read-back)"
             + ("; ms heavy: the same on the heavy scene (the time scene and instanced spheres: a method that "
                "renders the scene again for its own normals or depth pays for its triangles)." if hv else "."),
             "", "| engine | entry | " + " | ".join(sc) + " | mean | bias | k | mean at AO^k | ms |"
             + (" ms heavy |" if hv else ""),
             "|---|---|" + "---|" * (len(sc) + 5 + bool(hv))]
    for r in data["rows"]:
        f = r.get("fitted", {})
        heavy = f" {r['heavy']['ms_median']:.1f} |" if hv and r.get("heavy") else " - |" if hv else ""
        lines.append(f"| {r['engine']} | {r['entry']} | " + " | ".join(f"{r['scores'][s]:.3f}" for s in sc)
                     + f" | {r['score_mean']:.3f} | {r.get('bias_mean', float('nan')):+.3f} "
                     f"| {f.get('exponent', float('nan')):.2f} | {f.get('score_mean', float('nan')):.3f} "
                     f"| {r['ms_median']:.1f} |" + heavy)
    spread = ", ".join(f"{s} {v['std']:.3f}" for s, v in data["seed_spread"].items())
    lines += ["", f"Seed spread (the original's score under {next(iter(data['seed_spread'].values()))['seeds']} "
              f"noise seeds, standard deviation): {spread}.", ""]
    for c in claims:
        lines.append(f"- **{c['engine']}: {c['lutao']} ahead of every peer?** "
                     + ("yes" if c["ahead_of_every_peer"] else "no: " + "; ".join(c["reasons"])))
    lines += ["", f"### The frontier: each peer setting against lutao's ({data.get('rounds', '?')} interleaved rounds; "
              "time is the whole frame, scene and effect, as a per-round ratio lutao / peer: median [min-max]"
              + ("; dominating needs a median of at most 1.0 on both scenes)" if hv else ")"), "",
              "| engine | peer setting | must beat | dominated by | time ratio | "
              + ("heavy time ratio | " if hv else "") + "scenes lutao loses (peer vs lutao) |",
              "|---|---|---|---|---|" + ("---|" if hv else "") + "---|"]
    for c in claims:
        for f in c.get("frontier", []):
            lost = ", ".join(f"{s} {a:.3f} vs {b:.3f}" for s, (a, b) in f["lost"].items()) or "none"
            who = f["dominated_by"] or f"none (nearest: {f.get('nearest')})"
            heavy = f"{_ratio(f.get('ratio_heavy'))} | " if hv else ""
            lines.append(f"| {c['engine']} | {f['peer']} | {'yes' if f['required'] else ''} | {who} "
                         f"| {_ratio(f['ratio'])} | {heavy}{lost} |")
    for c in claims:
        if "required_dominated" in c:
            ahead = [f["peer"] for f in c.get("frontier", []) if not f["dominated_by"]]
            lines.append(f"- **{c['engine']}: every peer at its defaults, radius-matched and fastest preset dominated "
                         f"by some lutao setting?** {'yes' if c['required_dominated'] else 'no'}; peer settings still "
                         f"ahead: {', '.join(ahead) if ahead else 'none'}")
    if data.get("geometry_failed"):
        lines.append(f"- **geometry check failed** (bound {data['geometry_bound']}): {data['geometry_failed']}")
    return lines


def _ratio(t: dict | None) -> str:
    return "-" if not t else f"{t['median']:.2f} [{t['min']:.2f}-{t['max']:.2f}]"


def chart(data: dict, out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..bench.chart import pareto_front
    paths = []
    for engine in run.engines():
        rows = [r for r in data["rows"] if r["engine"] == engine]
        pts = [(max(r["ms_median"], 0.1), r["score_mean"]) for r in rows]
        fig, ax = plt.subplots(figsize=(7.5, 5.5))
        for r, (t, e) in zip(rows, pts, strict=True):
            ax.scatter(t, e, c="seagreen" if r["kind"] == "lutao" else "darkorange", marker="o" if r["kind"] == "lutao" else "s",
                       s=45, zorder=3)
            ax.annotate(r["entry"], (t, e), fontsize=6, xytext=(4, 3), textcoords="offset points")
        front = pareto_front(pts)
        front.sort(key=lambda i: pts[i][0])
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=1, label="Pareto front")
        ax.scatter([], [], c="seagreen", label="lutao's bundles")
        ax.scatter([], [], c="darkorange", marker="s", label="peers")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(f"effect time at {data['time_resolution'][0]}x{data['time_resolution'][1]}, ms (median, less the scene alone; log)")
        ax.set_ylabel(f"error vs ground truth, mean of {len(data['scenes'])} scenes (lower is better)")
        ax.set_title(f"{engine}: {data['renderer']}", fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        p = out / f"peers-{engine}.png"
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=100)
        plt.close(fig)
        paths.append(p)
    return paths


def write(data: dict, out: Path) -> list[Path]:
    claims = claim(data)
    data = data | {"claims": claims}
    files = [atomic_write(out / "peers.json", json.dumps(data, indent=1) + "\n"),
             atomic_write(out / "peers.md", "\n".join(markdown(data, claims)) + "\n")]
    return files + chart(data, out)


def add_to_claims(data: dict, out: Path) -> None:
    """The claims table's row "ahead of every peer?" (the full bench's claims.md and claims.json)."""
    claims = claim(data)
    md, js = out / "claims.md", out / "claims.json"
    if not md.is_file():
        return
    row = ("| lutao's default export ahead of every peer (better on every scene at no more frame time) | "
           + "; ".join(f"{c['engine']}: {'yes' if c['ahead_of_every_peer'] else 'no: ' + '; '.join(c['reasons'])}"
                       for c in claims)
           + f" ({data['renderer']}, `lutao peers`) | "
           + ("holds" if all(c["ahead_of_every_peer"] for c in claims) else "does not hold") + " |")
    def ahead(c: dict) -> str:
        left = [f["peer"] for f in c.get("frontier", []) if f["required"] and not f["dominated_by"]]
        return f"{c['engine']}: " + ("yes" if not left else "no: " + ", ".join(left))
    row += ("\n| every peer at its defaults, radius-matched and fastest preset dominated by some lutao setting (at most "
            "its score on every scene, median per-round frame-time ratio <= 1) | " + "; ".join(ahead(c) for c in claims)
            + f" ({data['renderer']}, {data.get('rounds')} rounds, `lutao peers`) | "
            + ("holds" if all(c.get("required_dominated") for c in claims) else "does not hold") + " |")
    atomic_write(md, md.read_text().rstrip("\n") + "\n" + row + "\n")
    if js.is_file():
        rows = json.loads(js.read_text())
        rows.append({"claim": "ahead of every peer", "measured": claims})
        atomic_write(js, json.dumps(rows, indent=1) + "\n")
