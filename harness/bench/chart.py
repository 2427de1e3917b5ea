"""The speed/accuracy chart with its Pareto front, and the paper's claims against the measurements."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker

from ..files import atomic_path, atomic_write


def _score(row: dict) -> str:
    """A row's error against ground truth, or "not measured" where the bench has none (not "nan")."""
    v = row.get("error_vs_ground_truth")
    return f"{v:.3f}" if isinstance(v, (int, float)) and math.isfinite(v) else "not measured"


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both time and error."""
    front = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


FAMILY_MARKERS = {"original": "o", "lut": "s", "hbao": "^", "gtao": "v"}


def pareto(records: list[dict], out: Path) -> list[Path]:
    """One panel per renderer and resolution: every variant's time against its score, marked by
    family, the Pareto front drawn and the paper's two variants starred."""
    rows = [r for r in records if "ms_median" in r and r.get("error_vs_ground_truth") is not None]
    panels = sorted({(r["renderer"], tuple(r["resolution"])) for r in rows}, key=lambda k: (k[0], -k[1][0] * k[1][1]))
    if not panels:
        return []
    cols = len({res for _, res in panels})
    nrows = len({rn for rn, _ in panels})
    fig, axes = plt.subplots(nrows, cols, figsize=(6.5 * cols, 5.0 * nrows), squeeze=False)
    renderers = sorted({rn for rn, _ in panels})
    resolutions = sorted({res for _, res in panels}, key=lambda x: -x[0] * x[1])
    for (rname, res) in panels:
        ax = axes[renderers.index(rname)][resolutions.index(res)]
        rs = [r for r in rows if r["renderer"] == rname and tuple(r["resolution"]) == res]
        pts = [(r["ms_median"], r["error_vs_ground_truth"]) for r in rs]
        for r, (t, e) in zip(rs, pts, strict=True):
            colour = "crimson" if r["paper"] else "seagreen" if r["beyond_paper"] else "steelblue"
            marker = "*" if r["paper"] else FAMILY_MARKERS.get(r.get("algorithm", ""), "o")
            ax.scatter(t, e, marker=marker, s=140 if r["paper"] else 45, c=colour, zorder=3)
            ax.annotate(r["variant"], (t, e), fontsize=6, xytext=(4, 3), textcoords="offset points")
        front = pareto_front(pts)
        ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=1, label="Pareto front")
        ax.set_xscale("log")
        # A span of under a decade would label every minor tick in 10^x form, overprinting each other.
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(f"frame time at {res[0]}x{res[1]}, ms (median, wall clock; log)")
        ax.set_ylabel("structural error vs ground truth (lower is better)")
        ax.set_title(rname, fontsize=8)
        ax.scatter([], [], marker="*", c="crimson", label="the paper's two variants")
        for fam, m in FAMILY_MARKERS.items():
            ax.scatter([], [], marker=m, c="grey", label=fam)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    paths = [out / "pareto.png", out / "pareto.svg"]
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return paths


def _get(records: list[dict], variant: str, runtime: str, res: tuple[int, int]) -> dict | None:
    return next((r for r in records if r.get("variant") == variant and r.get("runtime") == runtime
                 and tuple(r.get("resolution", ())) == res), None)


def _name(r: dict) -> str:
    return f"{'lavapipe' if r['runtime'] == 'wgpu' else 'llvmpipe'} ({r['runtime']})" \
        if "llvmpipe" in r["renderer"] else f"{r['renderer']} ({r['runtime']})"


def _no_big_difference(rows: list[dict]) -> tuple[list[str], list[dict]]:
    """The paper's "no big difference", judged as the matrix judges it: against the noise floor (the
    original under other noise seeds), raw and after the pipeline's 16x16 blur."""
    p = next((r for r in rows if r["variant"] == "lut-paper" and "verdict_raw" in r), None)
    c = next((r for r in rows if r["variant"] == "lut-corrected" and "verdict_raw" in r), None)
    if p is None:
        return [], []

    def said(r: dict) -> str:
        return (f"raw {r['error_vs_original']:.3f} against a floor of {r['floor_raw']:.3f} ({r['verdict_raw']}), "
                f"after the blur {r['error_vs_original_blurred']:.3f} against {r['floor_blurred']:.3f} "
                f"({r['verdict_blurred']})")
    res = "x".join(map(str, p.get("accuracy_resolution", [])))
    verdict = (f"{'true' if p['verdict_raw'] == 'faithful' else 'nearly true' if p['verdict_raw'] == 'degraded' else 'false'}"
               f" at the noise floor, {'true' if p['verdict_blurred'] == 'faithful' else 'false'} after the blur"
               + (f"; the corrected LUT is {c['verdict_blurred']} after the blur" if c else ""))
    measured = (f"paper's LUT, mean over {', '.join(p.get('accuracy_scenes', []))} at {res}: {said(p)}"
                + (f"; corrected LUT: {said(c)}" if c else ""))
    return ([f"| 'no big difference' between LUT and original images | {measured} | {verdict} |"],
            [{"claim": "no big difference", "measured": {"paper": p.get("per_scene"), "corrected": c and c.get("per_scene")},
              "verdict": verdict}])


