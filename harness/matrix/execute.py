"""One cell, top to bottom: inputs -> render -> oracle -> compare -> verdict -> artifacts -> record.

Each step is a stage module in harness/stages/; this file only strings them together for a cell of
the matrix, the way sokol-shdc's main strings its passes together.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import assets, programs, scenes, tools
from ..errors import CompileError, LutaoError
from ..runners.common import TextureInput
from ..stages import artifacts, compare, inputs, oracle, passes, render, score, verdict
from ..toolchain.variants import catalog
from .cells import Cell, original_for
from .profiles import profiles_for
from .record import CellRecord, Status


@functools.cache
def _original(variant: str, cell: Cell, noise_size: int, root: Path) -> np.ndarray:
    """The original algorithm on the same renderer (the cell's runtime), over the same noise texture."""
    si = inputs.scene_inputs(cell.scene, *cell.resolution, noise_size)
    return render.draw_variant("ssao_reflect", variant, cell.target, inputs.draw_inputs(si), root, cell.runtime)


def _provenance(cell: Cell, root: Path) -> dict[str, object]:
    fpath = programs.stage_path(root, cell.shader, cell.variant, cell.target, "frag")
    return {"profile": profiles_for(cell, root), "defines": cell.variant_info.defines, "tool_versions": tools.versions(),
            "shader_file": str(fpath.relative_to(assets.ROOT)) if fpath.is_relative_to(assets.ROOT) else str(fpath),
            "shader_sha256": hashlib.sha256(fpath.read_bytes()).hexdigest() if fpath.is_file() else None}


def _lut(cell: Cell, renderer: str) -> tuple[inputs.LutData | None, TextureInput | None]:
    spec = cell.lut
    if spec is None:
        return None, None
    v = cell.variant_info
    lut = inputs.lut_for(spec, v.samples, renderer, cell.runtime, v.noise_size)
    return lut, inputs.upload(lut, spec.format, cell.runtime)


@dataclass
class Judged:
    """What a cell's comparisons look at, besides the GPU's own image."""
    ref: oracle.Reference
    original: np.ndarray           # the original algorithm on the same renderer
    gt: scenes.GroundTruth
    floor: oracle.Floor            # the original under other noise seeds (model)
    blurred: np.ndarray            # the GPU image after the pipeline's blur
    original_blurred: np.ndarray


# The stages a cell reports as it goes (`on_stage`); the runner's hang deadline covers "render" only.
STAGES = ("inputs", "render", "oracle", "compare", "verdict", "artifacts")


def _no_report(stage: str) -> None:
    pass


def run_cell(cell: Cell, out: Path, root: Path = assets.ROOT, on_stage: Callable[[str], None] = _no_report
             ) -> CellRecord:
    """Everything one cell records. Raises only on harness bugs; GPU failures become statuses.

    `root` holds the generated programs: the repository, or a `lutao build --out` folder. `on_stage`
    hears each stage of STAGES as it begins, each once: the render stage draws the cell's program
    and the original it is judged against, the inputs of every later stage."""
    if passes.is_pass(cell.shader):
        return run_pass_cell(cell, out, root, on_stage)
    variant = cell.variant_info
    w, h = cell.resolution
    rec = CellRecord.of(cell, Status.PASS, **_provenance(cell, root))
    # 1. inputs
    on_stage("inputs")
    try:
        rec.renderer = render.renderer(cell.runtime)
    except LutaoError as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    si = inputs.for_variant(cell.scene, w, h, variant)
    try:
        lut, lut_tex = _lut(cell, rec.renderer)
    except inputs.Unsupported as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    draw_in = inputs.draw_inputs(si, lut_tex)
    # 2. render
    on_stage("render")
    rec.original_variant = original_for(cell)
    try:
        img = render.draw_variant(cell.shader, cell.variant, cell.target, draw_in, root, cell.runtime)
        original = _original(rec.original_variant, cell, si.noise_size, root)
    except inputs.Unsupported as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    except CompileError as e:
        return _ended(rec, Status.COMPILE_ERROR, str(e).splitlines()[0][:300], log=str(e))
    except LutaoError as e:
        return _ended(rec, Status.RENDER_ERROR, str(e).splitlines()[0][:300], log=str(e))
    # 3. oracle: the model's allowed answers, the original under other noise, ground truth
    on_stage("oracle")
    j = _judged(cell, img, original, si, lut, rec.original_variant)
    # 4. compare
    on_stage("compare")
    port = _port_metrics(cell, img, j.ref, si, lut)
    rec.metrics = port | _replacement_metrics(img, j, si) | {"vs_ground_truth": _accuracy(img, j.gt, si)}
    # 5. verdict
    on_stage("verdict")
    gaps = inputs.quirks_for(rec.renderer, str(cell.lut_format), cell.runtime)
    v = verdict.judge(rec.metrics, img, j.ref.rule, gaps, cell.lut_filter, rec.renderer, cell.target, cell.shader)
    rec.status, rec.explanation, rec.verdict, rec.verdicts = Status(v.status), v.explanation, v.verdict, v.verdicts
    # 6. artifacts
    on_stage("artifacts")
    rec.images = artifacts.save_cell_images(out, cell.id, {
        "gpu": img, "reference": j.ref.image, "diff": artifacts.heat(np.abs(img - j.ref.image)), "original": j.original,
        "original_twin": j.floor.images[1], "blurred": j.blurred, "original_blurred": j.original_blurred,
        "ground_truth": j.gt.ao})
    rec.image_sha256 = artifacts.image_digest(img)
    return rec


def run_pass_cell(cell: Cell, out: Path, root: Path = assets.ROOT, on_stage: Callable[[str], None] = _no_report
                  ) -> CellRecord:
    """A cell of a pass a bundle runs beside its AO pass (stages/passes.py): each of its draws against
    the pass's NumPy model, by thresholds.toml [vs_pass.<shader>]. No original, noise floor or ground
    truth: a pass has no AO of its own to judge. It speaks for no device profile (those say which AO
    configurations ship), so its record has none."""
    w, h = cell.resolution
    rec = CellRecord.of(cell, Status.PASS, **_provenance(cell, root))
    rec.profile = []
    on_stage("inputs")
    try:
        rec.renderer = render.renderer(cell.runtime)
    except LutaoError as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    ds = passes.draws(cell.variant_info, cell.scene, w, h)
    on_stage("render")
    try:
        prog = programs.load(cell.shader, cell.variant, cell.target, root)
        gpu = [render.runner(cell.runtime).render(prog, d.inputs) for d in ds]
    except CompileError as e:
        return _ended(rec, Status.COMPILE_ERROR, str(e).splitlines()[0][:300], log=str(e))
    except LutaoError as e:
        return _ended(rec, Status.RENDER_ERROR, str(e).splitlines()[0][:300], log=str(e))
    on_stage("oracle")
    j = passes.judged(ds, gpu)
    on_stage("compare")
    t = verdict.pass_thresholds(cell.shader)
    m = compare.vs_reference(j.gpu, j.lo, j.hi, j.ambiguous, t | {"warn": verdict.thresholds()["vs_reference"]["warn"]})
    m.pop("one_sample_percent")
    m.pop("one_sample")
    rec.metrics = {"vs_reference": m | {"rule": f"vs_pass.{cell.shader}", "draws": passes.per_draw(ds, gpu)}}
    on_stage("verdict")
    status, rec.explanation = verdict.pass_status(m, j.gpu, cell.shader)
    rec.status = Status(status)
    on_stage("artifacts")
    gpu_j = [d.answer.judged(x) for d, x in zip(ds, gpu, strict=True)]
    ref_j = [d.answer.image for d in ds]
    diff = [np.abs(a - np.clip(a, d.answer.lo, d.answer.hi)).max(axis=-1) for a, d in zip(gpu_j, ds, strict=True)]
    rec.images = artifacts.save_cell_images(out, cell.id, {
        "gpu": passes.picture(gpu_j), "reference": passes.picture(ref_j),
        "diff": artifacts.heat(np.concatenate(diff, axis=1))})
    rec.image_sha256 = artifacts.image_digest(np.stack(gpu))
    return rec


def _judged(cell: Cell, img: np.ndarray, original: np.ndarray, si: inputs.SceneInputs, lut: inputs.LutData | None,
            original_variant: str) -> Judged:
    to = verdict.thresholds()["vs_original"]
    w, h = cell.resolution
    ref = oracle.reference(cell.variant_info, si.reference(), lut.returned if lut else None)
    floor = oracle.noise_floor(catalog()["ssao_reflect"].variants[original_variant], si, to["floor_seeds"],
                               to["blur_size"])
    g = si.gbuffer.encoded
    return Judged(ref, original, score.ground_truth(si.scene, w, h), floor, score.blur(img, g, to["blur_size"]),
                  score.blur(original, g, to["blur_size"]))


def _ended(rec: CellRecord, status: Status, explanation: str, log: str = "") -> CellRecord:
    rec.status, rec.explanation, rec.log = status, explanation, log
    return rec


def _port_metrics(cell: Cell, img: np.ndarray, ref: oracle.Reference, si: inputs.SceneInputs,
                  lut: inputs.LutData | None) -> dict[str, object]:
    """Is the port right: the GPU against the model, and what mediump changes. (A second
    translator's target is a cell of its own, judged against the model like the first; how two
    translators agree on any shader is the conformance run's judgement, beyond the renderers' spread.)"""
    th = verdict.thresholds()["vs_reference"]
    t = th[ref.rule] | {"warn": th["warn"]}
    metrics: dict[str, object] = {
        "vs_reference": compare.vs_reference(img, ref.lo, ref.hi, ref.ambiguous, t, ref.gap_mean,
                                             cell.variant_info.samples) | {"rule": ref.rule}}
    if oracle.needs_mediump_models(cell.variant_info):
        mm = oracle.mediump_models(cell.variant_info, si.reference(), lut.returned if lut else None, ref)
        metrics |= compare.mediump_metrics(mm.binary16, mm.float32, mm.by_stage, si.gbuffer.mask,
                                           cell.variant_info.samples)
    return metrics


def _replacement_metrics(img: np.ndarray, j: Judged, si: inputs.SceneInputs) -> dict[str, object]:
    """Is it a replacement for the original: raw, after the blur, and what noise alone does."""
    geo = si.gbuffer.mask
    fs = compare.floor_stats(j.floor.images, j.floor.blurred, geo)
    v = verdict.vs_original(img, j.original, j.blurred, j.original_blurred, geo, fs)
    return {"vs_original": v["raw"], "vs_original_blurred": v["blurred"], "vs_original_floor": fs}


def _accuracy(img: np.ndarray, gt: scenes.GroundTruth, si: inputs.SceneInputs) -> dict[str, object]:
    """How right is it: against ray-cast ground truth, with the headline score (score.py)."""
    tg = verdict.thresholds()["vs_ground_truth"]
    m = compare.compare(img, gt.ao.astype(np.float32), tg["fail"], tg["warn"], gt.mask)
    s = score.score(img, gt.ao, gt.stderr, si.gbuffer.encoded, gt.mask, verdict.thresholds()["vs_original"]["blur_size"])
    return m | {k: v for k, v in s.to_json().items() if k != "pixels"} | {"gt_rays": gt.rays}
