"""The conformance run of a user's programs, stage by stage: draw every program on its runtime,
judge it (judge.py), write what a person looks at, and say what failed. The stages are called once
each, in order; nothing here re-enters an earlier one."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import runtimes, targets
from ..errors import CompileError, LutaoError, RendererUnavailable
from ..files import atomic_write, read_json
from ..runners.common import KINDS, DrawInputs, Program
from ..toolchain import precision
from . import inputs, judge, models, programs, shards
from .mesh import Mesh
from .mesh import get as mesh_of

RESULTS_VERSION = 1


def _draw(runtime: str, p: Program, i: DrawInputs) -> np.ndarray:
    return runtimes.runner(runtime).render(p, i)  # type: ignore[attr-defined]


def _renderer(runtime: str) -> str:
    return runtimes.runner(runtime).renderer_string()  # type: ignore[attr-defined]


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


def precision_check(d: programs.Drawable) -> dict:
    """The static precision rule (toolchain/precision.py) on the program's files as they stand: its
    fragment stage and, for a vertex + fragment pair, its vertex stage (by that stage's own record)."""
    lang = d.program.target.language
    checks = [_static(d.file, lang, d.precision_policy, d.lowered_precision, d.built_sha256, "frag")]
    if d.vertex_file is not None:
        st = read_json(d.vertex_file.parent / "manifest.json", "rebuild the folder")["stages"].get(d.vertex_file.name, {})
        checks.append(_static(d.vertex_file, lang, st.get("precision_policy", d.precision_policy),
                              st.get("lowered_precision"), st.get("sha256"), "vert"))
    if len(checks) == 1:
        return checks[0]
    failed = [c for c in checks if c["verdict"] == "fail"]
    return {"verdict": "fail" if failed else "pass", "policy": d.precision_policy,
            "edited": any(c.get("edited") for c in checks),
            "lowered_by_build": sum(c.get("lowered_by_build", 0) for c in checks),
            "demotions": [x for c in checks for x in c.get("demotions", [])]} | (
        {"reason": "; ".join(c["reason"] for c in failed)} if failed else {})


def _static(file: Path, language: str, policy: str, recorded: list[str] | None, built: str | None, stage: str) -> dict:
    text = file.read_text()
    return precision.check(str(file), text, language, policy, recorded, built,
                           hashlib.sha256(text.encode()).hexdigest(), stage)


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
    out = {t: next(iter(s)) for t, s in seen.items() if len(s) == 1}
    # naga's GLSL names no sampler; where the programs declare one sampler only, it is that one.
    every = {s for d in drawables for s in d.samplers} | {s for ss in seen.values() for s in ss}
    if len(every) == 1:
        out |= {t: next(iter(every)) for d in drawables for t, _ in d.pairs if t not in out}
    return out


def check_expect(expect: dict[str, Path], groups: list[str]) -> None:
    groups = [g for g in groups if not extra_output(g)]     # a golden image is SV_Target0's
    if "" in expect and len(groups) > 1:
        raise LutaoError(f"--expect IMAGE: the build has {len(groups)} shader variants ({', '.join(groups)}); "
                         "give --expect SHADER.VARIANT=IMAGE for each")
    unknown = sorted(set(expect) - set(groups) - {""})
    if unknown:
        raise LutaoError(f"--expect {', '.join(unknown)}: no such shader variant (the build has {', '.join(groups)})")


@dataclass
class Setup:
    """What every stage of one run reads: the programs, the inputs as uploaded, the bars."""
    drawables: list[programs.Drawable]
    fp16: list[programs.Drawable]
    given: inputs.Given
    groups: list[str]
    images: dict[str, np.ndarray]
    goldens: dict[str, tuple[np.ndarray, int]]   # pixels, and the channels the file holds
    expect: dict[str, Path]
    model: str | None
    bars: dict[str, judge.Bars]
    shard: dict | None = None        # shards.info when this run is one shard of a CI matrix
    unbuilt: list[dict] = field(default_factory=list)   # targets the build could not write: failing rows
    mesh: Mesh | None = None         # what vertex + fragment pairs are drawn with (--mesh)


@dataclass
class Drawn:
    records: dict[str, dict] = field(default_factory=dict)
    images: dict[str, np.ndarray] = field(default_factory=dict)
    shifted: dict[str, list[np.ndarray]] = field(default_factory=dict)
    renderers: dict[str, str] = field(default_factory=dict)
    # What a program was judged against by --expect / --model (its heat map shows the failing one).
    wanted: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)


