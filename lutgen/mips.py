"""Mip chains of a LUT: a box filter, and llvmpipe's 8-bit fixed-point blit, level 0 first.

A mipmapped LUT is the wrong way to store one (the sign code does not survive averaging), but
engines build mips by default; these chains let a runtime without a mip generator (WebGPU) upload
the same levels a model predicts with.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def lerp_fixed8(a: np.ndarray, b: np.ndarray, w: np.ndarray | float) -> np.ndarray:
    """An 8-bit fixed-point lerp as llvmpipe computes it: a + ((b - a) w + 128) >> 8.

    a, b: texel values in 0..255 (float arrays of integers); w: the weight in 1/256 steps (0..256).
    """
    return a + np.floor(((b - a) * w + 128.0) / 256.0)


def mip_chain(tex: np.ndarray, requantize: Callable[[np.ndarray], np.ndarray] | None = None,
              ) -> list[np.ndarray]:
    """Box-filtered levels of (H, W, C) texels down to 1x1, as glGenerateMipmap's reference rule.

    Returns float64 levels, level 0 = `tex` itself; `requantize` maps each new level to what its
    storage holds (rounding to a format's steps) before the next level is built from it.
    """
    levels = [tex]
    cur = tex.astype(np.float64)
    while cur.shape[0] > 1 or cur.shape[1] > 1:
        h2, w2 = max(1, cur.shape[0] // 2), max(1, cur.shape[1] // 2)
        fy, fx = cur.shape[0] // h2, cur.shape[1] // w2
        cur = cur[: h2 * fy, : w2 * fx].reshape(h2, fy, w2, fx, -1).mean(axis=(1, 3))
        if requantize is not None:
            cur = requantize(cur).astype(np.float64)
        levels.append(cur)
    return levels


def mip_chain_fixed8(tex: np.ndarray) -> list[np.ndarray]:
    """Levels as llvmpipe's glGenerateMipmap makes them for UNORM8 texels given in 0..1.

    A bilinear blit at each 2x2 centre in 8-bit fixed point, x then y, each lerp rounded (measured
    to the bit on Mesa 22.3 llvmpipe). Returns float64 levels in 0..1, level 0 = `tex`.
    """
    levels = [tex]
    cur = np.round(tex.astype(np.float64) * 255.0)
    while cur.shape[0] > 1 or cur.shape[1] > 1:
        if cur.shape[0] == 1:
            cur = np.concatenate([cur, cur], axis=0)
        if cur.shape[1] == 1:
            cur = np.concatenate([cur, cur], axis=1)
        cur = lerp_fixed8(lerp_fixed8(cur[0::2, 0::2], cur[0::2, 1::2], 128.0),
                          lerp_fixed8(cur[1::2, 0::2], cur[1::2, 1::2], 128.0), 128.0)
        levels.append(cur / 255.0)
    return levels


def upload_levels(data: np.ndarray) -> list[np.ndarray]:
    """The box-filtered chain of an upload array (uint8 UNORM or float16/32), in its own dtype.

    UNORM levels round to the nearest byte, as a box-filtering generator that stores bytes does.
    """
    if data.dtype == np.uint8:
        levels = mip_chain(data.astype(np.float64), lambda v: np.floor(v + 0.5))
    else:
        levels = mip_chain(data)
    return [np.ascontiguousarray(lv.astype(data.dtype)) for lv in levels]
