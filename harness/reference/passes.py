"""Reference models of the passes an exported bundle runs around its AO pass (harness/export/bundle.py
COMPANIONS): the G-buffer adapter (gbuffer_encode.hlsl, normals given or rebuilt from depth), the
depth-aware blur (ssao_blur.hlsl), the joint bilateral 2x upsample (ssao_upsample.hlsl) and the
composite (ao_composite.hlsl), each with FLIP_Y where the program has it.

Texture semantics are textures.py's (texel centres, NEAREST, clamp; row 0 = bottom). Each model
returns a `PassAnswer`: what the pass's output means (`judged`, from an RGBA image) and, per pixel
and judged channel, the lowest and highest answer the program may give. Where float32 decides which
texel a tap lands on, or which side of a wrap EncodeFloatRG's frac falls, the model computes what
float32 computes (`F32`), with and without a fused multiply-add where the program has a
multiply-add (WGSL writes fma(), GLSL compilers may fuse `a * b + c`), and allows both answers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .common import decode_depth
from .precision import PRECISIONS
from .textures import Sampler, sample

F32 = PRECISIONS["float32"]
NEAREST = Sampler("nearest", "clamp", False)
BLUR_SIGMA = 0.02          # ssao_blur.hlsl's #define
SKY_TEXEL = (0.5, 0.5, 1.0, 1.0)   # gbuffer_encode.hlsl: Unity's clear colour of DepthNormals


@dataclass
class PassAnswer:
    """The model of one draw of a pass: its own answer and the range allowed, (H, W, K) each, in the
    quantities `judged` takes out of an (H, W, 4) RGBA image."""
    image: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    judged: Callable[[np.ndarray], np.ndarray]


def rgba(img: np.ndarray) -> np.ndarray:
    """Every channel as written: the AO passes write (ao, ao, ao, 1), the composite a colour."""
    return np.asarray(img, dtype=np.float64)


def depth_normals(img: np.ndarray) -> np.ndarray:
    """A DepthNormals texel as the AO passes read it: the encoded normal (RG) and the depth
    DecodeFloatRG makes of BA. (BA alone wraps: frac(255 v) jumps from 1 to 0 where 255 v crosses an
    integer, and float32 may land on either side; the depth they decode to does not jump.)"""
    a = np.asarray(img, dtype=np.float64)
    return np.stack([a[..., 0], a[..., 1], a[..., 2] + a[..., 3] / 255.0], axis=-1)


def _answer(images: list[np.ndarray], judged: Callable[[np.ndarray], np.ndarray]) -> PassAnswer:
    j = [judged(x) for x in images]
    return PassAnswer(j[0], np.min(j, axis=0), np.max(j, axis=0), judged)


def pixel_uv(width: int, height: int) -> np.ndarray:
    """(H, W, 2) float32 uv of each pixel centre, as the full-screen pass interpolates scrPos."""
    x = (np.arange(width, dtype=np.float64) + 0.5) / width
    y = (np.arange(height, dtype=np.float64) + 0.5) / height
    return F32.q(np.stack(np.meshgrid(x, y), axis=-1))


def _mad(a, b, c, fused: bool):
    """a * b + c in float32, rounded once (fused) or twice."""
    if fused:
        return F32.q(np.asarray(a, np.float64) * np.asarray(b, np.float64) + np.asarray(c, np.float64))
    return F32.q(F32.q(np.asarray(a, np.float32) * np.asarray(b, np.float32)) + np.asarray(c, np.float32))


def _depth_at(gbuffer: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """DecodeFloatRG of the G-buffer's BA at uv (NEAREST, clamped), float32."""
    return decode_depth(F32, sample(gbuffer, uv, NEAREST))


# --- ssao_blur ------------------------------------------------------------------------------------