def conformance(build: Path, out: Path, given: inputs.Given, expect: dict[str, Path] | None = None,
                model: str | None = None, overrides: dict[str, float | None] | None = None,
                fp16_build: Path | None = None, only_runtimes: list[str] | None = None,
                which: tuple[int, int] | None = None, unbuilt: list[dict] | None = None) -> Outcome:
    """The stages in order, each once: set up -> draw -> judge -> write. With `which` = (I, N), only
    shard I of N of the shader variants is drawn and judged (shards.py), and results.json says so.
    `unbuilt`: the targets the build could not write ({shader, variant, target, reason}), each a
    failing row of the run."""
    s = setup(build, given, expect or {}, model, overrides or {}, fp16_build, only_runtimes, which, unbuilt or [])
    d = draw_all(s)
    for g in s.groups:
        judge_group(s, d, g)
    return write(out, build, s, d, {"shard": s.shard} if s.shard else {})


def setup(build: Path, given: inputs.Given, expect: dict[str, Path], model: str | None,
          over: dict[str, float | None], fp16_build: Path | None, only_runtimes: list[str] | None,
          which: tuple[int, int] | None = None, unbuilt: list[dict] | None = None) -> Setup:
    unbuilt = unbuilt or []
    refused: dict[str, dict] = {}
    every = programs.load(build, only_runtimes, allow_empty=bool(unbuilt), refused=refused)
    # Programs lutao cannot draw (two cbuffers, a storage buffer) are rows that say why.
    unbuilt = unbuilt + [u | {"status": "unsupported"} for u in refused.values()]
    # The inputs are checked against every program, a shard's or not: each shard of a CI matrix
    # refuses what the unsharded run refuses.
    inputs.check_against(given, every, programs.vertex_uniforms(build))
    all_groups = sorted({f"{d.shader}.{d.variant}" for d in every} | {f"{u['shader']}.{u['variant']}" for u in unbuilt})
    check_expect(expect, all_groups)
    chosen = set(shards.select(all_groups, *which) if which else all_groups)

    def mine(ds: list[programs.Drawable]) -> list[programs.Drawable]:
        return [d for d in ds if f"{d.shader}.{d.variant}" in chosen]
    drawables = mine(every)
    fp16 = mine(programs.load(fp16_build, only_runtimes)) if fp16_build else []
    groups = sorted({f"{d.shader}.{d.variant}" for d in drawables})
    if model:
        models.get(model)
    bars = {"differential": judge.bars("differential"), "mediump": judge.bars("mediump"),
            "expect": judge.bars("expect").with_overrides(**over), "model": judge.bars("model").with_overrides(**over)}
    kinds = inputs.texture_kinds(every)
    images = {n: inputs.read_stack(n, kinds.get(n, "Texture2D"), p) for n, p in given.images.items()}
    goldens = {g: inputs.read_image(p) for g, p in expect.items()}
    # The size every program is drawn at (inputs.draw_inputs' rule): a golden of another size is a
    # bad input, said before anything is drawn, not a failure of every program.
    w, h = given.size or ((images[sorted(images)[0]].shape[-2], images[sorted(images)[0]].shape[-3]) if images else (0, 0))
    for g, (gi, _) in goldens.items():
        if w and gi.shape[:2] != (h, w):
            raise LutaoError(f"--expect {expect[g]}: {gi.shape[1]}x{gi.shape[0]}, but the programs are drawn at {w}x{h}; "
                             "give a golden image of that size (or --size WxH)")
    pairs = any(d.vertex_file for d in every)
    if given.mesh and not pairs:
        raise LutaoError(f"--mesh {given.mesh}: no program of {build} has a vertex stage of its own to draw it "
                         "with (a fragment stage alone is drawn full-screen)")
    return Setup(drawables, fp16, given, groups, images, goldens, expect, model, bars,
                 shards.info(all_groups, sorted(chosen), which) if which else None,
                 [u for u in unbuilt if f"{u['shader']}.{u['variant']}" in chosen],
                 mesh_of(given.mesh) if pairs else None)


def _key(d: programs.Drawable, fp16emu: bool) -> str:
    if not fp16emu:
        return d.key
    return d.key.replace("@", ".fp16emu@") if "@" in d.key else d.key + ".fp16emu"


