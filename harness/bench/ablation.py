"""Where a variant's time goes, measured by removing one part at a time (ablation.toml).

Each part is a text edit of the variant's HLSL; the edited copy of `hlsl_src/` is built into a
temporary root by the same toolchain `lutao build` runs and timed beside the committed program, its
fetch floor and the empty pass, in the same process on the same renderer. What removing a part saves
is that part's cost with everything else in place; parts overlap (a removed fetch also stops its
latency hiding the ALU around it), so the savings need not add up to the total, and the table says
by how much they do not.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .. import assets, targets, tomlfile
from ..errors import LutaoError, writing
from ..files import atomic_write
from ..toolchain.build import build
from ..toolchain.variants import catalog
from . import bench

HERE = Path(__file__).parent
PLAN = HERE / "ablation.toml"
# An edit that is a rewrite (`same_image`) must leave the image as it was, to the last bit the
# renderer's float path can move when the compiler reorders the same operations.
SAME_IMAGE_ATOL = 1e-6


def plan(path: Path = PLAN) -> dict:
    """ablation.toml, checked against bench.toml: every variant named there is a one-pass bench variant."""
    cfg = tomlfile.load(path, "ablation")
    known = {v["name"]: v for v in bench.config()["variant"]}
    for v in cfg.get("variant", []):
        bv = known.get(v.get("name"))
        if bv is None:
            raise LutaoError(f"{path}: variant {v.get('name')!r} is not a variant of bench.toml "
                             f"(known: {', '.join(sorted(known))})")
        if len(bv["passes"]) != 1:
            raise LutaoError(f"{path}: variant {v['name']} has {len(bv['passes'])} passes; only one-pass "
                             "variants can be ablated")
        for part in v.get("part", []):
            if not part.get("edits"):
                raise LutaoError(f"{path}: {v['name']} part {part.get('part')!r} has no edits")
    return cfg


def edited(src: str, edits: list[dict], where: str) -> str:
    """`src` with each edit applied; each `old` must occur exactly once, so a changed source is an
    error rather than a silently different experiment."""
    for e in edits:
        n = src.count(e["old"])
        if n != 1:
            raise LutaoError(f"{where}: the text to remove occurs {n} times (expected once): {e['old']!r}; "
                             "the shader changed -- update harness/bench/ablation.toml")
        src = src.replace(e["old"], e["new"])
    return src


def _build_edited(tmp: Path, label: str, shader: str, variant: str, text: str, target_names: list[str]) -> Path:
    """A build root holding fullscreen + shader.variant, from hlsl_src/ with the shader's source
    replaced by `text`."""
    src = tmp / f"src-{label}"
    shutil.copytree(assets.path("hlsl_src"), src)
    (src / catalog()[shader].source).write_text(text)   # staged: the edited copy in a temporary root
    root = tmp / f"root-{label}"
    build(out_dir=root, src_dir=src, target_names=target_names, variants=["fullscreen.default", f"{shader}.{variant}"],
          use_cache=False)
    return root


def run(out: Path, runs: int | None = None, res: tuple[int, int] | None = None,
        names: list[str] | None = None, plan_path: Path = PLAN, only_targets: list[str] | None = None) -> list[dict]:
    """Time every part of the plan (or of the variants `names`) on each bench target's renderer (or
    those of `only_targets`); write ablation.json and ablation.md in `out`."""
    cfg, bcfg = plan(plan_path), bench.config()
    runs = runs or cfg["runs"]
    res = res or tuple(cfg["resolution"])
    scene = cfg["scene"]
    chosen = [v for v in cfg["variant"] if not names or v["name"] in names]
    if names and len(chosen) != len(set(names)):
        raise LutaoError(f"unknown variant in {names}; {plan_path} ablates {', '.join(v['name'] for v in cfg['variant'])}")
    bvs = {v["name"]: v for v in bcfg["variant"]}
    records: list[dict] = []
    renderers = {t: r for t, r in bench._renderers(bcfg, records).items() if not only_targets or t in only_targets}
    with tempfile.TemporaryDirectory(prefix="lutao-ablation-") as t:
        tmp = Path(t)
        for v in chosen:
            bv = bvs[v["name"]]
            p = bv["passes"][0]
            tnames = [bv.get("target_for", {}).get(x, x) for x in renderers]
            source = (assets.path("hlsl_src") / catalog()[p["shader"]].source).read_text()
            # The unedited program is the committed one (the drift test keeps it what the build gives).
            roots = {"": assets.ROOT}
            for k, part in enumerate(v["part"]):
                text = edited(source, part["edits"], f"{plan_path.name}: {v['name']} / {part['part']}")
                roots[part["part"]] = _build_edited(tmp, f"{v['name']}-{k}", p["shader"], p["variant"], text, tnames)
            for target, rname in renderers.items():
                ptarget = bv.get("target_for", {}).get(target, target)
                records.append(_measure(v, bv, ptarget, rname, res, scene, runs, roots, bcfg, plan_path.name))
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
        atomic_write(out / "ablation.json", json.dumps(records, indent=1) + "\n")
        atomic_write(out / "ablation.md", "\n".join(markdown(records)) + "\n")
    return records


def saving(full: np.ndarray, without: np.ndarray) -> tuple[float, float, bool]:
    """What removing a part saves, from paired rounds: the median of the per-round differences, its
    robust standard error (1.4826 MAD / sqrt(n)), and whether it is resolved (beyond twice that)."""
    diff = full - without
    med = float(np.median(diff))
    se = float(1.4826 * np.median(np.abs(diff - med)) / np.sqrt(len(diff)))
    return med, se, abs(med) > 2.0 * se


def _measure(v: dict, bv: dict, target: str, rname: str, res: tuple[int, int], scene: str, runs: int,
             roots: dict[str, Path], bcfg: dict, plan_name: str) -> dict:
    passes = bv["passes"]
    names = ["", *(q["part"] for q in v["part"])]
    chains: dict[str, tuple] = {k: (passes, target, roots[k]) for k in names}
    chains["floor fetch"] = ([bench.fetch_floor(bcfg, bv)], target)
    chains["floor empty"] = ([bcfg["floors"]["empty"]], target)
    timed = bench.time_chains(chains, scene, res, runs, rname)
    walls = np.array([timed[k]["ms_runs"] for k in names])
    floor, empty, full = timed["floor fetch"], timed["floor empty"], timed[""]
    full_ms = full["ms_median"]
    small = tuple(bcfg["accuracy_resolution"])
    ref_img = bench.render_passes(passes, target, scene, small, rname, roots[""])
    parts = []
    for k, part in enumerate(v["part"], start=1):
        med, se, resolved = saving(walls[0], walls[k])
        row = {"part": part["part"], "removed": part["removed"], "ms_median": float(np.median(walls[k])),
               "saved_ms": med, "saved_se_ms": se, "resolved": resolved, "saved_share": med / full_ms}
        if part.get("same_image"):
            img = bench.render_passes(passes, target, scene, small, rname, roots[part["part"]])
            row["max_abs_diff"] = float(np.abs(img - ref_img).max())
            if row["max_abs_diff"] > SAME_IMAGE_ATOL:
                raise LutaoError(f"{plan_name}: {v['name']} / {part['part']} is declared the same image but "
                                 f"differs by {row['max_abs_diff']:.2e}: the edit changes the algorithm")
        parts.append(row)
    return {"variant": v["name"], "target": target, "runtime": targets.get(target).runtime, "renderer": rname,
            "resolution": list(res), "scene": scene, "runs": runs, "ms_median": full_ms,
            "ms_min": full["ms_min"], "ms_max": full["ms_max"], "clock": bench.trusted_clock(full_ms, full["timer_query_ms"]),
            "floor_fetch_ms": floor["ms_median"], "floor_empty_ms": empty["ms_median"],
            "fetch_floor_ratio": full_ms / floor["ms_median"], "parts": parts,
            "sum_saved_ms": sum(q["saved_ms"] for q in parts)}


def markdown(records: list[dict]) -> list[str]:
    """One table per renderer: each variant, its floors, and what removing each part saves."""
    lines = ["## Where the time goes", "",
             "Each part removed on its own (harness/bench/ablation.toml), timed beside the unedited program "
             "in interleaved rounds (wall clock around draw + finish). Saved = the median over rounds of the "
             "variant's time less the time without that part, +- its robust standard error; '(noise)' where "
             "it is within twice that.", ""]
    for key in sorted({(r["runtime"], r["renderer"]) for r in records}):
        rows = [r for r in records if (r["runtime"], r["renderer"]) == key]
        res = "x".join(map(str, rows[0]["resolution"]))
        lines += [f"### {key[1]} ({key[0]}), {res}, scene {rows[0]['scene']}", "",
                  "| variant | ms | x fetch floor | x empty pass | part removed | ms without | saved ms | saved % |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in rows:
            head = (f"| {r['variant']} ({r['target']}) | {r['ms_median']:.1f} | {r['fetch_floor_ratio']:.2f} "
                    f"({r['floor_fetch_ms']:.1f} ms) | {r['ms_median'] / r['floor_empty_ms']:.1f} |")
            for p in r["parts"]:
                same = f" (same image, max diff {p['max_abs_diff']:.0e})" if "max_abs_diff" in p else ""
                noise = "" if p["resolved"] else " (noise)"
                lines.append(f"{head} {p['part']}: {p['removed']}{same} | {p['ms_median']:.1f} | "
                             f"{p['saved_ms']:+.1f} +- {p['saved_se_ms']:.1f}{noise} | {100 * p['saved_share']:+.0f}% |")
            lines.append(f"{head} sum of the savings above | - | {r['sum_saved_ms']:+.1f} | "
                         f"{100 * r['sum_saved_ms'] / r['ms_median']:+.0f}% |")
        lines.append("")
    return lines
