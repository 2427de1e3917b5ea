"""NumPy models of the test shaders (tests/shaders/), written from the HLSL, for `lutao matrix
--model`: what the tonemap draws when TexelSize is one texel, so every tap is a texel centre and the
GPU's bilinear filter returns the texel itself."""

from __future__ import annotations

import numpy as np


def _aces(x: np.ndarray) -> np.ndarray:
    return np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)


def tonemap(inputs: dict[str, np.ndarray], uniforms: dict[str, tuple[float, ...]], width: int, height: int,
            defines: dict[str, object]) -> np.ndarray:
    src = inputs["SceneColor"][..., :3]
    taps = int(uniforms["TapCount"][0])
    h, w = src.shape[:2]
    assert (w, h) == (width, height), "the model draws at the input's size"
    c = np.zeros_like(src)
    for k in range(taps):
        c += src[:, np.minimum(np.arange(w) + k, w - 1)]         # clamp-to-edge, one texel per tap
    c /= max(taps, 1)
    c *= 2.0 ** (uniforms["Exposure"][0] + float(defines.get("EXPOSURE_BIAS", 0.0)))   # type: ignore[arg-type]
    return _aces(c) / _aces(np.full(3, uniforms["WhitePoint"][0]))


def tonemap_bright(inputs: dict[str, np.ndarray], uniforms: dict[str, tuple[float, ...]], width: int, height: int,
                   defines: dict[str, object]) -> np.ndarray:
    """The tonemap with a bug of a port's size: its exposure 2% too high."""
    return tonemap(inputs, uniforms | {"Exposure": (uniforms["Exposure"][0] + np.log2(1.02),)}, width, height, defines)
