"""Baking the reflection LUT (paper figure 4) and decoding it as the shader does (figure 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import LutgenError
from .kernels import PAPER_KERNEL

# The alpha channel holds code / CODE_SCALE; the shader recovers the code as int(alpha * 256).
CODE_SCALE = 256.0


@dataclass(frozen=True)
class Encoding:
    """What a LUT's texels hold: which vector the kernel is mirrored about, and how RGBA store the ray."""
    name: str
    mirror: str        # "raw": the colour (figure 4); "normalized-raw": normalize(c); "normalized": normalize(2c - 1)
    store: str         # "abs+code": |ray| in RGB, sign code in A; "biased": ray*0.5+0.5; "signed": ray
    shader_decode: str  # the ssao_lut SIGN_DECODE that reads it: alpha, biased, signed
    doc: str


ENCODINGS: dict[str, Encoding] = {e.name: e for e in (
    Encoding("paper", "raw", "abs+code", "alpha",
             "figure 4 exactly: mirror = raw noise colour; RGB = |ray|, A = code/256, "
             "code = 4(x<0) + 2(y<0) + (z<0). |ray| can exceed 1 and clips in UNORM storage."),
    Encoding("normalized", "normalized-raw", "abs+code", "alpha",
             "as the paper's original shader reflects: mirror = normalize(c), no remap; |ray| <= 1; "
             "same storage as paper. With tiled addressing it reproduces ssao_reflect's default exactly"),
    Encoding("corrected", "normalized", "abs+code", "alpha",
             "mirror = normalize(2c - 1), a random direction on the whole sphere (ssao_reflect's `remap` "
             "variant); |ray| <= 1; same storage as paper"),
    Encoding("biased", "normalized-raw", "biased", "biased",
             "the original's mirror normalize(c); RGB = ray * 0.5 + 0.5, A = 1: no sign code to lose to "
             "low alpha bits or premultiplication"),
    Encoding("signed", "normalized-raw", "signed", "signed",
             "the original's mirror normalize(c); RGB = ray, A = 1: for float (or SNORM) storage, no decode"),
)}


def _check_encoding(encoding: str) -> Encoding:
    if encoding not in ENCODINGS:
        raise LutgenError(f"unknown LUT encoding {encoding!r}; valid encodings: {', '.join(ENCODINGS)}")
    return ENCODINGS[encoding]


def mirror_vectors(noise: np.ndarray, encoding: str) -> np.ndarray:
    """The vectors the kernel is reflected about, float64 (H, W, 3), from noise colours (H, W, 3) in [0, 1].

    Raw colour for `paper`, normalize(c) for `normalized`/`biased`/`signed`, normalize(2c - 1) for
    `corrected`. Raises LutgenError for a zero vector that would have to be normalized.
    """
    enc = _check_encoding(encoding)
    noise = np.asarray(noise, dtype=np.float64)
    if noise.ndim != 3 or noise.shape[2] != 3 or noise.shape[0] < 1 or noise.shape[1] < 1:
        raise LutgenError(f"noise must have shape (H, W, 3), got {noise.shape}")
    if not np.all(np.isfinite(noise)):
        raise LutgenError("noise holds NaN or infinity")
    if noise.min() < 0.0 or noise.max() > 1.0:
        raise LutgenError(f"noise values must lie in [0, 1] (a colour texture), got [{noise.min()}, {noise.max()}]")
    if enc.mirror == "raw":
        return noise
    m = noise if enc.mirror == "normalized-raw" else noise * 2.0 - 1.0
    length = np.linalg.norm(m, axis=2, keepdims=True)
    if np.any(length < 1e-6):
        y, x = np.argwhere(length[..., 0] < 1e-6)[0]
        raise LutgenError(f"noise texel (x={x}, y={y}) is the zero vector; encoding {encoding!r} "
                         "normalizes it, which is undefined. Use another seed or a different texel value.")
    return m / length


