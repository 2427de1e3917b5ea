"""GPU texture sampling in NumPy: texel centres, NEAREST/LINEAR, wrap/clamp, mipmaps by quad LOD.

Coordinates follow GL: u = 0 is the left edge of texel 0, row 0 is v = 0 (the bottom).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lutgen.mips import lerp_fixed8


@dataclass(frozen=True)
class Sampler:
    filter: str = "nearest"   # nearest | linear
    wrap: str = "clamp"       # clamp | repeat
    mips: bool = False
    # "float": the spec's filtering of the texel values. "fixed8": 8-bit fixed point as llvmpipe
    # filters UNORM8 texels -- weights rounded to 1/256, each lerp a + ((b - a) w + 128) >> 8.
    arithmetic: str = "float"


def _wrap(i: np.ndarray, n: int, wrap: str) -> np.ndarray:
    return np.mod(i, n) if wrap == "repeat" else np.clip(i, 0, n - 1)


def _fetch(tex: np.ndarray, uv: np.ndarray, s: Sampler) -> np.ndarray:
    h, w = tex.shape[:2]
    u, v = uv[..., 0].astype(np.float64), uv[..., 1].astype(np.float64)
    if s.filter == "nearest":
        x = _wrap(np.floor(u * w).astype(np.int64), w, s.wrap)
        y = _wrap(np.floor(v * h).astype(np.int64), h, s.wrap)
        return tex[y, x]
    x, y = u * w - 0.5, v * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    x0i, y0i = x0.astype(np.int64), y0.astype(np.int64)
    xa, xb = _wrap(x0i, w, s.wrap), _wrap(x0i + 1, w, s.wrap)
    ya, yb = _wrap(y0i, h, s.wrap), _wrap(y0i + 1, h, s.wrap)
    if s.arithmetic == "fixed8":
        wx = np.round((x - x0) * 256.0)[..., None]
        wy = np.round((y - y0) * 256.0)[..., None]
        t = np.round(tex.astype(np.float64) * 255.0)
        return lerp_fixed8(lerp_fixed8(t[ya, xa], t[ya, xb], wx), lerp_fixed8(t[yb, xa], t[yb, xb], wx), wy) / 255.0
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    t = tex.astype(np.float64)
    return ((t[ya, xa] * (1 - fx) + t[ya, xb] * fx) * (1 - fy) + (t[yb, xa] * (1 - fx) + t[yb, xb] * fx) * fy)


def quad_lod(uv: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Level of detail from coarse (per 2x2 quad) screen derivatives, as GPUs compute it.

    uv is the whole frame (H, W, 2), row 0 = bottom; each quad takes ddx from its lower row and ddy
    from its left column; lambda = log2(max(|ddx| , |ddy|) in texels).
    """
    h, w = uv.shape[:2]
    th, tw = size
    he, we = h - h % 2, w - w % 2
    q = uv[:he, :we].astype(np.float64)
    ddx = q[0::2, 1::2] - q[0::2, 0::2]
    ddy = q[1::2, 0::2] - q[0::2, 0::2]
    scale = np.array([tw, th], dtype=np.float64)
    rho = np.maximum(np.linalg.norm(ddx * scale, axis=-1), np.linalg.norm(ddy * scale, axis=-1))
    with np.errstate(divide="ignore"):
        lod = np.log2(rho)
    full = np.repeat(np.repeat(lod, 2, axis=0), 2, axis=1)
    out = np.full((h, w), -np.inf)
    out[:he, :we] = full
    if he < h:
        out[he:, :we] = full[-1:]
    if we < w:
        out[:, we:] = out[:, we - 1:we]
    return out


def sample(tex: np.ndarray | list[np.ndarray], uv: np.ndarray, s: Sampler,
           lod: np.ndarray | None = None) -> np.ndarray:
    """Sample (H, W, C) texel values at uv (..., 2); a list of levels and lod for mipmapped state."""
    if not s.mips or isinstance(tex, np.ndarray) or lod is None:
        base = tex if isinstance(tex, np.ndarray) else tex[0]
        return _fetch(base, uv, s)
    levels = tex
    maxl = len(levels) - 1
    lam = np.clip(lod, 0.0, maxl)
    mag = lod <= 0.0
    if s.filter == "nearest":
        # NEAREST_MIPMAP_NEAREST: the nearest level, ceil(lambda + 0.5) - 1 (GL spec 8.14.3)
        lvl = np.clip(np.ceil(lam + 0.5) - 1, 0, maxl).astype(np.int64)
        out = np.zeros((*uv.shape[:-1], levels[0].shape[-1]))
        for k in np.unique(lvl):
            m = lvl == k
            out[m] = _fetch(levels[k], uv[m], s)
        out[mag] = _fetch(levels[0], uv[mag], s)
        return out
    # LINEAR_MIPMAP_LINEAR: bilinear in the two nearest levels, blended by frac(lambda).
    lo = np.floor(lam).astype(np.int64)
    f = (lam - lo)[..., None]
    out = np.zeros((*uv.shape[:-1], levels[0].shape[-1]))
    for k in np.unique(lo):
        m = lo == k
        a = _fetch(levels[k], uv[m], s)
        b = _fetch(levels[int(min(k + 1, maxl))], uv[m], s)
        if s.arithmetic == "fixed8":
            out[m] = lerp_fixed8(np.round(a * 255.0), np.round(b * 255.0), np.round(f[m] * 256.0)) / 255.0
        else:
            out[m] = a * (1 - f[m]) + b * f[m]
    out[mag] = _fetch(levels[0], uv[mag], s)
    return out
