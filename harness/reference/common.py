"""What every reference model reads the same way, written once: the screen's uv at pixel centres,
the DepthNormals G-buffer's sample and decode (DecodeFloatRG, the stereographic normal), the dot
product at a stage's precision, and a view-space position from uv and depth."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .precision import Precision
from .textures import sample

if TYPE_CHECKING:
    from .ssao import ReferenceInputs


def screen_uv(w: int, h: int, P: Precision, jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    x = (np.arange(w) + 0.5 + jitter[0]) / w
    y = (np.arange(h) + 0.5 + jitter[1]) / h
    xx, yy = np.meshgrid(x, y)
    return P.q(np.stack([xx, yy], axis=-1))


def decode_depth(P: Precision, enc):
    return P.q(P.q(enc[..., 2]) + P.q(enc[..., 3] * P.c(1.0 / 255.0)))


def decode_normal(P: Precision, enc):
    k = P.c(1.7777)
    nx = P.q(P.q(enc[..., 0] * P.c(2.0 * 1.7777)) - k)
    ny = P.q(P.q(enc[..., 1] * P.c(2.0 * 1.7777)) - k)
    nz = np.ones_like(nx)
    g = P.q(P.c(2.0) / P.q(P.q(nx * nx) + P.q(ny * ny) + nz))
    return np.stack([P.q(g * nx), P.q(g * ny), P.q(g - 1.0)], axis=-1)


def gbuf(P: Precision, inp: ReferenceInputs, uv: np.ndarray) -> np.ndarray:
    # RGBA8 bytes, or the values of a float G-buffer (an engine's full-precision path) as they are.
    g = inp.gbuffer.astype(np.float64)
    return P.q(sample(g / 255.0 if inp.gbuffer.dtype == np.uint8 else g, uv, inp.gbuffer_sampler))


def dot(P: Precision, a, b):
    return P.q(P.q(P.q(a[..., 0] * b[..., 0]) + P.q(a[..., 1] * b[..., 1])) + P.q(a[..., 2] * b[..., 2]))


def view_scale(P, depth, ortho: float = 0.0):
    """ViewScale (horizon.hlsli): lerp(depth, 1, _Orthographic) -- the depth itself through a
    perspective, 1 through an orthographic projection (GLSL's mix is exact at 0 and 1)."""
    depth = np.asarray(depth)
    return np.full_like(depth, P.c(1.0)) if ortho >= 0.5 else depth


def view_position(P, uv: np.ndarray, depth: np.ndarray, cam: np.ndarray, ortho: float = 0.0) -> np.ndarray:
    xy = P.q(P.q(P.q(uv * P.c(2.0)) - P.c(1.0)) * cam[:2])
    xy = P.q(xy * view_scale(P, depth, ortho)[..., None])
    return np.concatenate([xy, P.q(-depth)[..., None]], axis=-1)


def view_vector(P, p: np.ndarray, ortho: float = 0.0) -> np.ndarray:
    """ViewVector (horizon.hlsli): the unit vector towards the camera, -p / |p| or +z (orthographic)."""
    if ortho >= 0.5:
        return np.broadcast_to(np.array([0.0, 0.0, 1.0], dtype=p.dtype), p.shape).copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        return P.q(-p * P.q(P.c(1.0) / P.q(np.sqrt(dot(P, p, p))))[..., None])
