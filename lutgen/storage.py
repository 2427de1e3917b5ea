"""Texture storage formats: exactly the values a GPU stores and returns when sampled (NEAREST).

UNORM channels round to the nearest of 2^b - 1 steps (GL/Vulkan conversion rule); sRGB applies the
sRGB transfer to RGB only (alpha stays linear), decoded back to linear on sampling; half rounds to
binary16 (round to nearest even). Values outside a format's range clamp as the GPU clamps them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import LutgenError


@dataclass(frozen=True)
class StorageFormat:
    """A texture format as the GPU stores it: UNORM bits per channel (sRGB or not), or a float type."""
    name: str
    bits: tuple[int, int, int, int] | None   # UNORM bits per channel; None for float formats
    srgb: bool = False
    float_dtype: type | None = None

    @property
    def is_float(self) -> bool:
        """True for half/float formats, which store values as they are (no [0, 1] clamp)."""
        return self.float_dtype is not None

    @property
    def max_values(self) -> np.ndarray:
        """Per channel, the largest stored integer of a UNORM format (2^bits - 1), float64 (4,)."""
        if self.bits is None:
            raise LutgenError(f"{self.name} is a float format: it has no UNORM steps")
        return np.array([(1 << b) - 1 for b in self.bits], dtype=np.float64)


FORMATS: dict[str, StorageFormat] = {f.name: f for f in (
    StorageFormat("rgba8", (8, 8, 8, 8)),
    StorageFormat("rgba4", (4, 4, 4, 4)),
    StorageFormat("rgb5a1", (5, 5, 5, 1)),
    StorageFormat("srgb8a8", (8, 8, 8, 8), srgb=True),
    StorageFormat("rgba16f", None, float_dtype=np.float16),
    StorageFormat("rgba32f", None, float_dtype=np.float32),
)}


def _fmt(fmt: str) -> StorageFormat:
    if fmt not in FORMATS:
        raise LutgenError(f"unknown storage format {fmt!r}; valid formats: {', '.join(FORMATS)}")
    return FORMATS[fmt]


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) of linear values, clamped to [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    """The inverse of `linear_to_srgb`, as a GPU decodes an sRGB texel on sampling."""
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def _check(lut: np.ndarray) -> np.ndarray:
    a = np.asarray(lut, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != 4:
        raise LutgenError(f"a LUT has 4 channels in its last axis, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise LutgenError("LUT holds NaN or infinity")
    return a


def to_storage(lut: np.ndarray, fmt: str) -> np.ndarray:
    """What a texture of format `fmt` holds for the float texels `lut` (..., 4).

    UNORM formats: uint16 integers 0..2^bits - 1 per channel (sRGB-encoded RGB for srgb8a8), values
    clamped to [0, 1] first; float formats: float16 or float32. Raises LutgenError on NaN/inf.
    """
    f = _fmt(fmt)
    a = _check(lut)
    if f.is_float:
        with np.errstate(over="ignore"):      # a value beyond the format becomes inf, as on a GPU
            return a.astype(f.float_dtype)
    if f.srgb:
        a = a.copy()
        a[..., :3] = linear_to_srgb(a[..., :3])
    return np.floor(np.clip(a, 0.0, 1.0) * f.max_values + 0.5).astype(np.uint16)


def from_storage(stored: np.ndarray, fmt: str) -> np.ndarray:
    """What a NEAREST sample of each stored texel returns to the shader: float32, same shape.

    The inverse of `to_storage` up to its rounding: k / (2^bits - 1), sRGB decoded for srgb8a8.
    """
    f = _fmt(fmt)
    if f.is_float:
        return np.asarray(stored).astype(np.float32)
    v = np.asarray(stored, dtype=np.float64) / f.max_values
    if f.srgb:
        v[..., :3] = srgb_to_linear(v[..., :3])
    return v.astype(np.float32)


def quantize(lut: np.ndarray, fmt: str) -> np.ndarray:
    """The LUT (..., 4) as the GPU returns it after storing it in `fmt`: float32, same shape.

    `from_storage(to_storage(lut, fmt), fmt)`: what the shader's NEAREST fetch sees.
    """
    return from_storage(to_storage(lut, fmt), fmt)