def _not_drawable_on(d: programs.Drawable) -> str | None:
    """Why `d` is not drawn on its runtime, or None. Never with a texture of another kind than it
    samples: an unbound cube samples black on every target alike, which a differential judges
    equal (a false pass)."""
    browser = runtimes.get(d.runtime).browser
    if browser and d.vertex_file is not None:
        return (f"{d.runtime} draws through the bundles' modules, which draw lutao's full-screen vertex stage; a "
                "vertex + fragment pair is drawn on gl and wgpu")
    odd = {t: k for t, k in d.texture_kinds.items() if k not in KINDS or (browser and k != "Texture2D")}
    if not odd:
        return None
    can = "2D textures (the bundles' modules bind no other kind)" if browser else ", ".join(KINDS)
    return (f"lutao matrix draws {d.runtime} programs that sample {can}; this one samples "
            + ", ".join(f"{t} (a {k})" for t, k in sorted(odd.items())) + ": judge it on the other runtimes or in "
            "your engine")


def draw_all(s: Setup) -> Drawn:
    """Every program on its runtime, and twice more with its sample positions moved 1/256 pixel
    each way: where that changes the image, two renderers may round either way (judge.spread)."""
    out = Drawn()
    for u in s.unbuilt:
        key = f"{u['shader']}.{u['variant']}.{u['target']}"
        out.records[key] = {"key": key, "shader": u["shader"], "variant": u["variant"], "target": u["target"],
                            "status": u.get("status", "not_built"), "reason": u["reason"], "checks": {}}
    paired = _pairs_by_texture(s.drawables)
    static: dict[Path, dict] = {}
    for d in [*s.drawables, *s.fp16]:
        key = _key(d, d in s.fp16)
        rec = out.records[key] = {"key": key, "shader": d.shader, "variant": d.variant, "target": d.target,
                                  "runtime": d.runtime, "file": str(d.file), "precision": precision_of(d, d in s.fp16),
                                  "checks": {}} | ({"vertex_file": str(d.vertex_file)} if d.vertex_file else {}) \
            | ({"not_judged": d.not_judged} if d.not_judged else {}) | ({"output": f"SV_Target{d.output}"} if d.output else {})
        # Read from the text, not the image: every driver here ignores mediump, so a demoted
        # accumulator draws the same picture (issue 30). One verdict per file, on every runtime.
        if d.file not in static:
            static[d.file] = precision_check(d)
        rec["checks"]["precision"] = static[d.file]
        if (why := _not_drawable_on(d)) is not None:
            rec.update(status="unsupported", reason=why)
            continue
        try:
            di = dataclasses.replace(inputs.draw_inputs(d, s.given, s.images, paired, s.mesh), outputs=d.outputs,
                                     output=d.output)
            prog = programs.with_samplers(d, s.given.samplers, inputs.DEFAULT_SAMPLER)
            img = _draw(d.runtime, prog, di)
            shifts = [(k / (256 * di.width), k / (256 * di.height)) for k in (1.0, -1.0)]
            if d.vertex_file is not None and s.mesh is not None:
                # A pair's own vertex stage stays: its mesh moves by the 1/256 pixel instead.
                out.shifted[key] = [_draw(d.runtime, prog, dataclasses.replace(
                    di, attributes=inputs.attributes(d, s.mesh, sh))) for sh in shifts]
            else:
                out.shifted[key] = [_draw(d.runtime, dataclasses.replace(programs.jittered(d, sh),
                                                                         contract=prog.contract), di) for sh in shifts]
            # Once more with every texture black: an image that does not change did not read them.
            # (SV_Target0's: a further output may not read them, a G-buffer's normal say.)
            black = _draw(d.runtime, prog, inputs.blackened(di)) if di.textures and not d.output else None
            rec["renderer"] = out.renderers.setdefault(d.runtime, _renderer(d.runtime))
        except RendererUnavailable as e:
            rec.update(status="skipped", reason=str(e))
            continue
        except LutaoError as e:
            if not isinstance(e, CompileError) and not runtimes.get(d.runtime).browser:
                raise
            # The driver's or the page's refusal: this program's own (or, where the manifest lists
            # an extension some devices lack, this device's).
            where = "the browser here" if runtimes.get(d.runtime).browser else "the driver here"
            rec.update(status="unsupported", reason=f"{'; '.join(d.incompatibilities)}; {where}: {single_line(str(e))}")\
                if d.incompatibilities else rec.update(status="render_error", reason=str(e))
            continue
        out.images[key] = img.astype(np.float32)
        rec["size"] = [di.width, di.height]
        if (bad := judge.finite(out.images[key])) is not None:
            rec["checks"]["finite"] = bad
        elif (flat := judge.degenerate(out.images[key], black, sorted({n.split("|")[0] for n in di.textures}))) is not None:
            rec["checks"]["degenerate"] = flat
    return out


