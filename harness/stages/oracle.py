"""Stage 3: what the GPU should have drawn -- the NumPy reference model of the same configuration.

Per pixel the model gives a range of allowed answers, judged by one of three rules (verdict.py):
- highp: the float32 model; where a thousandth of a pixel of interpolation error changes the answer
  (dEQP's interval idea), anything between the jittered answers.
- mediump: a mediump program may be evaluated at any precision from mediump up (GLSL ES 1.00
  4.5.2), and desktop drivers differ in what they lower (llvmpipe lowers part of it): anything
  between the float32 and binary16 models' ranges.
- fp16emu: the binary16-emulating builds compute at binary16 for real, so the binary16 model's
  range, and its distance from the float32 model on the same cell says how close is close.
"""

from __future__ import annotations

import functools
import hashlib
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import lutgen

from .. import cache
from ..reference import LutInput, ReferenceInputs, render_reflect, render_variant
from ..reference.ssao import STAGES, render_interval
from ..toolchain.variants import Variant
from .inputs import SceneInputs
from .score import blur

RULES = {"highp": "highp", "mediump": "mediump", "mediump-fp16emu": "fp16emu"}
AMBIGUOUS = 1e-4       # a pixel whose jittered answers spread wider than this is not determined


@dataclass
class Reference:
    image: np.ndarray          # (H, W) the model's own answer, at `precision`
    lo: np.ndarray             # (H, W) the lowest allowed answer
    hi: np.ndarray             # (H, W) the highest
    ambiguous: np.ndarray      # (H, W) bool: undetermined under sub-pixel jitter
    precision: str             # the precision `image` was computed at
    rule: str                  # highp | mediump | fp16emu: which thresholds judge the cell
    other: np.ndarray | None = None   # the other precision's answer, where the rule needed it
    gap_mean: float | None = None     # mean |binary16 - float32| model answer, where both were made


def precision_of(variant: Variant) -> str:
    return "binary16" if variant.fp16emu else "float32"


def _inputs_key(shader: str, rinp: ReferenceInputs, defines: dict, precision: object, lut: LutInput | None
                ) -> tuple[object, ...]:
    parts: list[object] = [shader, defines, precision, rinp.gbuffer, rinp.noise, rinp.params, rinp.width,
                           rinp.height, rinp.gbuffer_sampler, _model_digest()]
    if lut is not None:
        parts += [lut.values, lut.sampler, *(lut.levels or [])]
    return tuple(parts)


def _interval(shader: str, rinp: ReferenceInputs, defines: dict, precision: str | dict[str, str],
              lut: LutInput | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """render_interval, cached on disk: the model under its jitters is most of a large cell's time,
    and the same answer serves every target and runtime that draws the same configuration."""
    k = cache.key("interval", *_inputs_key(shader, rinp, defines, precision, lut))
    z = cache.arrays("oracle", f"{shader}-{rinp.width}x{rinp.height}-{k}", lambda: dict(zip(
        ("ao", "lo", "hi"), render_interval(shader, rinp, defines, precision, lut), strict=True)))
    return z["ao"], z["lo"], z["hi"]


def _variant(shader: str, rinp: ReferenceInputs, defines: dict, precision: str | dict[str, str],
             lut: LutInput | None) -> np.ndarray:
    """render_variant, cached on disk like _interval."""
    k = cache.key("variant", *_inputs_key(shader, rinp, defines, precision, lut))
    return cache.arrays("oracle", f"{shader}-{rinp.width}x{rinp.height}-{k}", lambda: {
        "ao": render_variant(shader, rinp, defines, precision, lut)})["ao"]


def reference(variant: Variant, rinp: ReferenceInputs, lut: LutInput | None) -> Reference:
    rule = RULES[variant.precision]
    prec = precision_of(variant)
    img, lo, hi = _interval(variant.shader, rinp, variant.defines, prec, lut)
    ref = Reference(img, lo, hi, (hi - lo) > AMBIGUOUS, prec, rule)
    if rule == "highp":
        return ref
    other_prec = "float32" if prec == "binary16" else "binary16"
    if rule == "mediump":
        other, lo2, hi2 = _interval(variant.shader, rinp, variant.defines, other_prec, lut)
        ref.lo, ref.hi = np.fmin(lo, lo2), np.fmax(hi, hi2)
    else:
        other = _variant(variant.shader, rinp, variant.defines, other_prec, lut)
    ref.other = other
    ref.gap_mean = float(np.abs(other - img).mean())
    return ref


@dataclass
class MediumpModels:
    """The binary16 model against the float32 one, and with one shader stage at binary16 at a time."""
    binary16: np.ndarray
    float32: np.ndarray
    by_stage: dict[str, np.ndarray]


def needs_mediump_models(variant: Variant) -> bool:
    return variant.precision != "highp"


def mediump_models(variant: Variant, rinp: ReferenceInputs, lut: LutInput | None, ref: Reference) -> MediumpModels:
    """What mediump would do on a GPU that honours it; both answers are already in `ref`."""
    assert ref.other is not None
    r16, r32 = (ref.image, ref.other) if ref.precision == "binary16" else (ref.other, ref.image)
    # The LUT's alpha code is a stage only where there is a LUT.
    stages = [s for s in STAGES if s != "alpha" or variant.shader == "ssao_lut"]
    by_stage = {s: _variant(variant.shader, rinp, variant.defines, {s: "binary16"}, lut) for s in stages}
    return MediumpModels(r16, r32, by_stage)


# --- the noise floor --------------------------------------------------------------------------------

@dataclass
class Floor:
    """The original algorithm under seeds 0..K of the noise texture (reference model), raw and blurred:
    how far the original differs from itself by randomness alone."""
    images: np.ndarray         # (K + 1, H, W) float32; seed 0 is the noise every cell uses
    blurred: np.ndarray        # the same after the pipeline's blur


@functools.cache
def _model_digest() -> str:
    """The reference model's own source: a cached answer is stale once the model changes."""
    h = hashlib.sha256()
    for p in [*sorted((Path(__file__).parents[1] / "reference").glob("*.py")), Path(__file__).with_name("score.py"),
              Path(__file__)]:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def noise_floor(original: Variant, si: SceneInputs, seeds: int, blur_size: int) -> Floor:
    """The original `original` over the scene's inputs with noise seeds 0..seeds, cached on disk."""
    key = cache.key(si.scene.digest, si.width, si.height, si.noise_size, original.defines, seeds, blur_size,
                    _model_digest())

    def compute() -> dict[str, np.ndarray]:
        f = _render_floor(original, si, seeds, blur_size)
        return {"images": f.images, "blurred": f.blurred}
    z = cache.arrays("noise_floor", f"{si.scene.name}-{si.width}x{si.height}-{key}", compute)
    return Floor(z["images"], z["blurred"])


def _render_floor(original: Variant, si: SceneInputs, seeds: int, blur_size: int) -> Floor:
    g = si.gbuffer.encoded

    def one(k: int) -> np.ndarray:
        return render_reflect(ReferenceInputs(g, lutgen.noise_bytes(si.noise_size, k), dict(si.params), si.width,
                                              si.height), original.defines, "float32")
    # NumPy releases the GIL in the array arithmetic: seeds in threads use the cores an idle worker leaves.
    with ThreadPoolExecutor(max_workers=min(seeds + 1, os.cpu_count() or 1)) as pool:
        images = np.stack(list(pool.map(one, range(seeds + 1)))).astype(np.float32)
    return Floor(images, blur(images, g, blur_size).astype(np.float32))