def _phones(rows: list[dict]) -> tuple[list[str], list[dict]]:
    """The speed-up claim as the phones' own (Mesa) compilers and the cost model answer it."""
    from ..phones.model import paper, phones
    by_variant = {}
    for r in rows:
        if r.get("phones"):
            by_variant.setdefault(r["variant"], r)
    o, lp = by_variant.get("original"), by_variant.get("lut-paper")
    if not (o and lp):
        return [], []
    lines, data = [], []
    for ph in phones():
        f0 = paper(ph.name).original_fps()
        gain = paper(ph.name).fps_gain
        said, ratios = [], {}
        for target in ph.targets:
            a, b = o["phones"].get(f"{ph.name} {target}", {}), lp["phones"].get(f"{ph.name} {target}", {})
            if not (a.get("ms") and b.get("ms")):
                continue
            ratios[target] = a["ms"] / b["ms"]
            said.append(f"{target}: original {a['cycles_per_pixel']:.0f} cycles/px -> {a['fps']:.1f} FPS, LUT "
                        f"{b['cycles_per_pixel']:.0f} -> {b['fps']:.1f} FPS = {ratios[target]:.2f}x")
        if not ratios:
            continue
        best = max(ratios.values())
        # How close the model comes where the paper gives a figure: the original's FPS.
        fps = [o["phones"][f"{ph.name} {t}"]["fps"] for t in ratios]
        close = ", ".join(f"{t} {x / f0[1]:.1f}-{x / f0[0]:.1f}x" for t, x in zip(ratios, fps, strict=True))
        verdict = ("holds" if best >= 3 else "does not hold") + f" by {ph.compiler}'s code ({best:.2f}x at best)"
        w, h = ph.resolution
        lines.append(f"| LUT 3-4x faster on the {ph.device} ({ph.gpu}): what Mesa's {ph.compiler} compiler and the "
                     f"fragment-bound model (SSAO pass only, {w}x{h}, {ph.clock_mhz:g} MHz) say | {'; '.join(said)}; the "
                     f"paper implies the original at {f0[0]:.1f}-{f0[1]:.1f} FPS and the LUT {gain:g} FPS faster; the model's "
                     f"original FPS is the paper's times {close} (the paper's frame also renders the scene) | "
                     f"{verdict}; Mesa's compiler, not the {ph.gpu} vendor driver the paper ran |")
        data.append({"claim": f"3-4x speed-up, {ph.device}", "compiler": ph.compiler, "ratios": ratios,
                     "paper_original_fps": list(f0), "paper_fps_gain": gain,
                     "model_original_fps": dict(zip(ratios, fps, strict=True)), "verdict": verdict})
    return lines, data


def scene_excess(r: dict, o: dict) -> tuple[str | None, float]:
    """How much worse than the original a variant scores on its worst scene (<= 0: as good on every
    scene), and that scene. Rows measured without per-scene scores compare by the mean."""
    mine = {p["scene"]: p["score"] for p in r.get("per_scene", [])}
    theirs = {p["scene"]: p["score"] for p in o.get("per_scene", [])}
    if not mine or mine.keys() != theirs.keys():
        return None, r["error_vs_ground_truth"] - o["error_vs_ground_truth"]
    return max(((sc, mine[sc] - theirs[sc]) for sc in mine), key=lambda x: x[1])


