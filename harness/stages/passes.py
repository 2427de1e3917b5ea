"""Stages 1 and 3 for a cell of a pass an exported bundle runs beside its AO pass (harness/export/
bundle.py COMPANIONS: ssao_blur, ssao_upsample, ao_composite, gbuffer_encode): what each draw of the
pass is given, made from the cell's scene and a seeded random image, and what its NumPy model
(harness/reference/passes.py) allows; then the judged quantities of every draw side by side, as one
image that compare.vs_reference takes.

A pass's inputs are chosen so that a one-line bug shows: AO and colour are seeded noise (every tap,
weight and channel changes the answer), the G-buffer is the scene's (depth edges, sky, slopes), the
G-buffer adapter is drawn under a standard, a reversed and a logarithmic depth buffer, the
composite in each of its three output modes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import scenes
from ..reference.models import PASS_MODELS, render_pass
from ..reference.passes import PassAnswer
from ..runners.common import DrawInputs, TextureInput
from ..toolchain.variants import Variant
from .oracle import AMBIGUOUS

PASSES = tuple(PASS_MODELS)
SEED = 0
# ao_composite: (intensity, output mode, split position, 0) of each draw -- an intensity that is not
# 1, so that the exponent counts, in each mode.
COMPOSITE_PARAMS = ((1.5, 0.0, 0.5, 0.0), (1.5, 1.0, 0.5, 0.0), (1.5, 2.0, 0.5, 0.0))


@dataclass
class PassDraw:
    label: str
    inputs: DrawInputs
    answer: PassAnswer


def is_pass(shader: str) -> bool:
    return shader in PASS_MODELS


def _noise(shape: tuple[int, ...], stream: int) -> np.ndarray:
    return np.random.default_rng([SEED, stream]).random(shape)


def _texel_size(w: int, h: int) -> tuple[float, float, float, float]:
    return (1.0 / w, 1.0 / h, float(w), float(h))


def _draw(v: Variant, label: str, textures: dict[str, TextureInput], uniforms: dict, w: int, h: int) -> PassDraw:
    """One draw: the GPU's inputs, and the model on the same texel values (UNORM bytes / 255)."""
    values = {k: t.data / 255.0 if t.data.dtype == np.uint8 else t.data.astype(np.float64)
              for k, t in textures.items()}
    return PassDraw(label, DrawInputs(w, h, textures, uniforms), render_pass(v.shader, values, uniforms, v.settings))


def _blur(v: Variant, scene: scenes.Scene, gb: scenes.GBuffer, w: int, h: int) -> list[PassDraw]:
    ao = _noise((h, w, 4), 1).astype(np.float32)
    return [_draw(v, "noise AO", {"_CameraDepthNormalsTexture": TextureInput(gb.encoded), "_AOTex": TextureInput(ao)},
                  {"_AOTexelSize": _texel_size(w, h)}, w, h)]


def _upsample(v: Variant, scene: scenes.Scene, gb: scenes.GBuffer, w: int, h: int) -> list[PassDraw]:
    lw, lh = w // 2, h // 2
    ao = _noise((lh, lw, 4), 2).astype(np.float32)
    return [_draw(v, "half-resolution noise AO", {"_CameraDepthNormalsTexture": TextureInput(gb.encoded),
                                                  "_AOTex": TextureInput(ao)}, {"_AOTexelSize": _texel_size(lw, lh)},
                  w, h)]


def _composite(v: Variant, scene: scenes.Scene, gb: scenes.GBuffer, w: int, h: int) -> list[PassDraw]:
    tex = {"_AOTex": TextureInput((_noise((h, w, 4), 3) * 255).astype(np.uint8)),
           "_ColorTex": TextureInput((_noise((h, w, 4), 4) * 255).astype(np.uint8))}
    return [_draw(v, f"mode {int(p[1])}", tex, {"_AOParams": p}, w, h) for p in COMPOSITE_PARAMS]


Convention = tuple[tuple[float, float, float, float], Callable[[np.ndarray], np.ndarray], float]


