"""gtao (hlsl_src/gtao.hlsl) in NumPy, op by op as the shader computes, with the SSAO models' texture
semantics and jitters (ssao.render_interval)."""

from __future__ import annotations

import numpy as np

from ..toolchain.variants import resolve
from .common import decode_depth, decode_normal, dot, gbuf, screen_uv, view_position, view_scale, view_vector
from .hbao import edge_texel, noise_direction
from .precision import PRECISIONS
from .ssao import ReferenceInputs

PI = 3.14159265359
HALF_PI = 1.57079632679


def _normalize(P, v: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return P.q(v / P.q(np.sqrt(dot(P, v, v)))[..., None])


def _cross(P, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([P.q(P.q(a[..., 1] * b[..., 2]) - P.q(a[..., 2] * b[..., 1])),
                     P.q(P.q(a[..., 2] * b[..., 0]) - P.q(a[..., 0] * b[..., 2])),
                     P.q(P.q(a[..., 0] * b[..., 1]) - P.q(a[..., 1] * b[..., 0]))], axis=-1)


def _horizon_cos(P, inp, suv, p, view, low, inv_reach2, cam, orthographic=0.0):
    """HorizonCos (gtao.hlsl): the sample clamped to the edge texels' centres."""
    suv = np.nan_to_num(suv, nan=0.0, posinf=1e9, neginf=-1e9)
    cuv = edge_texel(P, suv, cam[2:4])
    sd = decode_depth(P, gbuf(P, inp, cuv))
    delta = P.q(view_position(P, cuv, sd, cam, orthographic) - p)
    len2 = dot(P, delta, delta)
    shc = P.q(dot(P, delta, view) / P.q(np.sqrt(P.q(len2 + P.c(1e-12)))))
    weight = P.q(np.clip(P.q(P.c(1.0) - P.q(len2 * inv_reach2)), 0.0, 1.0))
    return P.q(low + P.q(weight * P.q(shc - low)))


def render_gtao(inp: ReferenceInputs, defines: dict[str, int], precision: str = "float32",
                jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    """AO (H, W) as gtao.hlsl writes it to every channel."""
    P = PRECISIONS[precision]
    d = resolve(defines)
    slices, steps = d["SLICES"], d["STEPS"]
    pr = inp.params
    cam = P.q(np.asarray(pr["_CameraParams"], dtype=np.float64))
    # _Orthographic (not `ortho`: that is each slice's axis below).
    orthographic = float(pr.get("_Orthographic", 0.0))
    uv = screen_uv(inp.width, inp.height, P, (jitter[0], jitter[1]))
    enc = gbuf(P, inp, uv)
    depth = decode_depth(P, enc)
    normal = decode_normal(P, enc)
    p = view_position(P, uv, depth, cam, orthographic)
    view = view_vector(P, p, orthographic)
    _, unit = noise_direction(P, inp, uv)
    with np.errstate(invalid="ignore", divide="ignore"):
        radius = P.q(P.q(P.c(float(pr["_SampleRange"])) * P.c(1.0 / 2048.0)) / view_scale(P, depth, orthographic))
    if len(jitter) > 2:
        radius = (radius * (1.0 + jitter[2])).astype(radius.dtype)
    reach = P.q(P.c(float(pr["_Area"])) * P.c(1.0 / 2048.0))
    inv_reach2 = P.q(P.c(1.0) / P.q(reach * reach))
    tc, ts = P.c(np.cos(PI / slices)), P.c(np.sin(PI / slices))
    visibility = np.zeros(depth.shape, dtype=uv.dtype)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(slices):
            direction = np.concatenate([unit, np.zeros_like(unit[..., :1])], axis=-1)
            ortho = P.q(direction - P.q(dot(P, direction, view)[..., None] * view))
            axis = _normalize(P, _cross(P, ortho, view))
            projected = P.q(normal - P.q(axis * dot(P, normal, axis)[..., None]))
            projected_len = P.q(np.sqrt(dot(P, projected, projected)))
            sign_n = np.where(dot(P, ortho, projected) >= 0.0, 1.0, -1.0).astype(uv.dtype)
            cos_n = P.q(np.clip(P.q(dot(P, projected, view) / projected_len), 0.0, 1.0))
            n = P.q(sign_n * P.q(np.arccos(cos_n)))
            low0, low1 = P.q(np.cos(P.q(n + P.c(HALF_PI)))), P.q(np.cos(P.q(n - P.c(HALF_PI))))
            hc0, hc1 = low0, low1
            for s in range(1, steps + 1):
                off = P.q(P.q(unit * radius[..., None]) * P.c(float(s) / steps))
                hc0 = np.fmax(hc0, _horizon_cos(P, inp, P.q(uv + off), p, view, low0, inv_reach2, cam, orthographic))
                hc1 = np.fmax(hc1, _horizon_cos(P, inp, P.q(uv - off), p, view, low1, inv_reach2, cam, orthographic))
            h0 = P.q(n + np.clip(P.q(P.q(-np.arccos(np.clip(hc1, -1.0, 1.0))) - n), -HALF_PI, HALF_PI))
            h1 = P.q(n + np.clip(P.q(P.q(np.arccos(np.clip(hc0, -1.0, 1.0))) - n), -HALF_PI, HALF_PI))
            sin_n = P.q(np.sin(n))
            arc0 = P.q(P.q(P.q(cos_n + P.q(P.q(P.c(2.0) * h0) * sin_n)) - P.q(np.cos(P.q(P.q(P.c(2.0) * h0) - n))))
                       * P.c(0.25))
            arc1 = P.q(P.q(P.q(cos_n + P.q(P.q(P.c(2.0) * h1) * sin_n)) - P.q(np.cos(P.q(P.q(P.c(2.0) * h1) - n))))
                       * P.c(0.25))
            visibility = P.q(visibility + P.q(projected_len * P.q(arc0 + arc1)))
            unit = np.stack([P.q(P.q(tc * unit[..., 0]) - P.q(ts * unit[..., 1])),
                             P.q(P.q(ts * unit[..., 0]) + P.q(tc * unit[..., 1]))], axis=-1)
    ao = P.q(np.clip(P.q(visibility / P.c(float(slices))), 0.0, 1.0))
    # The background (depth past far) is open: 1 (gtao.hlsl, as hbao's).
    return np.where(depth <= 1.0, ao, P.c(1.0)).astype(ao.dtype)