def reflect_rays(noise: np.ndarray, kernel: np.ndarray, encoding: str) -> np.ndarray:
    """The reflected kernel, before storage: ray[y, i*W + x] = s_i - 2 r (s_i . r), float64 (H, W*n, 3).

    noise: (H, W, 3) colours in [0, 1]; kernel: (n, 3); r = mirror_vectors(noise, encoding)[y, x].
    """
    kernel = np.asarray(kernel, dtype=np.float64)
    if kernel.ndim != 2 or kernel.shape[1] != 3 or len(kernel) < 1:
        raise LutgenError(f"kernel must have shape (n, 3), got {kernel.shape}")
    if not np.all(np.isfinite(kernel)):
        raise LutgenError("kernel holds NaN or infinity")
    r = mirror_vectors(noise, encoding)                       # (H, W, 3)
    h, w, _ = r.shape
    with np.errstate(over="ignore", invalid="ignore"):     # bake_lut refuses a non-finite result
        dots = np.einsum("ic,hwc->hiw", kernel, r)           # (H, n, W)
        rays = kernel[None, :, None, :] - 2.0 * r[:, None, :, :] * dots[..., None]
    return rays.reshape(h, len(kernel) * w, 3)


def bake_lut(noise: np.ndarray, kernel: np.ndarray = PAPER_KERNEL, encoding: str = "paper") -> np.ndarray:
    """The LUT before storage quantisation: float32 (H, W*n, 4), row 0 = bottom (paper figure 4).

    noise: (H, W, 3) colours in [0, 1] as the shader reads `_NoiseTex` (`noise_texture`); kernel:
    (n, 3), the shader's RAND_SAMPLES. Tile i, texel (x, y) = column W*i + x, row y. What RGBA
    hold depends on the encoding (`ENCODINGS`); the ssao_lut variant whose SIGN_DECODE matches
    `ENCODINGS[encoding].shader_decode` reads it. Store it with `quantize`/`write`.
    """
    enc = _check_encoding(encoding)
    rays = reflect_rays(noise, kernel, encoding)
    out = np.empty((*rays.shape[:2], 4), dtype=np.float64)
    if enc.store == "abs+code":
        out[..., :3] = np.abs(rays)
        out[..., 3] = sign_codes(rays) / CODE_SCALE
    elif enc.store == "biased":
        out[..., :3] = rays * 0.5 + 0.5
        out[..., 3] = 1.0
    else:
        out[..., :3] = rays
        out[..., 3] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        lut = out.astype(np.float32)
    if not np.all(np.isfinite(lut)):
        raise LutgenError("the baked LUT is not finite (a kernel or noise so large that the reflection "
                          "overflows float32); kernel vectors are at most unit length")
    return lut


def decode_lut(texels: np.ndarray, encoding: str) -> np.ndarray:
    """The shader's decode in NumPy (figure 6 for the alpha-code encodings): float64 rays (..., 3).

    texels: (..., 4) as fetched (e.g. `quantize(bake_lut(...), fmt)`); the sign code is read as the
    shader reads it, int(float32(alpha) * 256).
    """
    enc = _check_encoding(encoding)
    t = np.asarray(texels)
    if t.shape[-1] != 4:
        raise LutgenError(f"texels must have 4 channels in the last axis, got shape {t.shape}")
    rgb = t[..., :3].astype(np.float64)
    if enc.store == "abs+code":
        code = np.trunc(t[..., 3].astype(np.float32) * np.float32(CODE_SCALE)).astype(np.int64)  # int(a * 256)
        return rgb * code_signs(code)
    if enc.store == "biased":
        return rgb * 2.0 - 1.0
    return rgb


def sign_codes(rays: np.ndarray) -> np.ndarray:
    """The alpha sign code of rays (..., 3): 4 (x < 0) + 2 (y < 0) + (z < 0), int (...)."""
    neg = np.asarray(rays) < 0
    return 4 * neg[..., 0] + 2 * neg[..., 1] + neg[..., 2]


def code_signs(code: np.ndarray) -> np.ndarray:
    """The sign of each axis that a sign code stands for, as figure 6 decodes it: float64 (..., 3) of +-1.

    x is negated when code / 2 is 2 or 3, y when it is 1 or 3, z when code is odd -- the paper's
    shader's tests, which agree with `sign_codes` for codes 0..7.
    """
    code = np.asarray(code).astype(np.int64)
    half = code // 2
    sx = np.where((half == 2) | (half == 3), -1.0, 1.0)
    sy = np.where((half == 1) | (half == 3), -1.0, 1.0)
    sz = np.where(code % 2 == 1, -1.0, 1.0)
    return np.stack([sx, sy, sz], axis=-1)