def fastest_at_original_accuracy(rows: list[dict], tolerance: float = 0.0) -> list[dict]:
    """Per renderer and resolution: the fastest variant whose headline score (structural error vs
    ground truth, lower is better) is at most the original's on every scene (the goal's test; to
    within `tolerance`), its speed-up and whether it reaches the 3x goal; beside it, the fastest at
    the original's mean score (a weaker test, so a user sees what the per-scene test costs); where
    none qualifies, the fastest variant of all and what it gives up."""
    out = []
    for key in sorted({(r["runtime"], r["renderer"], tuple(r["resolution"])) for r in rows}):
        same = [r for r in rows if (r["runtime"], r["renderer"], tuple(r["resolution"])) == key
                and r.get("error_vs_ground_truth") is not None]
        o = next((r for r in same if r["variant"] == "original"), None)
        if o is None:
            continue
        others = [r for r in same if r["variant"] != "original"]
        ok = [r for r in others if scene_excess(r, o)[1] <= tolerance]
        ok_mean = [r for r in others if r["error_vs_ground_truth"] <= o["error_vs_ground_truth"] + tolerance]
        best = min(ok, key=lambda r: r["ms_median"], default=None)
        best_mean = min(ok_mean, key=lambda r: r["ms_median"], default=None)
        fastest = min(same, key=lambda r: r["ms_median"])
        out.append({"runtime": key[0], "renderer": key[1], "resolution": list(key[2]),
                    "original_ms": o["ms_median"], "original_score": o["error_vs_ground_truth"],
                    "criterion": "score at most the original's on every scene",
                    "best": best and best["variant"], "best_ms": best and best["ms_median"],
                    "best_score": best and best["error_vs_ground_truth"],
                    "speedup": best and o["ms_median"] / best["ms_median"],
                    "goal_3x": bool(best and o["ms_median"] / best["ms_median"] >= 3.0),
                    "best_mean": best_mean and _summary(best_mean, o),
                    "fastest": fastest["variant"], "fastest_speedup": o["ms_median"] / fastest["ms_median"],
                    "fastest_score": fastest["error_vs_ground_truth"],
                    # Why 3x may be out of reach: the original's time over the time of its fetches
                    # alone, and the most accurate of the variants that are at least 3x faster.
                    "original_fetch_floor_ratio": o.get("fetch_bound_ratio"),
                    "best_3x": _best_3x(same, o)})
    return out


def _summary(r: dict, o: dict) -> dict:
    scene, excess = scene_excess(r, o)
    return {"variant": r["variant"], "score": r["error_vs_ground_truth"], "speedup": o["ms_median"] / r["ms_median"],
            "worst_scene": scene, "worst_scene_excess": excess}


def _best_3x(same: list[dict], o: dict) -> dict | None:
    """Of the variants at least 3x faster, the one closest to the original on its worst scene."""
    fast = [r for r in same if r["ms_median"] * 3.0 <= o["ms_median"]]
    b = min(fast, key=lambda r: scene_excess(r, o)[1], default=None)
    return b and _summary(b, o)


def _worse_on(s: dict) -> str:
    return (f"worse than the original on {s['worst_scene']} (+{s['worst_scene_excess']:.4f})"
            if s["worst_scene"] else f"+{s['worst_scene_excess']:.4f} in mean score")


def speedup_text(x: float) -> str:
    """A speed-up to two decimals, truncated: 2.998 is not "3.00x" beside a 3x goal it misses."""
    return f"{math.floor(x * 100.0) / 100.0:.2f}x"


def _fastest_lines(rows: list[dict], tolerance: float = 0.0) -> tuple[list[str], list[dict]]:
    data = fastest_at_original_accuracy(rows, tolerance)
    said = []
    for d in data:
        res = "x".join(map(str, d["resolution"]))
        head = f"{_name(d)} {res}: original {d['original_ms']:.0f} ms (score {d['original_score']:.3f})"
        if d["best"]:
            said.append(f"{head}; on every scene {d['best']} {d['best_ms']:.0f} ms (score {d['best_score']:.3f}) = "
                        f"{speedup_text(d['speedup'])}{' (goal met)' if d['goal_3x'] else ''}")
        else:
            said.append(f"{head}; no variant is as accurate on every scene; the fastest, {d['fastest']}, is "
                        f"{speedup_text(d['fastest_speedup'])} at score {d['fastest_score']:.3f}")
        bm = d["best_mean"]
        if bm and bm["variant"] != d["best"]:
            said[-1] += (f"; at the mean score {bm['variant']} {speedup_text(bm['speedup'])} (score {bm['score']:.3f}), "
                         f"{_worse_on(bm)}")
        r, b3 = d["original_fetch_floor_ratio"], d["best_3x"]
        if not d["goal_3x"]:
            why = (f"the original is only {r:.2f}x the time of its own fetches, so 3x needs fewer fetches "
                   "per pixel (fewer samples or pixels); ") if r is not None and r < 3.0 else ""
            if b3 and bm and b3["variant"] == bm["variant"]:
                closest = "it is also the closest variant 3x faster on the worst scene"
            elif b3:
                closest = (f"the closest variant 3x faster, {b3['variant']} ({speedup_text(b3['speedup'])}, "
                           f"score {b3['score']:.3f}), is {_worse_on(b3)}")
            else:
                closest = "no variant here is 3x faster"
            said[-1] += " -- " + why + closest
    if not said:
        return [], []
    met = [d for d in data if d["goal_3x"]]
    verdict = f"met on {len(met)} of {len(data)} renderer-resolution pairs (accuracy judged scene by scene)"
    return ([f"| beyond the paper: a variant 3x faster than the original at its accuracy | {'; '.join(said)} | {verdict} |"],
            [{"claim": "3x faster at the original's accuracy", "measured": data, "verdict": verdict}])