def extra_output(group: str) -> bool:
    """Whether a group is SV_Target1 or above (shader.variant:SV_TargetN), which a golden image or a
    model, both SV_Target0's, does not judge."""
    return ":SV_Target" in group


def judge_group(s: Setup, d: Drawn, g: str) -> None:
    """Every check of one shader variant's images; like is judged with like: the targets that
    compute at highp against each other, those that lower precision (mediump written out, binary16
    emulated) against the highp median, beyond the renderers' spread."""
    recs = d.records
    mine = {k: v for k, v in d.images.items() if f"{recs[k]['shader']}.{recs[k]['variant']}" == g}
    if not mine:
        return
    high = {k: v for k, v in mine.items() if recs[k]["precision"] == "highp"} or \
        {k: v for k, v in mine.items() if recs[k]["precision"] == "mediump"}
    low = [k for k in mine if k not in high]
    shape = next(iter(mine.values())).shape[:2]
    # The slack: the spread of every highp image, each one's own included (measured: a knife edge
    # moves with each renderer's rounding; without its own spread lutao's correct ssao_reflect
    # failed on crease, 0.03 at 2 pixels of 14400 where only it jumped). The binary16 images'
    # spread is not slack for anyone.
    slack = np.max(np.stack([judge.spread(mine[k], d.shifted[k]) for k in high if mine[k].shape[:2] == shape]
                            or [np.zeros(shape)]), axis=0)
    jump, _ = judge.ambiguity()
    for k in mine:
        recs[k]["ambiguous_percent"] = 100.0 * float((slack > jump).mean())
    b = s.bars
    mediump = [k for k in low if recs[k]["precision"] == "mediump"]
    for k, r in judge.differential(high, b["differential"], slack).items():
        if r["verdict"] == "unjudged" and mediump:
            # The one highp target, against the targets that write mediump (which are judged
            # against it): by the mediump bars, the only agreement they promise.
            r = judge.idiff(mine[k], judge.consensus([mine[j] for j in mediump]), b["mediump"], slack) | {
                "against": sorted(mediump), "note": "the only highp target: judged against the mediump ones"}
        recs[k]["checks"]["differential"] = r
    split = judge.translator_split({k: recs[k]["checks"]["differential"]["verdict"] for k in high},
                                   {k: targets.get(recs[k]["target"]).translator for k in high})
    # A golden image and a model are SV_Target0's (_against_given): they decide nothing of SV_Target1.
    given = not extra_output(g) and (s.expect.get("", s.expect.get(g)) is not None or bool(s.model))
    if split and not given:
        for k in high:
            if targets.get(recs[k]["target"]).translator == split[1]:
                recs[k]["checks"]["differential"] |= {
                    "verdict": "fail", "reason": f"every {split[0]} program disagrees with every {split[1]} one: the "
                    "median is the translator with more targets, not the right one; --expect or --model decides"}
    _one_translator(recs, high, given)
    if not high:
        return
    med = judge.consensus(list(high.values()))
    for k in low:
        recs[k]["checks"]["mediump"] = judge.idiff(mine[k], med, b["mediump"], slack) | {"against": sorted(high)}
    _against_given(s, recs, mine, g, slack, d.wanted)
    for k in mine:
        c = recs[k]["checks"]
        if c.get("differential", {}).get("verdict") == "fail" and any(
                c.get(n, {}).get("verdict") == "pass" for n in ("expect", "model")):
            # The golden image or the model is the authority: a program that matches it and not the
            # other targets is right, and they fail by it (a bug common to a translator, or one of two).
            c["differential"] = c["differential"] | {"verdict": "unjudged", "note": "disagrees with the other "
                                                     "targets but matches --expect/--model, which decide"}
        if "degenerate" in c and ("expect" in c or "model" in c):
            # A golden image or a model judges what the image is, so a constant program's own
            # constant can be right: said, not failed.
            c["degenerate"] = c["degenerate"] | {"verdict": "warn"}


