"""hbao (hlsl_src/hbao.hlsl) in NumPy, op by op as the shader computes, with the same GPU texture
semantics and the same jitters as the SSAO models (ssao.render_interval)."""

from __future__ import annotations

import numpy as np

from ..toolchain.variants import resolve
from .common import decode_depth, decode_normal, dot, gbuf, screen_uv, view_position
from .precision import PRECISIONS
from .ssao import NOISE, ReferenceInputs
from .textures import sample

HORIZON_BIAS = 0.1
TWO_PI = 6.28318530718


def noise_direction(P, inp: ReferenceInputs, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """NoiseDirection (horizon.hlsli): the noise texel, and its RG as a unit vector."""
    nuv = P.q(uv * P.c(float(inp.params["_NoiseFactor"])))
    noise = P.q(sample(inp.noise.astype(np.float64) / 255.0, nuv, NOISE))
    rg = P.q(P.q(noise[..., :2] * P.c(2.0)) - P.c(1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = P.q(rg / P.q(np.sqrt(P.q(P.q(rg[..., 0] * rg[..., 0]) + P.q(rg[..., 1] * rg[..., 1]))))[..., None])
    return noise, unit


def render_hbao(inp: ReferenceInputs, defines: dict[str, int], precision: str = "float32",
                jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    """AO (H, W) as hbao.hlsl writes it to every channel."""
    P = PRECISIONS[precision if isinstance(precision, str) else "float32"]
    d = resolve(defines)
    dirs, steps = d["DIRECTIONS"], d["STEPS"]
    pr = inp.params
    cam = P.q(np.asarray(pr["_CameraParams"], dtype=np.float64))
    uv = screen_uv(inp.width, inp.height, P, (jitter[0], jitter[1]))
    enc = gbuf(P, inp, uv)
    depth = decode_depth(P, enc)
    normal = decode_normal(P, enc)
    p = view_position(P, uv, depth, cam)
    noise, unit = noise_direction(P, inp, uv)
    from_noise = d["DIRECTION_FROM_NOISE"] == 1
    if from_noise:
        tc, ts = P.c(np.cos(TWO_PI / dirs)), P.c(np.sin(TWO_PI / dirs))
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = P.q(P.q(P.c(float(pr["_SampleRange"])) * P.c(1.0 / 2048.0)) / depth)
    if len(jitter) > 2:
        # As in the SSAO models: a last-bit difference in the offsets moves a lookup across a texel edge.
        radius = (radius * (1.0 + jitter[2])).astype(radius.dtype)
    reach = P.q(P.c(float(pr["_Area"])) * P.c(1.0 / 2048.0))
    inv_reach2 = P.q(P.c(1.0) / P.q(reach * reach))
    bias = HORIZON_BIAS + (jitter[3] if len(jitter) > 3 else 0.0)
    occlusion = np.zeros(depth.shape, dtype=uv.dtype)
    for k in range(dirs):
        if from_noise:
            direction = P.q(unit * radius[..., None])
            unit = np.stack([P.q(P.q(tc * unit[..., 0]) - P.q(ts * unit[..., 1])),
                             P.q(P.q(ts * unit[..., 0]) + P.q(tc * unit[..., 1]))], axis=-1)
        else:
            a = P.q(P.q(noise[..., 0] * P.c(TWO_PI)) + P.c(float(k) * (TWO_PI / dirs)))
            direction = P.q(np.stack([P.q(np.cos(a)), P.q(np.sin(a))], axis=-1) * radius[..., None])
        horizon = np.zeros(depth.shape, dtype=uv.dtype)
        for s in range(1, steps + 1):
            suv = P.q(uv + P.q(direction * P.c(float(s) / steps)))
            suv = np.nan_to_num(suv, nan=0.0, posinf=1e9, neginf=-1e9)
            sd = decode_depth(P, gbuf(P, inp, suv))
            v = P.q(view_position(P, suv, sd, cam) - p)
            len2 = dot(P, v, v)
            falloff = P.q(np.clip(P.q(P.c(1.0) - P.q(len2 * inv_reach2)), 0.0, 1.0))
            cosine = P.q(dot(P, normal, v) * P.q(P.c(1.0) / P.q(np.sqrt(P.q(len2 + P.c(1e-12))))))
            h = P.q(P.q(cosine - P.c(bias)) * falloff)
            horizon = np.fmax(horizon, h)
        occlusion = P.q(occlusion + horizon)
    return P.q(P.c(1.0) - P.q(occlusion / P.c(float(dirs))))
