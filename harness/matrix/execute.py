"""One cell, top to bottom: inputs -> render -> oracle -> compare -> verdict -> artifacts -> record.

Each step is a stage module in harness/stages/; this file only strings them together for a cell of
the matrix, the way sokol-shdc's main strings its passes together.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

import lutgen

from .. import REPO_ROOT, programs, scenes, targets, tools
from ..errors import LutaoError
from ..runners.common import DrawInputs, TextureInput
from ..stages import artifacts, compare, inputs, oracle, render, verdict
from ..toolchain.variants import catalog
from .cells import Cell
from .profiles import profiles_for
from .record import CellRecord, Status


def original_for(cell: Cell) -> str:
    """The ssao_reflect variant a cell is compared with: same sample count, same noise handling, highp."""
    shaders = catalog()
    v = cell.variant_info
    if cell.shader == "ssao_reflect":
        want = {k: x for k, x in v.defines.items() if k in ("SAMPLES", "NOISE_MODE")}
    else:
        want = {"SAMPLES": v.samples} if v.samples != shaders["ssao_reflect"].variants["default"].samples else {}
        if cell.lut_encoding and lutgen.ENCODINGS[cell.lut_encoding].mirror == "normalized":
            want["NOISE_MODE"] = 1
    for name, o in shaders["ssao_reflect"].variants.items():
        if o.defines == want and not o.fp16emu:
            return name
    return "default"


@functools.cache
def _original(variant: str, target: str, scene: str, w: int, h: int, noise_size: int, root: Path) -> np.ndarray:
    """The original algorithm on the same renderer, over the same noise texture."""
    si = inputs.scene_inputs(scene, w, h, noise_size)
    return render.draw_variant("ssao_reflect", variant, target, inputs.draw_inputs(si), root)


def _provenance(cell: Cell, root: Path) -> dict[str, object]:
    fpath = programs.stage_path(root, cell.shader, cell.variant, cell.target, "frag")
    return {"profile": profiles_for(cell, root), "defines": cell.variant_info.defines, "tool_versions": tools.versions(),
            "shader_file": str(fpath.relative_to(REPO_ROOT)) if fpath.is_relative_to(REPO_ROOT) else str(fpath),
            "shader_sha256": hashlib.sha256(fpath.read_bytes()).hexdigest() if fpath.is_file() else None}


def _lut(cell: Cell, renderer: str) -> tuple[inputs.LutData | None, TextureInput | None]:
    spec = cell.lut
    if spec is None:
        return None, None
    v = cell.variant_info
    lut = inputs.lut_for(spec, v.samples, renderer, cell.runtime, v.noise_size)
    return lut, inputs.upload(lut, spec.format, cell.runtime)


def run_cell(cell: Cell, out: Path, root: Path = REPO_ROOT) -> CellRecord:
    """Everything one cell records. Raises only on harness bugs; GPU failures become statuses.

    `root` holds the generated programs: the repository, or a `lutao build --out` folder."""
    variant = cell.variant_info
    w, h = cell.resolution
    rec = CellRecord.of(cell, Status.PASS, **_provenance(cell, root))
    # 1. inputs
    try:
        rec.renderer = render.renderer(cell.runtime)
    except LutaoError as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    si = inputs.scene_inputs(cell.scene, w, h, variant.noise_size)
    try:
        lut, lut_tex = _lut(cell, rec.renderer)
    except inputs.Unsupported as e:
        return _ended(rec, Status.UNSUPPORTED, str(e))
    draw_in = inputs.draw_inputs(si, lut_tex)
    # 2. render
    try:
        img = render.draw_variant(cell.shader, cell.variant, cell.target, draw_in, root)
    except LutaoError as e:
        return _ended(rec, Status.COMPILE_ERROR, str(e).splitlines()[0][:300], log=str(e))
    # 3. oracle; the original algorithm on the same renderer; ground truth
    ref = oracle.reference(variant, si.reference(), lut.returned if lut else None)
    rec.original_variant = original_for(cell)
    original = _original(rec.original_variant, cell.target, cell.scene, w, h, variant.noise_size, root)
    gt = scenes.ground_truth(si.scene, w, h)
    # 4. compare
    rec.metrics = _metrics(cell, img, ref, original, gt.ao, si, lut, draw_in, root)
    # 5. verdict
    gaps = inputs.quirks_for(rec.renderer, str(cell.lut_format), cell.runtime)
    j = verdict.judge(rec.metrics, img, ref.rule, gaps, cell.lut_filter)
    rec.status, rec.explanation, rec.verdict = Status(j.status), j.explanation, j.verdict
    # 6. artifacts
    rec.images = artifacts.save_cell_images(out, cell.id, img, ref.image, original, gt.ao)
    rec.image_sha256 = artifacts.image_digest(img)
    return rec


def _ended(rec: CellRecord, status: Status, explanation: str, log: str = "") -> CellRecord:
    rec.status, rec.explanation, rec.log = status, explanation, log
    return rec


def _metrics(cell: Cell, img: np.ndarray, ref: oracle.Reference, original: np.ndarray, gt: np.ndarray,
             si: inputs.SceneInputs, lut: inputs.LutData | None, draw_in: DrawInputs, root: Path,
             ) -> dict[str, object]:
    th = verdict.thresholds()
    t, to, tg = th["vs_reference"][ref.rule] | {"warn": th["vs_reference"]["warn"]}, th["vs_original"], \
        th["vs_ground_truth"]
    geo = si.gbuffer.mask
    metrics: dict[str, object] = {
        "vs_reference": compare.vs_reference(img, ref.lo, ref.hi, ref.ambiguous, t, ref.gap_mean) | {"rule": ref.rule},
        "vs_original": compare.compare(img, original, to["fail"], to["fail"] / 2, geo),
        "vs_ground_truth": compare.compare(img, gt.astype(np.float32), tg["fail"], tg["warn"], geo)}
    twin = targets.get(cell.target).compare_with
    if twin is not None:
        # A second translator against the first, on the same renderer and inputs.
        other = render.draw_variant(cell.shader, cell.variant, twin, draw_in, root)
        metrics[f"vs_{targets.get(twin).translator.replace('-', '_')}"] = compare.compare(img, other, t["fail"],
                                                                                         t["warn"])
    if oracle.needs_mediump_models(cell.variant_info):
        mm = oracle.mediump_models(cell.variant_info, si.reference(), lut.returned if lut else None, ref)
        metrics |= compare.mediump_metrics(mm.binary16, mm.float32, mm.by_stage, geo)
    return metrics