def _one_translator(recs: dict[str, dict], high: dict[str, np.ndarray], given: bool) -> None:
    """Where every program judged against the others is of one translator (the others unsupported
    or not built), the differential is a vote of that translator with itself: said in each row."""
    by = {targets.get(recs[k]["target"]).translator for k in high}
    if len(high) > 1 and len(by) == 1 and not given:
        for k in high:
            recs[k]["one_translator"] = next(iter(by))


def _against_given(s: Setup, recs: dict[str, dict], mine: dict[str, np.ndarray], g: str, slack: np.ndarray,
                   wanted: dict[tuple[str, str], np.ndarray] | None = None) -> None:
    """The checks against what the user gave: a golden image (--expect), a NumPy model (--model)."""
    b = s.bars
    if extra_output(g):
        return      # a golden image and a model are SV_Target0's: SV_Target1 and above are judged differentially
    golden = s.expect.get("", s.expect.get(g))
    if golden is not None:
        gi, c = s.goldens["" if "" in s.expect else g]     # an RGB file (the run's own PNGs) is judged on RGB
        gf = gi.astype(np.float64) / 255.0 if gi.dtype == np.uint8 else gi.astype(np.float64)
        for k, img in mine.items():
            recs[k]["checks"]["expect"] = judge.idiff(img[..., :c], gf[..., :c], b["expect"], slack,
                                                      1.0 / 255.0 if gi.dtype == np.uint8 else None) | {"image": str(golden)}
            if wanted is not None:
                wanted[(k, "expect")] = gf[..., :c]
    if s.model:
        want = _model_image(s, g, recs[next(iter(mine))]["size"])
        for k, img in mine.items():   # a model of RGB only is judged on RGB
            recs[k]["checks"]["model"] = judge.idiff(img[..., :want.shape[2]], want, b["model"], slack) | {"model": s.model}
            if wanted is not None:
                wanted[(k, "model")] = want


def _model_image(s: Setup, g: str, size: list[int]) -> np.ndarray:
    w, h = size
    d0 = next(d for d in s.drawables if f"{d.shader}.{d.variant}" == g)
    tex = {n: (a.astype(np.float64) / 255.0 if a.dtype == np.uint8 else a.astype(np.float64)) for n, a in s.images.items()}
    want = models.call(str(s.model), tex, dict(s.given.uniforms), w, h, dict(d0.program.frag.defines))
    if want.ndim != 3 or want.shape[:2] != (h, w) or want.shape[2] not in (3, 4):
        raise LutaoError(f"--model {s.model}: returned an array of shape {want.shape}; it must be ({h}, {w}, 3 or 4)")
    if not np.isfinite(want).all():
        raise LutaoError(f"--model {s.model}: returned NaN or infinity at {int((~np.isfinite(want)).any(axis=2).sum())} "
                         "pixels; a model's image must be finite")
    return want


def status(rec: dict) -> None:
    """A record's status from its checks (and the share of pixels no answer can be judged on)."""
    jump, ambiguous_max = judge.ambiguity()
    verdicts = [c["verdict"] for c in rec["checks"].values()]
    # The static precision check passing judges no image: alone it does not make a program pass.
    judged = [c["verdict"] for n, c in rec["checks"].items() if n != "precision" or c["verdict"] != "pass"]
    if rec.get("ambiguous_percent", 0.0) > ambiguous_max:
        rec.update(status="fail", reason=f"{rec['ambiguous_percent']:.3g}% of pixels jump by more than {jump:g} when the "
                   f"sample positions move 1/256 pixel (more than {ambiguous_max:g}%): at these inputs the program "
                   "samples texel or depth edges almost everywhere and no renderer's answer can be told right from "
                   "wrong; choose inputs whose sampling positions are not on texel edges (another --size, offsets, filtering)")
        static_failure(rec)
    elif not judged or all(v == "unjudged" for v in judged):
        rec.update(status="unjudged", reason="nothing to judge it against: one target only; give --expect or --model")
    elif "fail" in verdicts:
        rec.update(status="fail", reason="; ".join(
            f"{n}: {c['reason']}" if c.get("reason") else f"{n}: max {c['max']:.4g}, {c['fail_percent']:.3g}% over "
            f"{c['bars']['fail']:g}" for n, c in rec["checks"].items() if c["verdict"] == "fail"))
    elif "warn" in verdicts:
        rec.update(status="warn", reason="; ".join(
            f"{n}: {c['warn_percent']:.3g}% of pixels over {c['bars']['warn']:g} (max {c['max']:.3g}, under the fail bar "
            f"{c['bars']['fail']:g})" if "warn_percent" in c else f"{n}: {c.get('reason')}"
            for n, c in rec["checks"].items() if c["verdict"] == "warn"))
    else:
        rec["status"] = "pass"
    if rec["status"] not in ("pass", "warn", "unjudged"):
        return
    # Never a silent pass: what a planted bug could hide in is said in the row.
    why = []
    if any("SV_Depth" in n for n in rec.get("not_judged", [])):
        why.append("no runtime here reads depth back")
    if any("SV_Target" in n for n in rec.get("not_judged", [])):
        why.append("the browser runtimes draw SV_Target0 only, gl and wgpu every colour output")
    notes = [f"not judged: {', '.join(rec['not_judged'])} ({'; '.join(why)}); check them in your engine"
             ] if rec.get("not_judged") else []
    if (t := rec.get("one_translator")) and rec["status"] != "unjudged":
        notes.append(f"judged only against programs that {t} wrote too (no other translator's program was "
                     f"drawn): a bug of {t} is in every one of them alike; --expect or --model judges it")
    if notes:
        rec["note"] = "; ".join(notes)


