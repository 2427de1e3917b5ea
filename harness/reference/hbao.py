"""hbao (hlsl_src/hbao.hlsl) in NumPy, op by op as the shader computes, with the same GPU texture
semantics and the same jitters as the SSAO models (ssao.render_interval)."""

from __future__ import annotations

import numpy as np

from ..toolchain.variants import resolve
from .common import decode_depth, decode_normal, dot, gbuf, screen_uv, view_position, view_scale, view_vector
from .precision import PRECISIONS
from .ssao import NOISE, ReferenceInputs
from .textures import sample

TWO_PI = 6.28318530718


def noise_direction(P, inp: ReferenceInputs, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """NoiseDirection (horizon.hlsli): the noise texel, and its RG as a unit vector."""
    nuv = P.q(uv * P.c(float(inp.params["_NoiseFactor"])))
    noise = P.q(sample(inp.noise.astype(np.float64) / 255.0, nuv, NOISE))
    rg = P.q(P.q(noise[..., :2] * P.c(2.0)) - P.c(1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = P.q(rg / P.q(np.sqrt(P.q(P.q(rg[..., 0] * rg[..., 0]) + P.q(rg[..., 1] * rg[..., 1]))))[..., None])
    return noise, unit


def edge_texel(P, cuv: np.ndarray, texel: np.ndarray) -> np.ndarray:
    """A sample's texel centre, clamped to the screen (hbao.hlsl): past the edge the sampler returns
    the edge texel, whose plane is taken where that texel is -- the surface continued."""
    return np.clip(cuv, P.q(P.c(0.5) * texel), P.q(P.c(1.0) - P.q(P.c(0.5) * texel)))


def _march(P, inp: ReferenceInputs, uv: np.ndarray, p: np.ndarray, view: np.ndarray, tangent: np.ndarray,
           direction: np.ndarray, steps: int, cam: np.ndarray, fade, wobble, ortho: float = 0.0) -> np.ndarray:
    """One direction's horizon cosine: each step's sample on its texel's plane, weighted by the
    distance limit (hbao.hlsl's inner loop). The view ray through a sample is origin + ray * t:
    from the eye (origin 0) through a perspective, from the image plane along -z (orthographic)."""
    texel = cam[2:4]
    texels = P.q(P.c(1.0) / texel)
    horizon = tangent.copy()
    for s in range(1, steps + 1):
        suv = P.q(uv + P.q(direction * P.c(float(s) / steps)))
        suv = np.nan_to_num(suv, nan=0.0, posinf=1e9, neginf=-1e9)
        cuv = P.q(P.q(np.floor(P.q(suv * texels)) + P.c(0.5)) * texel)
        cuv = edge_texel(P, cuv, texel)
        senc = gbuf(P, inp, cuv)
        sdepth = decode_depth(P, senc)
        # The normal up to scale (hbao.hlsl): (2 st, 1 - st.st), st the stereographic coordinates.
        st = P.q(P.q(senc[..., :2] * P.c(2.0 * 1.7777)) - P.c(1.7777))
        stst = P.q(P.q(st[..., 0] * st[..., 0]) + P.q(st[..., 1] * st[..., 1]))
        snormal = np.concatenate([P.q(P.c(2.0) * st), P.q(P.c(1.0) - stst)[..., None]], axis=-1)
        centre = view_position(P, cuv, sdepth, cam, ortho)
        origin = view_position(P, suv, np.zeros_like(sdepth), cam, ortho)
        ray = P.q(view_position(P, suv, np.ones_like(sdepth), cam, ortho) - origin)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = P.q(dot(P, P.q(centre - origin), snormal) / dot(P, ray, snormal))
        t = np.clip(np.nan_to_num(t, nan=0.0), P.q(P.c(0.5) * sdepth), P.q(P.c(2.0) * sdepth))
        v = P.q(P.q(origin + P.q(ray * t[..., None])) - p)
        len2 = dot(P, v, v)
        inv = P.q(P.c(1.0) / P.q(np.sqrt(P.q(len2 + P.c(1e-12)))))
        weight = P.q(np.clip(P.q(P.c(steps + 1.0) - P.q(P.q(len2 * inv) * fade)), 0.0, 1.0))
        weight = np.where(sdepth <= 1.0, weight, P.c(0.0))
        cosine = P.q(P.q(dot(P, view, v) * inv) + wobble)
        horizon = np.fmax(horizon, P.q(tangent + P.q(weight * P.q(cosine - tangent))))
    return horizon


def render_hbao(inp: ReferenceInputs, defines: dict[str, int], precision: str = "float32",
                jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    """AO (H, W) as hbao.hlsl writes it to every channel (its header derives the estimator)."""
    P = PRECISIONS[precision if isinstance(precision, str) else "float32"]
    d = resolve(defines)
    dirs, steps = d["DIRECTIONS"], d["STEPS"]
    pr = inp.params
    cam = P.q(np.asarray(pr["_CameraParams"], dtype=np.float64))
    ortho = float(pr.get("_Orthographic", 0.0))
    texel = cam[2:4]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = P.q(P.q(np.floor(P.q(screen_uv(inp.width, inp.height, P, (jitter[0], jitter[1])) / texel))
                     + P.c(0.5)) * texel)
    enc = gbuf(P, inp, uv)
    depth = decode_depth(P, enc)
    normal = decode_normal(P, enc)
    p = view_position(P, uv, depth, cam, ortho)
    view = view_vector(P, p, ortho)
    nv = dot(P, normal, view)
    noise, unit = noise_direction(P, inp, uv)
    from_noise = d["DIRECTION_FROM_NOISE"] == 1
    if from_noise:
        tc, ts = P.c(np.cos(TWO_PI / dirs)), P.c(np.sin(TWO_PI / dirs))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = P.q(P.q(P.c(float(pr["_SampleRange"])) * P.c(1.0 / 2048.0)) / view_scale(P, depth, ortho))
    radius = P.q(scale[..., None] * np.stack([P.q(cam[1] / cam[0]), P.c(1.0)]))
    if len(jitter) > 2:
        # As in the SSAO models: a last-bit difference in the offsets moves a lookup across a texel edge.
        radius = (radius * (1.0 + jitter[2])).astype(radius.dtype)
    reach = P.q(P.c(float(pr["_Area"])) * P.c(1.0 / 2048.0))
    fade = P.q(P.c(float(steps)) / reach)
    # A last-bit difference in a horizon's cosine (the GPU's own rounding of the dot products).
    wobble = P.c(jitter[3] if len(jitter) > 3 else 0.0)
    occlusion = np.zeros(depth.shape, dtype=uv.dtype)
    for k in range(dirs):
        if from_noise:
            screen = unit
            unit = np.stack([P.q(P.q(tc * unit[..., 0]) - P.q(ts * unit[..., 1])),
                             P.q(P.q(ts * unit[..., 0]) + P.q(tc * unit[..., 1]))], axis=-1)
        else:
            a = P.q(P.q(noise[..., 0] * P.c(TWO_PI)) + P.c(float(k) * (TWO_PI / dirs)))
            screen = np.stack([P.q(np.cos(a)), P.q(np.sin(a))], axis=-1)
        direction = P.q(screen * radius)
        vs = P.q(P.q(view[..., 0] * screen[..., 0]) + P.q(view[..., 1] * screen[..., 1]))
        w = np.concatenate([screen, np.zeros((*depth.shape, 1), dtype=uv.dtype)], axis=-1)
        side = P.q(w - P.q(view * vs[..., None]))
        with np.errstate(divide="ignore", invalid="ignore"):
            nd = P.q(dot(P, normal, side) * P.q(P.c(1.0) / P.q(np.sqrt(dot(P, side, side)))))
            tangent = P.q(-nd * P.q(P.c(1.0) / P.q(np.sqrt(P.q(P.q(P.q(nv * nv) + P.q(nd * nd)) + P.c(1e-12))))))
        horizon = _march(P, inp, uv, p, view, tangent, direction, steps, cam, fade, wobble, ortho)
        occlusion = P.q(occlusion + P.q(horizon - tangent))
    ao = np.clip(P.q(P.c(1.0) - P.q(occlusion / P.c(float(dirs)))), 0.0, 1.0)
    return np.where(depth <= 1.0, ao, P.c(1.0)).astype(ao.dtype)
