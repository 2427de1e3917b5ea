"""ssao_reflect (paper figure 2) and ssao_lut (figure 6) in NumPy, op by op as the shaders compute.

Every arithmetic result goes through P.q, so at binary16 each intermediate is rounded to half as a
mediump GPU (or the fp16-emulating build) rounds it; at float32/float64 q is a cast.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from lutgen import CODE_SCALE, code_signs
from lutgen.kernels import shader_kernel

from ..toolchain.variants import resolve
from .common import decode_depth, decode_normal, dot, gbuf, screen_uv
from .precision import PRECISIONS, Precision
from .textures import Sampler, quad_lod, sample

# Where mediump can act, for attributing its effect: the depth/normal decode (and depth
# differences), 1/depth in the sample radius, the /2048 thresholds and constants, the LUT's alpha
# code, and everything else (rays, offsets, smoothstep, the sum).
STAGES = ("decode", "radius", "constants", "alpha", "rest")


@dataclass(frozen=True)
class Stages:
    decode: Precision
    radius: Precision
    constants: Precision
    alpha: Precision
    rest: Precision


def stages(precision: str | dict[str, str]) -> Stages:
    """One precision for every stage, or {stage: precision} with float32 for the stages not named."""
    if isinstance(precision, str):
        return Stages(*(PRECISIONS[precision],) * len(STAGES))
    unknown = set(precision) - set(STAGES)
    if unknown:
        raise ValueError(f"unknown precision stages {sorted(unknown)}; stages: {', '.join(STAGES)}")
    return Stages(*(PRECISIONS[precision.get(k, "float32")] for k in STAGES))
NOISE = Sampler("nearest", "repeat", False)


@dataclass
class LutInput:
    values: np.ndarray                    # (H, W*n, 4): what a NEAREST fetch of each texel returns
    sampler: Sampler = field(default_factory=lambda: Sampler("nearest", "repeat", False))
    levels: list[np.ndarray] | None = None   # mip chain of returned values, when sampler.mips


@dataclass
class ReferenceInputs:
    gbuffer: np.ndarray                   # (H, W, 4) uint8, _CameraDepthNormalsTexture
    noise: np.ndarray                     # (h, w, 3) uint8, _NoiseTex
    params: dict[str, float | tuple[float, ...]]
    width: int
    height: int
    # The G-buffer's sampler state: the shaders declare NEAREST + clamp (variants.toml).
    gbuffer_sampler: Sampler = field(default_factory=lambda: Sampler("nearest", "clamp", False))


def _smoothstep(P: Precision, e0, e1, x):
    t = P.q(np.clip(P.q(P.q(x - e0) / P.q(e1 - e0)), 0.0, 1.0))
    return P.q(P.q(t * t) * P.q(P.c(3.0) - P.q(P.c(2.0) * t)))


def decode_depth_bytes(gbuffer: np.ndarray) -> np.ndarray:
    """The linear 0..1 depth of an RGBA8 DepthNormals texture, as DecodeFloatRG reads it, float32 (H, W)."""
    return decode_depth(PRECISIONS["float32"], gbuffer.astype(np.float64) / 255.0)


def _common(inp: ReferenceInputs, S: Stages, jitter: tuple[float, ...]):
    uv = screen_uv(inp.width, inp.height, S.rest, (jitter[0], jitter[1]))
    enc = gbuf(S.decode, inp, uv)
    depth = decode_depth(S.decode, enc)
    normal = decode_normal(S.decode, enc)
    pr = inp.params
    R, C = S.radius, S.constants
    with np.errstate(divide="ignore", invalid="ignore"):
        radius_depth = R.q(R.q(R.c(float(pr["_SampleRange"])) * R.c(1.0 / 2048.0)) / depth)
    if len(jitter) > 2:
        # A relative change of the sample offsets: where the GPU's arithmetic (contracted, reordered)
        # differs from the model's in the last bits, a lookup near a texel edge may land either side.
        radius_depth = (radius_depth * (1.0 + jitter[2])).astype(radius_depth.dtype)
    falloff = C.q(C.c(float(pr["_Falloff"])) * C.c(1.0 / 2048.0))
    area = C.q(C.c(float(pr["_Area"])) * C.c(1.0 / 2048.0))
    return uv, depth, normal, radius_depth, falloff, area


def _edge_margin(uv: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Distance, in texels, from a NEAREST lookup coordinate to the closest texel edge."""
    t = uv * np.array([size[1], size[0]], dtype=np.float64)
    return np.min(np.abs(t - np.round(t)), axis=-1)