def static_failure(rec: dict) -> None:
    """A demotion found in the program's text fails it whatever its image did: drawn or not
    (render_error, unsupported, skipped), unjudged, or failing for another reason too."""
    c = rec["checks"].get("precision")
    if not c or c["verdict"] != "fail" or f"precision: {c['reason']}" in rec.get("reason", ""):
        return
    before = f"; {rec['status']}: {rec['reason']}" if rec.get("status") and rec.get("reason") else ""
    rec.update(status="fail", reason=f"precision: {c['reason']}{before}")


def write(out: Path, build: Path, s: Setup, d: Drawn, extra: dict | None = None) -> Outcome:
    """Images (EXR exact, PNG to look at, a heat map beside each failing one) and results.json."""
    from ..scenes.export import write_image
    from ..stages.artifacts import heat, save_png
    imgdir = out / "images"
    for k, rec in d.records.items():
        if k not in d.images:
            static_failure(rec)
            continue
        status(rec)
        img = d.images[k]
        write_image(imgdir / f"{k}.exr", img, "float")
        save_png(imgdir / f"{k}.png", np.clip(img[..., :3], 0, 1))
        rec["images"] = {"exr": str(imgdir / f"{k}.exr"), "png": str(imgdir / f"{k}.png")}
        ref = rec["checks"].get("differential") or rec["checks"].get("mediump")
        given = next((n for n in ("expect", "model") if rec["checks"].get(n, {}).get("verdict") == "fail"
                      and (k, n) in d.wanted), None)
        if rec["status"] == "fail" and given:
            # The check that failed it is the golden image or the model: the map is against that.
            want = d.wanted[(k, given)]
            save_png(imgdir / f"{k}.diff.png", heat(np.abs(img[..., :want.shape[2]] - want).max(axis=2)))
            rec["images"]["diff"] = str(imgdir / f"{k}.diff.png")
        elif ref and rec["status"] == "fail" and "against" in ref:
            # What it was judged against: the median of all (differential, three or more), the
            # other one (two), the highp median (mediump).
            them = [d.images[j] for j in ref["against"]]
            all3 = "differential" in rec["checks"] and len(them) >= 2 and "note" not in ref
            save_png(imgdir / f"{k}.diff.png", heat(np.abs(img - judge.consensus([img, *them] if all3 else them)).max(axis=2)))
            rec["images"]["diff"] = str(imgdir / f"{k}.diff.png")
        rec["sha256"] = hashlib.sha256(img.tobytes()).hexdigest()
    result = {"results_version": RESULTS_VERSION, "build": str(build), "renderers": d.renderers,
              "inputs": {n: ",".join(str(x) for x in p) for n, p in s.given.images.items()}, "uniforms": s.given.uniforms,
              "samplers": s.given.samplers, "records": list(d.records.values())} | (extra or {}) \
        | ({"mesh": s.mesh.name} if s.mesh else {})
    path = atomic_write(out / "results.json", json.dumps(judge.strict(result), indent=1, sort_keys=True, default=list, allow_nan=False) + "\n")
    return Outcome(list(d.records.values()), path)
