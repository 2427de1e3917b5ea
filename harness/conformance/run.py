"""The conformance run of a user's programs, stage by stage: draw every program on its runtime,
judge it (judge.py), write what a person looks at, and say what failed. The stages are called once
each, in order; nothing here re-enters an earlier one."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import targets
from ..errors import CompileError, LutaoError, RendererUnavailable
from ..files import atomic_write
from ..runners.common import DrawInputs, Program
from . import inputs, judge, models, programs

RESULTS_VERSION = 1


def _gl(p: Program, i: DrawInputs) -> np.ndarray:
    from ..runners import gl
    return gl.render(p, i)


def _wgpu(p: Program, i: DrawInputs) -> np.ndarray:
    from ..runners import wgpu_runner
    return wgpu_runner.render(p, i)


def _renderer(runtime: str) -> str:
    if runtime == "gl":
        from ..runners import gl
        return gl.renderer_string()
    from ..runners import wgpu_runner
    return wgpu_runner.renderer_string()


# The runtimes a user's program is drawn on, by the runtime a target names (targets.py).
RUNTIMES: dict[str, Callable[[Program, DrawInputs], np.ndarray]] = {"gl": _gl, "wgpu": _wgpu}


@dataclass
class Outcome:
    records: list[dict] = field(default_factory=list)
    results: Path | None = None

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.records if r["status"] != "pass"]


def precision_of(d: programs.Drawable, fp16emu: bool) -> str:
    """What a drawn program computes at: `mediump-fp16emu` (rounded to binary16 at every relaxed
    operation), `mediump` (a mediump policy through SPIRV-Cross, which writes mediump temporaries
    that a driver may honour: llvmpipe does, measured) or `highp` (naga ignores the policy)."""
    if fp16emu:
        return "mediump-fp16emu"
    if d.precision_policy == "mediump" and targets.get(d.target).translator == "spirv-cross":
        return "mediump"
    return "highp"


def single_line(message: str) -> str:
    """A driver's error in one line: its first line that says `error`."""
    lines = [ln.strip() for ln in message.splitlines() if ln.strip()]
    return next((ln for ln in lines if "error" in ln.lower() and ":" in ln), lines[0] if lines else "")[:300]


def _pairs_by_texture(drawables: list[programs.Drawable]) -> dict[str, str]:
    """texture -> its sampler, where every program that names the pair names the same one."""
    seen: dict[str, set[str]] = {}
    for d in drawables:
        for t, s in d.pairs:
            if s:
                seen.setdefault(t, set()).add(s)
    return {t: next(iter(s)) for t, s in seen.items() if len(s) == 1}


def _expect_for(expect: dict[str, Path], group: str, groups: list[str]) -> Path | None:
    if "" in expect:
        return expect[""]
    return expect.get(group)


def check_expect(expect: dict[str, Path], groups: list[str]) -> None:
    if "" in expect and len(groups) > 1:
        raise LutaoError(f"--expect IMAGE: the build has {len(groups)} shader variants ({', '.join(groups)}); "
                         "give --expect SHADER.VARIANT=IMAGE for each")
    unknown = sorted(set(expect) - set(groups) - {""})
    if unknown:
        raise LutaoError(f"--expect {', '.join(unknown)}: no such shader variant (the build has {', '.join(groups)})")


