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

import contextlib
import fcntl
import functools
import hashlib
import json
import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import lutgen

from .. import REPO_ROOT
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


def reference(variant: Variant, rinp: ReferenceInputs, lut: LutInput | None) -> Reference:
    rule = RULES[variant.precision]
    prec = precision_of(variant)
    img, lo, hi = render_interval(variant.shader, rinp, variant.defines, prec, lut)
    ref = Reference(img, lo, hi, (hi - lo) > AMBIGUOUS, prec, rule)
    if rule == "highp":
        return ref
    other_prec = "float32" if prec == "binary16" else "binary16"
    if rule == "mediump":
        other, lo2, hi2 = render_interval(variant.shader, rinp, variant.defines, other_prec, lut)
        ref.lo, ref.hi = np.fmin(lo, lo2), np.fmax(hi, hi2)
    else:
        other = render_variant(variant.shader, rinp, variant.defines, other_prec, lut)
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
    by_stage = {s: render_variant(variant.shader, rinp, variant.defines, {s: "binary16"}, lut) for s in stages}
    return MediumpModels(r16, r32, by_stage)


# --- the noise floor --------------------------------------------------------------------------------

FLOOR_CACHE = REPO_ROOT / ".cache" / "noise_floor"


@dataclass
class Floor:
    """The original algorithm under seeds 0..K of the noise texture (reference model), raw and blurred:
    how far the original differs from itself by randomness alone."""
    images: np.ndarray         # (K + 1, H, W) float32; seed 0 is the noise every cell uses
    blurred: np.ndarray        # the same after the pipeline's blur


@functools.cache
def _model_digest() -> str:
    """The reference model's own source: a cached floor is stale once the model changes."""
    h = hashlib.sha256()
    for p in [*sorted((REPO_ROOT / "harness" / "reference").glob("*.py")), Path(__file__).with_name("score.py")]:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def noise_floor(original: Variant, si: SceneInputs, seeds: int, blur_size: int) -> Floor:
    """The original `original` over the scene's inputs with noise seeds 0..seeds, cached on disk."""
    key = hashlib.sha256(json.dumps([si.scene.digest, si.width, si.height, si.noise_size, original.defines, seeds,
                                     blur_size, _model_digest()], sort_keys=True).encode()).hexdigest()[:16]
    path = FLOOR_CACHE / f"{si.scene.name}-{si.width}x{si.height}-{key}.npz"
    if path.is_file():
        return _load_floor(path)
    # Matrix workers that need the same floor take turns: the second waits and loads the first's
    # file instead of computing it again, and the first renders its seeds on every core.
    with _cache_lock(path):
        if path.is_file():
            return _load_floor(path)
        floor = _render_floor(original, si, seeds, blur_size)
        try:
            tmp = path.with_name(path.stem + f".tmp{os.getpid()}.npz")
            np.savez_compressed(tmp, images=floor.images, blurred=floor.blurred)
            tmp.replace(path)
        except OSError:
            pass        # a cache that cannot be written costs time, not results
    return floor


def _load_floor(path: Path) -> Floor:
    z = np.load(path)
    return Floor(z["images"], z["blurred"])


@contextlib.contextmanager
def _cache_lock(path: Path) -> Iterator[None]:
    try:
        FLOOR_CACHE.mkdir(parents=True, exist_ok=True)
        fh = path.with_suffix(".lock").open("a")
    except OSError:
        yield           # no lock where the cache cannot be written: each worker computes its own
        return
    with fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        yield


def _render_floor(original: Variant, si: SceneInputs, seeds: int, blur_size: int) -> Floor:
    g = si.gbuffer.encoded

    def one(k: int) -> np.ndarray:
        return render_reflect(ReferenceInputs(g, lutgen.noise_bytes(si.noise_size, k), dict(si.params), si.width,
                                              si.height), original.defines, "float32")
    # NumPy releases the GIL in the array arithmetic: seeds in threads use the cores an idle worker leaves.
    with ThreadPoolExecutor(max_workers=min(seeds + 1, os.cpu_count() or 1)) as pool:
        images = np.stack(list(pool.map(one, range(seeds + 1)))).astype(np.float32)
    return Floor(images, blur(images, g, blur_size).astype(np.float32))