def depth_conventions(scene: scenes.Scene) -> dict[str, Convention]:
    """_ZBufferParams of three engines' depth buffers, the window depth of a linear 0..1 depth in each,
    and their cleared depth: a standard and a reversed hyperbolic one, and three.js's logarithmic one."""
    r = scene.camera.far / scene.camera.near
    far = scene.camera.far
    return {
        "standard depth": ((1.0 - r, r, 0.0, 0.0), lambda z: (1.0 / z - r) / (1.0 - r), 1.0),
        "reversed depth": ((r - 1.0, 1.0, 0.0, 1.0), lambda z: (1.0 / z - 1.0) / (r - 1.0), 0.0),
        "logarithmic depth": ((1.0 / far, 0.0, float(np.log2(far + 1.0)), 0.0),
                              lambda z: np.log2(z * far + 1.0) / np.log2(far + 1.0), 1.0),
    }


def _encode(v: Variant, scene: scenes.Scene, gb: scenes.GBuffer, w: int, h: int) -> list[PassDraw]:
    """What an engine has: window depth (r32f) and, unless the variant rebuilds them, view-space normals
    * 0.5 + 0.5 (RGBA8), top row first where the variant is FLIP_Y (WebGPU's order)."""
    flip = bool(v.settings.get("FLIP_Y", 0))
    ty = float(np.tan(np.radians(scene.camera.fov_y) / 2))
    cam = (ty * w / h, ty, 1.0 / w, 1.0 / h)
    n = gb.normal_view * np.array([1.0, -1.0, 1.0]) if flip else gb.normal_view
    normals = np.concatenate([np.floor(np.clip(n * 0.5 + 0.5, 0, 1) * 255 + 0.5), np.full((h, w, 1), 255)], -1)
    out = []
    for label, (zb, window, cleared) in depth_conventions(scene).items():
        d = np.where(gb.mask, window(np.maximum(gb.depth, 1e-9)), cleared).astype(np.float32)
        tex = {"_DepthTex": TextureInput(np.repeat(d[..., None], 4, -1))}
        if not v.settings.get("NORMALS_FROM_DEPTH", 0):
            tex["_NormalTex"] = TextureInput(normals.astype(np.uint8))
        if flip:
            tex = {k: TextureInput(np.ascontiguousarray(t.data[::-1])) for k, t in tex.items()}
        out.append(_draw(v, label, tex, {"_ZBufferParams": zb, "_CameraParams": cam}, w, h))
    return out


BUILDERS = {"ssao_blur": _blur, "ssao_upsample": _upsample, "ao_composite": _composite, "gbuffer_encode": _encode}


def draws(v: Variant, scene: str, w: int, h: int) -> list[PassDraw]:
    """Every draw a cell of the pass `v` makes, with its model's answer."""
    s = scenes.load(scene)
    return BUILDERS[v.shader](v, s, scenes.gbuffer(s, w, h), w, h)


@dataclass
class Judged:
    """Every draw's judged quantities side by side, (H, W * K * draws): the GPU's, the model's own
    answer, the range it allows and where that range is wider than AMBIGUOUS."""
    gpu: np.ndarray
    image: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    ambiguous: np.ndarray


def _side_by_side(a: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([x.reshape(x.shape[0], -1) for x in a], axis=1)


def judged(ds: list[PassDraw], images: list[np.ndarray]) -> Judged:
    """The GPU's RGBA images of `ds` against their models, as one image per quantity."""
    lo, hi = _side_by_side([d.answer.lo for d in ds]), _side_by_side([d.answer.hi for d in ds])
    return Judged(_side_by_side([d.answer.judged(img) for d, img in zip(ds, images, strict=True)]),
                  _side_by_side([d.answer.image for d in ds]), lo, hi, (hi - lo) > AMBIGUOUS)


def per_draw(ds: list[PassDraw], images: list[np.ndarray]) -> dict[str, dict[str, float]]:
    """Each draw's mean and largest distance outside the allowed range, by its label."""
    out = {}
    for d, img in zip(ds, images, strict=True):
        j = d.answer.judged(img)
        dist = np.abs(np.nan_to_num(j, nan=np.inf) - np.clip(np.nan_to_num(j, nan=np.inf), d.answer.lo, d.answer.hi))
        out[d.label] = {"mean": float(dist.mean()), "max": float(dist.max())}
    return out


def picture(images: list[np.ndarray]) -> np.ndarray:
    """Judged images (H, W, K) of the draws as one picture: their first three quantities as RGB, the
    draws left to right."""
    return np.concatenate([np.asarray(x)[..., :3] for x in images], axis=1)