def render_blur(gbuffer: np.ndarray, ao: np.ndarray, texel_size: tuple[float, ...], size: int = 4) -> PassAnswer:
    """ssao_blur.hlsl (BLUR_SIZE = size): taps at -size/2 .. size - size/2 - 1 times _AOTexelSize.xy
    (`texel_size`) around each pixel, each weighted 1 / (1 + ((depth - d) / (BLUR_SIGMA depth))^2),
    AO from `ao`'s r. `gbuffer` and `ao` are texel values (H, W, 4) as a fetch returns them (an RGBA8
    G-buffer / 255)."""
    h, w = gbuffer.shape[:2]
    uv = pixel_uv(w, h)
    texel = F32.q(np.array(texel_size[:2], np.float64))
    depth = _depth_at(gbuffer, uv).astype(np.float64)
    images = []
    for fused in (False, True):
        s = np.zeros((h, w))
        ws = np.zeros((h, w))
        for j in range(-(size // 2), size - size // 2):
            for i in range(-(size // 2), size - size // 2):
                tuv = _mad(np.array([i, j], np.float32), texel, uv, fused)
                d = _depth_at(gbuffer, tuv).astype(np.float64)
                rel = (depth - d) / (BLUR_SIGMA * depth)
                wt = 1.0 / (1.0 + rel * rel)
                s += sample(ao, tuv, NEAREST)[..., 0] * wt
                ws += wt
        a = s / ws
        images.append(np.stack([a, a, a, np.ones_like(a)], axis=-1))
    return _answer(images, rgba)


# --- ssao_upsample --------------------------------------------------------------------------------

def render_ssao_upsample(gbuffer: np.ndarray, ao_low: np.ndarray, texel_size: tuple[float, ...]) -> PassAnswer:
    """ssao_upsample.hlsl: the four low-resolution texels around each pixel (`ao_low`, (h, w, 4), AO
    in r), each weighted by its bilinear weight / (1000 |depth - d| + 0.001), d the full-resolution
    G-buffer's depth an eighth of a low-resolution texel past the texel's centre (larger u and v).

    At 2x a low-resolution texel centre lies on the edge between two G-buffer texels, so the
    program reads depth a quarter of a G-buffer texel past it: the texel is then decided by the
    position, not by float32's rounding of the tap's uv (fused multiply-add or not, which chose
    between the two before). The tap's uv is still computed both ways, as the program may; both
    give the same image unless a compiler moves a value across a texel edge."""
    hh, ww = gbuffer.shape[:2]
    uv = pixel_uv(ww, hh)
    ts = F32.q(np.array(texel_size, np.float64))      # _AOTexelSize: (1/w, 1/h, w, h) of ao_low
    xy, zw = ts[:2], ts[2:4]
    depth = _depth_at(gbuffer, uv).astype(np.float64)
    images = []
    for fused in (False, True):
        base = F32.q(np.floor(_mad(uv, zw, np.float32(-0.5), fused)) + np.float32(0.5))
        s = np.zeros((hh, ww))
        ws = np.zeros((hh, ww))
        for j in range(2):
            for i in range(2):
                tuv = _mad(base, xy, F32.q(np.array([i, j], np.float32) * xy), fused)
                d = _depth_at(gbuffer, _mad(np.float32(0.125), xy, tuv, fused)).astype(np.float64)
                f = np.abs(uv.astype(np.float64) - tuv) * zw
                wt = (1.0 - f[..., 0]) * (1.0 - f[..., 1]) / (np.abs(depth - d) * 1000.0 + 0.001)
                s += sample(ao_low, tuv, NEAREST)[..., 0] * wt
                ws += wt
        a = s / ws
        images.append(np.stack([a, a, a, np.ones_like(a)], axis=-1))
    return _answer(images, rgba)


# --- ao_composite ---------------------------------------------------------------------------------

def render_composite(ao: np.ndarray, colour: np.ndarray, params: tuple[float, ...], flip_y: bool = False
                     ) -> PassAnswer:
    """ao_composite.hlsl: ao = saturate(AO.r) ^ max(intensity, 0), read mirrored with FLIP_Y; mode
    (params.y) 0 AO only, 1 colour.rgb x ao (alpha kept), 2 left of params.z the colour alone."""
    h, w = colour.shape[:2]
    uv = pixel_uv(w, h)
    ao_uv = np.stack([uv[..., 0], F32.q(1.0 - uv[..., 1])], axis=-1) if flip_y else uv
    a = np.clip(sample(ao, ao_uv, NEAREST)[..., 0], 0.0, 1.0) ** max(params[0], 0.0)
    c = sample(colour, uv, NEAREST).astype(np.float64)
    composited = np.concatenate([c[..., :3] * a[..., None], c[..., 3:4]], axis=-1)
    only = np.stack([a, a, a, np.ones_like(a)], axis=-1)
    split = np.where((uv[..., 0] < params[2])[..., None], c, composited)
    out = only if params[1] < 0.5 else composited if params[1] < 1.5 else split
    return _answer([out], rgba)


# --- gbuffer_encode -------------------------------------------------------------------------------

def _linear_raw(d: np.ndarray, zb: tuple[float, ...], fused: bool) -> np.ndarray:
    """LinearRaw of gbuffer_encode.hlsl in float32: 1 / (x d + y), (exp2(d z) - 1) x (z > 0, a
    logarithmic depth buffer) or x d + y (z < 0, an orthographic projection's linear depth)."""
    x, y, z = (np.float32(v) for v in zb[:3])
    if z > 0:
        return F32.q(F32.q(np.exp2(F32.q(d * z)) - np.float32(1.0)) * x)
    if z < 0:
        return _mad(x, d, y, fused)
    return F32.q(np.float32(1.0) / np.maximum(_mad(x, d, y, fused), np.float32(1e-20)))


def _encode(depth: np.ndarray, n: np.ndarray, fused: bool) -> np.ndarray:
    """EncodeDepthNormal (depthnormals.hlsli) in float32: the stereographic normal, EncodeFloatRG."""
    k = F32.c(1.0 / 1.7777)
    ex = F32.q(F32.q(F32.q(F32.q(n[..., 0] / F32.q(n[..., 2] + 1.0)) * k) * np.float32(0.5)) + np.float32(0.5))
    ey = F32.q(F32.q(F32.q(F32.q(n[..., 1] / F32.q(n[..., 2] + 1.0)) * k) * np.float32(0.5)) + np.float32(0.5))
    a = F32.q(depth)
    b = F32.q(F32.q(depth * np.float32(255.0)))
    fa, fb = F32.q(a - np.floor(a)), F32.q(b - np.floor(b))
    z = _mad(-fb, F32.c(1.0 / 255.0), fa, fused)
    return np.stack([ex, ey, z, fb], axis=-1)


def _normalize(v: np.ndarray) -> np.ndarray:
    v = v.astype(np.float64)
    return F32.q(v / np.sqrt((v * v).sum(axis=-1, keepdims=True)))


def render_gbuffer_encode(depth_tex: np.ndarray, normal_tex: np.ndarray | None, zbuffer: tuple[float, ...],
                          camera: tuple[float, ...], flip_y: bool = False, ortho: float = 0.0) -> PassAnswer:
    """gbuffer_encode.hlsl: window depth (`depth_tex`'s r) to linear depth by _ZBufferParams, the
    normal from `normal_tex` (n * 0.5 + 0.5; n.y negated under FLIP_Y) or, with None
    (NORMALS_FROM_DEPTH), from the neighbours a texel away on the side of the smaller depth step
    (positions scaled by depth, or not with `ortho`: _Orthographic); the cleared depth and depth
    past far encode as SKY_TEXEL. FLIP_Y reads the inputs mirrored."""
    h, w = depth_tex.shape[:2]
    uv = pixel_uv(w, h)

    def engine(u: np.ndarray) -> np.ndarray:
        return np.stack([u[..., 0], F32.q(1.0 - u[..., 1])], axis=-1) if flip_y else u

    def raw(u: np.ndarray, fused: bool) -> tuple[np.ndarray, np.ndarray]:
        d = F32.q(sample(depth_tex, engine(u), NEAREST)[..., 0])
        return d, _linear_raw(d, zbuffer, fused)

    cam = F32.q(np.array(camera, np.float64))
    images = []
    for fused in (False, True):
        d, lr = raw(uv, fused)
        depth = np.minimum(lr, np.float32(1.0))
        sky = ((d <= 0.0) if zbuffer[3] > 0.5 else (d >= 1.0)) | (lr >= 1.0)
        if normal_tex is None:
            def position(u: np.ndarray, fused: bool = fused) -> np.ndarray:
                z = np.minimum(raw(u, fused)[1], np.float32(1.0))
                scale = np.ones_like(z) if ortho >= 0.5 else z
                xy = F32.q(F32.q(F32.q(F32.q(u * np.float32(2.0)) - np.float32(1.0)) * cam[:2]) * scale[..., None])
                return np.concatenate([xy, -z[..., None]], axis=-1)
            p = position(uv)
            tangents = []
            for off in (np.array([cam[2], 0.0], np.float32), np.array([0.0, cam[3]], np.float32)):
                fwd = F32.q(position(F32.q(uv + off)) - p)
                back = F32.q(p - position(F32.q(uv - off)))
                tangents.append(np.where((np.abs(fwd[..., 2]) < np.abs(back[..., 2]))[..., None], fwd, back))
            n = _normalize(F32.q(np.cross(tangents[0].astype(np.float64), tangents[1].astype(np.float64))))
        else:
            n = _normalize(F32.q(F32.q(sample(normal_tex, engine(uv), NEAREST)[..., :3] * np.float32(2.0))
                                 - np.float32(1.0)))
            if flip_y:
                n = n * np.array([1.0, -1.0, 1.0], np.float32)
        enc = _encode(depth, n, fused)
        images.append(np.where(sky[..., None], np.array(SKY_TEXEL, np.float32), enc))
    return _answer(images, depth_normals)