def _track(trace: dict[str, np.ndarray] | None, key: str, margin: Callable[[], np.ndarray]) -> None:
    # The margin is computed only when traced: it is a third of an untraced render's time.
    if trace is not None:
        m = margin()
        trace[key] = np.minimum(trace[key], m) if key in trace else m


def _dot_bias(jitter: tuple[float, ...]) -> float:
    return jitter[3] if len(jitter) > 3 else 0.0


def _score(S: Stages, inp: ReferenceInputs, uv, depth, ray, normal, radius_depth, falloff, area,
           trace: dict[str, np.ndarray] | None = None, dot_bias: float = 0.0):
    P = S.rest
    s = np.sign(dot(P, ray, normal) + dot_bias)
    with np.errstate(invalid="ignore"):
        off = P.q(P.q(s[..., None] * ray[..., :2]) * radius_depth[..., None])
    hemi = P.q(uv + off)
    # A NaN coordinate (a black noise texel normalized) reads texel 0, as llvmpipe does.
    hemi = np.nan_to_num(hemi, nan=0.0, posinf=1e9, neginf=-1e9)
    near = decode_depth(S.decode, gbuf(S.decode, inp, hemi))
    diff = S.decode.q(depth - near)
    _track(trace, "texel", lambda: _edge_margin(hemi, inp.gbuffer.shape[:2]))
    _track(trace, "step", lambda: np.abs(diff - falloff))
    _track(trace, "sign", lambda: np.abs(dot(P, ray, normal)))
    step = (diff >= falloff + dot_bias).astype(uv.dtype)     # the same last-bit doubt at the step threshold
    return P.q(step * P.q(P.c(1.0) - _smoothstep(P, falloff, area, diff)))


