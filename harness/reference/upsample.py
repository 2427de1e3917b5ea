"""Reference model of ao_upsample.hlsl: half-resolution (AO, depth) back to the frame.

Where the bilinearly filtered depth agrees with the pixel's own (G-buffer) depth to UPSAMPLE_TOLERANCE
of it, the filtered AO; elsewhere the four texels around the pixel, each weighted by 1 / (1 + rel^2)
where rel is its depth difference in units of the tolerance. EDGE_AWARE 0: the filtered AO everywhere.
"""

from __future__ import annotations

import numpy as np

from .common import screen_uv
from .precision import PRECISIONS
from .ssao import decode_depth_bytes
from .textures import Sampler, sample

UPSAMPLE_TOLERANCE = 0.02      # the shader's #define
LINEAR = Sampler("linear", "clamp", False)


def pixel_centres(width: int, height: int) -> np.ndarray:
    """(H, W, 2) screen UV of each pixel's centre, as the full-screen pass interpolates scrPos."""
    return screen_uv(width, height, PRECISIONS["float32"]).astype(np.float64)


def render_upsample(ao_depth: np.ndarray, gbuffer: np.ndarray, edge_aware: bool = True,
                    tolerance: float = UPSAMPLE_TOLERANCE) -> np.ndarray:
    """(H, W) AO at the G-buffer's resolution from (h, w, >=2) (AO, depth) texels (row 0 = bottom)."""
    hh, ww = gbuffer.shape[:2]
    h, w = ao_depth.shape[:2]
    tex = ao_depth.astype(np.float64)
    uv = pixel_centres(ww, hh)
    c = sample(tex, uv, LINEAR)
    ao = c[..., 0]
    if not edge_aware:
        return ao
    depth = decode_depth_bytes(gbuffer).astype(np.float64)
    edge = np.abs(c[..., 1] - depth) > tolerance * depth
    size = np.array([w, h], np.float64)
    base = (np.floor(uv * size - 0.5) + 0.5) / size
    num = np.zeros_like(ao)
    den = np.zeros_like(ao)
    for j in range(2):
        for i in range(2):
            t = sample(tex, base + np.array([i, j]) / size, LINEAR)
            rel = (t[..., 1] - depth) / (tolerance * depth)
            wgt = 1.0 / (1.0 + rel * rel)
            num += t[..., 0] * wgt
            den += wgt
    return np.where(edge, num / den, ao)