def conformance(build: Path, out: Path, given: inputs.Given, expect: dict[str, Path] | None = None,
                model: str | None = None, overrides: dict[str, float | None] | None = None,
                fp16_build: Path | None = None) -> Outcome:
    from ..scenes.export import write_image
    from ..stages.artifacts import heat, save_png

    drawables = programs.load(build)
    fp16 = programs.load(fp16_build) if fp16_build else []
    inputs.check_against(given, drawables)
    groups = sorted({f"{d.shader}.{d.variant}" for d in drawables})
    expect = expect or {}
    check_expect(expect, groups)
    fn = models.get(model) if model else None
    images = {n: inputs.read_image(p) for n, p in given.images.items()}
    goldens = {g: inputs.read_image(p) for g, p in expect.items()}
    paired = _pairs_by_texture(drawables)
    over = overrides or {}
    b_diff, b_fp16 = judge.bars("differential"), judge.bars("mediump")
    # More pixels than this jumping under a 1/256-pixel shift: the run cannot judge the program.
    jump, ambiguous_max = judge.ambiguity()
    b_expect, b_model = judge.bars("expect").with_overrides(**over), judge.bars("model").with_overrides(**over)

    drawn: dict[str, np.ndarray] = {}
    shifted: dict[str, list[np.ndarray]] = {}
    records: dict[str, dict] = {}
    renderers: dict[str, str] = {}
    for d in [*drawables, *fp16]:
        key = d.key + (".fp16emu" if d in fp16 else "")
        rec = {"key": key, "shader": d.shader, "variant": d.variant, "target": d.target, "runtime": d.runtime,
               "file": str(d.file), "precision": precision_of(d, d in fp16), "checks": {}}
        records[key] = rec
        try:
            di = inputs.draw_inputs(d, given, images, paired)
            img = RUNTIMES[d.runtime](d.program, di)
            # The same program with its sample positions moved 1/256 pixel each way: where that
            # changes the image, two renderers may round either way (judge.spread).
            shifted[key] = [RUNTIMES[d.runtime](programs.jittered(d, (s / (256 * di.width), s / (256 * di.height))), di)
                            for s in (1.0, -1.0)]
            rec["renderer"] = renderers.setdefault(d.runtime, _renderer(d.runtime))
        except RendererUnavailable as e:
            rec.update(status="skipped", reason=str(e))
            continue
        except CompileError as e:
            if d.incompatibilities:
                # A listed incompatibility the driver here has: not the program's fault.
                rec.update(status="unsupported", reason=f"{'; '.join(d.incompatibilities)}; the driver here: "
                                                        f"{single_line(str(e))}")
            else:
                rec.update(status="render_error", reason=str(e))
            continue
        drawn[key] = img.astype(np.float32)
        rec["size"] = [di.width, di.height]

    for g in groups:
        mine = {k: v for k, v in drawn.items() if f"{records[k]['shader']}.{records[k]['variant']}" == g}
        if not mine:
            continue
        # Like is judged with like: the targets that compute at highp against each other; those
        # that lower precision (mediump written out, binary16 emulated) against their median.
        high = {k: v for k, v in mine.items() if records[k]["precision"] == "highp"}
        if not high:
            high = {k: v for k, v in mine.items() if records[k]["precision"] == "mediump"}
        low = [k for k in mine if k not in high]
        slack = np.zeros(next(iter(mine.values())).shape[:2])
        for k in mine:
            if drawn[k].shape[:2] == slack.shape:
                slack = np.maximum(slack, judge.spread(drawn[k], shifted[k]))
        share = 100.0 * float((slack > jump).mean())
        for k in mine:
            records[k]["ambiguous_percent"] = share
        mediump = [k for k in low if records[k]["precision"] == "mediump"]
        for k, r in judge.differential(high, b_diff, slack).items():
            if r["verdict"] == "unjudged" and mediump:
                # The one highp target, against the targets that write mediump (which are judged
                # against it): by the mediump bars, the only agreement they promise.
                r = judge.idiff(mine[k], judge.consensus([mine[j] for j in mediump]), b_fp16, slack) | {
                    "against": sorted(mediump), "note": "the only highp target: judged against the mediump ones"}
            records[k]["checks"]["differential"] = r
        if high:
            med = judge.consensus(list(high.values()))
            for k in low:
                records[k]["checks"]["mediump"] = judge.idiff(mine[k], med, b_fp16, slack) | {"against": sorted(high)}
        golden = _expect_for(expect, g, groups)
        if golden is not None:
            gi = goldens[next(k for k, p in expect.items() if p == golden)]
            gf = gi.astype(np.float64) / 255.0 if gi.dtype == np.uint8 else gi.astype(np.float64)
            for k, img in mine.items():
                records[k]["checks"]["expect"] = judge.idiff(img, gf, b_expect, slack) | {"image": str(golden)}
        if fn is not None and mine:
            rec0 = records[next(iter(mine))]
            w, h = rec0["size"]
            d0 = next(d for d in drawables if f"{d.shader}.{d.variant}" == g)
            tex = {n: (a.astype(np.float64) / 255.0 if a.dtype == np.uint8 else a.astype(np.float64))
                   for n, a in images.items()}
            want = np.asarray(fn(tex, dict(given.uniforms), w, h, dict(d0.program.frag.defines)), dtype=np.float64)
            if want.ndim != 3 or want.shape[:2] != (h, w) or want.shape[2] not in (3, 4):
                raise LutaoError(f"--model {model}: returned an array of shape {want.shape}; it must be ({h}, {w}, 3 or 4)")
            c = want.shape[2]      # a model of RGB only is judged on RGB
            for k, img in mine.items():
                records[k]["checks"]["model"] = judge.idiff(img[..., :c], want, b_model, slack) | {"model": model}

    imgdir = out / "images"
    for k, rec in records.items():
        if k not in drawn:
            continue
        verdicts = [c["verdict"] for c in rec["checks"].values()]
        if rec.get("ambiguous_percent", 0.0) > ambiguous_max:
            rec.update(status="fail", reason=f"{rec['ambiguous_percent']:.3g}% of pixels jump by more than {jump:g} when the "
                       f"sample positions move 1/256 pixel (more than {ambiguous_max:g}%): at these inputs the program samples texel or "
                       "depth edges almost everywhere and no renderer's answer can be told right from wrong; choose inputs "
                       "whose sampling positions are not on texel edges (another --size, offsets, filtering)")
        elif not verdicts or all(v == "unjudged" for v in verdicts):
            rec.update(status="unjudged", reason="nothing to judge it against: one target only; give --expect or --model")
        elif "fail" in verdicts:
            rec.update(status="fail", reason="; ".join(f"{n}: max {c['max']:.4g}, {c['fail_percent']:.3g}% over "
                                                        f"{c['bars']['fail']:g}" if "max" in c else f"{n}: {c.get('reason')}"
                                                        for n, c in rec["checks"].items() if c["verdict"] == "fail"))
        else:
            rec["status"] = "warn" if "warn" in verdicts else "pass"
        img = drawn[k]
        write_image(imgdir / f"{k}.exr", img, "float")
        save_png(imgdir / f"{k}.png", np.clip(img[..., :3], 0, 1))
        rec["images"] = {"exr": str(imgdir / f"{k}.exr"), "png": str(imgdir / f"{k}.png")}
        ref = rec["checks"].get("differential") or rec["checks"].get("mediump")
        if ref and rec["status"] == "fail" and "against" in ref:
            # What it was judged against: the median of all (differential, three or more), the
            # other one (two), the highp median (mediump).
            them = [drawn[j] for j in ref["against"]]
            diff3 = "differential" in rec["checks"] and len(them) >= 2 and "note" not in ref
            med = judge.consensus([img, *them] if diff3 else them)
            save_png(imgdir / f"{k}.diff.png", heat(np.abs(img - med).max(axis=2)))
            rec["images"]["diff"] = str(imgdir / f"{k}.diff.png")
        rec["sha256"] = hashlib.sha256(img.tobytes()).hexdigest()
    result = {"results_version": RESULTS_VERSION, "build": str(build), "renderers": renderers,
              "inputs": {n: str(p) for n, p in given.images.items()}, "uniforms": given.uniforms,
              "samplers": given.samplers, "records": list(records.values())}
    path = atomic_write(out / "results.json", json.dumps(result, indent=1, sort_keys=True, default=list) + "\n")
    return Outcome(list(records.values()), path)