def _lut_on_hbao(rows: list[dict]) -> tuple[list[str], list[dict]]:
    """The paper's future work, measured: the LUT idea (a lookup instead of a computation) applied to
    the horizon method -- hbao against hbao-lut, same directions and steps, per renderer."""
    said, data = [], []
    for key in sorted({(r["runtime"], r["renderer"], tuple(r["resolution"])) for r in rows}):
        same = {r["variant"]: r for r in rows if (r["runtime"], r["renderer"], tuple(r["resolution"])) == key}
        h, hl = same.get("hbao"), same.get("hbao-lut")
        if not (h and hl):
            continue
        x = h["ms_median"] / hl["ms_median"]
        said.append(f"{_name(h)} {key[2][0]}x{key[2][1]}: {h['ms_median']:.0f} ms -> {hl['ms_median']:.0f} ms = {x:.2f}x"
                    f", score {_score(h)} -> {_score(hl)}")
        data.append({"runtime": key[0], "resolution": list(key[2]), "speedup": x})
    if not data:
        return [], []
    helps = [d for d in data if d["speedup"] >= 1.1]
    verdict = (f"helps on {len(helps)} of {len(data)} renderer-resolution pairs (>= 1.1x)" if helps
               else "no: within 10% everywhere -- the horizon method's time is not in its sin/cos")
    return ([f"| does the LUT idea help a modern method? (directions looked up, not computed, in hbao) | "
             f"{'; '.join(said)} | {verdict} |"],
            [{"claim": "LUT idea on the horizon method", "measured": data, "verdict": verdict}])


def claims(records: list[dict], out: Path, score_tolerance: float = 0.0) -> Path:
    rows = [r for r in records if "ms_median" in r]
    res = max((tuple(r["resolution"]) for r in rows), default=(1920, 1080), key=lambda x: x[0] * x[1])
    lines = ["| claim (paper) | measured here | verdict |", "|---|---|---|"]
    data = []
    speed, ratios = [], {}
    for rt in sorted({r["runtime"] for r in rows}):
        o, lp = _get(rows, "original", rt, res), _get(rows, "lut-paper", rt, res)
        if o and lp:
            ratios[rt] = o["ms_median"] / lp["ms_median"]
            speed.append(f"{_name(lp)}: original {o['ms_median']:.0f} ms, LUT {lp['ms_median']:.0f} ms "
                         f"= {ratios[rt]:.2f}x")
    o16 = next((r for r in rows if r["variant"] == "original"), None)
    lp16 = next((r for r in rows if r["variant"] == "lut-paper"), None)
    static = ""
    if o16 and lp16:
        static = (f"; statically (SPIR-V) the paper's LUT shader has {lp16['static_alu']} ALU ops and "
                  f"{lp16['static_fetches']} fetches against the original's {o16['static_alu']} and "
                  f"{o16['static_fetches']}: the alpha-code decode costs more ALU than the reflect it replaces")
    held = [rt for rt, x in ratios.items() if x >= 3.0]
    verdict = ("not reproducible here (no Mali-400 or Adreno 330); on the CPU renderers "
               + ", ".join(f"{'holds' if rt in held else 'does not hold'} on {rt} ({x:.2f}x)" for rt, x in ratios.items())
               + ": the speed-up is a property of the compiler and hardware, not of the technique")
    lines.append(f"| LUT 3-4x faster than the original on Galaxy Note 2 (Mali-400) and Note 3 (Adreno 330) | "
                 f"{'; '.join(speed)} at {res[0]}x{res[1]}{static} | {verdict} |")
    data.append({"claim": "3-4x speed-up", "measured": speed, "ratios": ratios, "verdict": verdict})
    fps_rows = [r for r in rows if r["variant"] == "original" and tuple(r["resolution"]) == res]
    fps = [f"{_name(r)}: {1000 / r['ms_median']:.1f} FPS" for r in fps_rows]
    under = [_name(r) for r in fps_rows if 1000 / r["ms_median"] < 5]
    v5 = ("not reproducible here (the phones' GPUs are not here); at this resolution the original is under "
          f"5 FPS on {', '.join(under) or 'none of the CPU renderers'}")
    lines.append(f"| the original runs under 5 FPS on the phones | {'; '.join(fps)} at {res[0]}x{res[1]} | {v5} |")
    data.append({"claim": "original under 5 FPS", "measured": fps, "verdict": v5})
    for fn in (_phones, _no_big_difference, lambda r: _fastest_lines(r, score_tolerance), _lut_on_hbao):
        lines_, d = fn(rows)
        lines += lines_
        data += d
    text = "\n".join(lines) + "\n"
    atomic_write(out / "claims.md", text)
    atomic_write(out / "claims.json", json.dumps(data, indent=1) + "\n")
    return out / "claims.md"