def render_reflect(inp: ReferenceInputs, defines: dict[str, int], precision: str | dict[str, str] = "float32",
                   jitter: tuple[float, ...] = (0.0, 0.0), trace: dict[str, np.ndarray] | None = None,
                   ) -> np.ndarray:
    """The original algorithm: AO (H, W) as the shader writes it to every channel.

    `trace`, when given, receives per-pixel minimum margins to every discontinuity the shader has
    (a texel edge of a NEAREST fetch, the step threshold, the sign flip)."""
    S = stages(precision)
    P = S.rest
    d = resolve(defines)
    n = d["SAMPLES"]
    kernel = P.q(shader_kernel(n).astype(np.float64))
    uv, depth, normal, radius_depth, falloff, area = _common(inp, S, jitter)
    nuv = P.q(uv * P.c(float(inp.params["_NoiseFactor"])))
    noise = P.q(sample(inp.noise.astype(np.float64) / 255.0, nuv, NOISE))
    _track(trace, "texel", lambda: _edge_margin(nuv, inp.noise.shape[:2]))
    if d["NOISE_MODE"] == 1:
        noise = P.q(P.q(noise * P.c(2.0)) - P.c(1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        rv = P.q(noise / P.q(np.sqrt(dot(P, noise, noise)))[..., None])
    occ = np.zeros(depth.shape, dtype=uv.dtype)
    for i in range(n):
        k = np.broadcast_to(kernel[i], rv.shape)
        ray = P.q(k - P.q(P.q(P.c(2.0) * dot(P, rv, k))[..., None] * rv))
        occ = P.q(occ + _score(S, inp, uv, depth, ray, normal, radius_depth, falloff, area, trace,
                               _dot_bias(jitter)))
    return P.q(P.c(1.0) - P.q(occ / P.c(float(n))))


def lut_coords(uv: np.ndarray, i: int, n: int, addressing: int, noise_factor: float, P: Precision,
               tile_size: int = 16) -> np.ndarray:
    t = float(tile_size)
    lw = t * n
    if addressing == 0:
        u = P.q(P.c(i * t / lw) + P.q(uv[..., 0] * P.c(t / lw)))
        return np.stack([u, uv[..., 1]], axis=-1)
    tile = P.q(uv * P.c(noise_factor))
    fr = P.q(tile[..., 0] - np.floor(tile[..., 0]))
    u = P.q(P.c(i * t / lw) + P.q(fr * P.c(t / lw)))
    return np.stack([u, tile[..., 1]], axis=-1)


def decode_texray(P: Precision, tex: np.ndarray, sign_decode: int) -> np.ndarray:
    rgb = tex[..., :3]
    if sign_decode == 0:
        code = np.trunc(P.q(tex[..., 3] * P.c(CODE_SCALE)))   # int iRayAlpha = a * 256
        return P.q(rgb * code_signs(code))
    if sign_decode == 1:
        return P.q(P.q(rgb * P.c(2.0)) - P.c(1.0))
    return rgb


def render_lut(inp: ReferenceInputs, lut: LutInput, defines: dict[str, int], precision: str | dict[str, str] = "float32",
               jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    """The paper's LUT variant: AO (H, W)."""
    S = stages(precision)
    P = S.rest
    d = resolve(defines)
    n, ts = d["SAMPLES"], d["NOISE_SIZE"]
    if lut.values.shape[1] != ts * n or lut.values.shape[0] != ts:
        raise ValueError(f"a {n}-sample LUT over {ts}x{ts} noise is {ts * n}x{ts} texels, "
                         f"got {lut.values.shape[1]}x{lut.values.shape[0]}")
    addressing, sign_decode = d["LUT_ADDRESSING"], d["SIGN_DECODE"]
    uv, depth, normal, radius_depth, falloff, area = _common(inp, S, jitter)
    occ = np.zeros(depth.shape, dtype=uv.dtype)
    levels = lut.levels if lut.sampler.mips else None
    nf = float(inp.params["_NoiseFactor"])
    for i in range(n):
        luv = lut_coords(uv, i, n, addressing, nf, P, ts)
        if levels is not None:
            lod = quad_lod(luv, lut.values.shape[:2])
            tex = sample(levels, luv, lut.sampler, lod)
        else:
            tex = sample(lut.values, luv, lut.sampler)
        ray = decode_texray(S.alpha, P.q(tex), sign_decode)
        occ = P.q(occ + _score(S, inp, uv, depth, ray, normal, radius_depth, falloff, area,
                               dot_bias=_dot_bias(jitter)))
    return P.q(P.c(1.0) - P.q(occ / P.c(float(n))))


# A GPU interpolates scrPos with its own rounding; where a pixel's result changes under a shift of a
# thousandth of a pixel, either answer is correct (the interval idea of dEQP's precision tests). The
# last two stand for the GPU's own arithmetic rounding (a contracted decode or reflect, say): the
# sample offsets scaled by 1 -+ 1e-5 (a lookup at a texel edge), and 1e-6 added to the dot product
# whose sign flips a sample into the normal's hemisphere and to the depth difference at the step
# threshold (a flat floor's quantised depths land exactly on `falloff`).
JITTERS = ((1e-3, 1e-3), (-1e-3, -1e-3), (1e-3, -1e-3), (-1e-3, 1e-3), (0.0, 0.0, 1e-5, 1e-6),
           (0.0, 0.0, -1e-5, -1e-6))


def render_interval(shader: str, inp: ReferenceInputs, defines: dict[str, int], precision: str | dict[str, str],
                    lut: LutInput | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference image and, per pixel, the lowest and highest answer over the JITTERS: the set
    of values a GPU that interpolates scrPos a thousandth of a pixel differently may give."""
    from .models import render_variant
    ao = render_variant(shader, inp, defines, precision, lut)
    lo, hi = ao.copy(), ao.copy()
    for j in JITTERS:
        other = render_variant(shader, inp, defines, precision, lut, j)
        lo, hi = np.fmin(lo, other), np.fmax(hi, other)
    return ao, lo, hi


def render_with_tolerance(shader: str, inp: ReferenceInputs, defines: dict[str, int], precision: str | dict[str, str],
                          lut: LutInput | None = None, tol: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """The reference image and the mask of pixels whose value is not determined to within tol."""
    ao, lo, hi = render_interval(shader, inp, defines, precision, lut)
    return ao, (hi - lo) > tol
