"""Accuracy as a user sees it: after the pipeline's blur, against ray-cast ground truth, with a
headline score that a blank image cannot win.

Mean |error| alone ranks an all-white image above the original SSAO on most scenes (it is never
wrong where nothing occludes, which is most pixels). So the score adds what the image fails to
show: structural error = mean |blur(AO) - GT| + (1 - r) * std(GT), with r the correlation of the
blurred AO with the ground truth over the geometry. A constant image has r = 0 and pays the whole
contrast of the scene; an image that follows the occlusion pays less. Lower is better.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .. import scenes
from ..reference.ssao import decode_depth_bytes

# ssao_blur.hlsl's weight: w = 1 / (1 + (|depth - depth'| / (BLUR_SIGMA * depth))^2): taps within a few
# percent of the centre's depth count fully (a surface, even slanted), taps across a depth edge not.
BLUR_SIGMA = 0.02


def blur(ao: np.ndarray, gbuffer: np.ndarray, size: int = 16) -> np.ndarray:
    """The depth-aware box blur of ssao_blur.hlsl (BLUR_SIZE = size) in NumPy: float64 (H, W), or
    (K, H, W) for a stack of K images over the same G-buffer (the weights are computed once).

    Taps at whole-texel offsets -size/2 .. size/2 - 1 around each pixel, clamped at the edges,
    weighted by the decoded depth difference -- the blur an SSAO pipeline runs over the noise tile."""
    depth = decode_depth_bytes(gbuffer)
    h, w = depth.shape
    lo, hi = size // 2, size - size // 2 - 1
    # Edge padding is the clamp-to-edge of the shader's taps; slices of it avoid a gather per tap.
    dpad = np.pad(depth, ((lo, hi), (lo, hi)), mode="edge")
    a = np.asarray(ao, dtype=np.float64)
    apad = np.pad(a, [(0, 0)] * (a.ndim - 2) + [(lo, hi), (lo, hi)], mode="edge")
    acc = np.zeros(a.shape)
    wsum = np.zeros((h, w))
    scale = BLUR_SIGMA * depth
    for oy in range(size):
        for ox in range(size):
            rel = (depth - dpad[oy:oy + h, ox:ox + w]) / scale
            wt = 1.0 / (1.0 + rel * rel)
            acc += apad[..., oy:oy + h, ox:ox + w] * wt
            wsum += wt
    return acc / wsum


@dataclass(frozen=True)
class Score:
    score: float            # the headline: structural error, lower is better
    mean_abs: float         # mean |AO - GT|, unblurred
    bias: float             # mean (AO - GT): < 0 over-occludes, > 0 under-occludes
    mean_abs_blurred: float
    correlation_blurred: float
    gt_std: float
    gt_stderr_max: float    # the ground truth's own largest binomial standard error
    pixels: int

    def to_json(self) -> dict[str, float | int]:
        return asdict(self)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.std() < 1e-9 or b.std() < 1e-9:
        return 0.0        # a constant image shows no structure
    return float(np.corrcoef(a, b)[0, 1])


def score(ao: np.ndarray, gt: np.ndarray, gt_stderr: np.ndarray, gbuffer: np.ndarray, mask: np.ndarray,
          blur_size: int = 16) -> Score:
    """Score an AO image (H, W) against ground truth over `mask` (the pixels where GT was cast)."""
    b = blur(np.nan_to_num(ao, nan=1.0), gbuffer, blur_size)
    e, eb, g = (ao - gt)[mask], (b - gt)[mask], gt[mask]
    r = _corr(b[mask], g)
    mae_b = float(np.abs(eb).mean())
    return Score(mae_b + (1.0 - r) * float(g.std()), float(np.abs(e).mean()), float(e.mean()), mae_b, r,
                 float(g.std()), float(gt_stderr[mask].max()) if mask.any() else 0.0, int(mask.sum()))


def ground_truth(scene: scenes.Scene, width: int, height: int) -> scenes.GroundTruth:
    """The ground truth a frame is scored against: every pixel up to max_pixels, else a grid of about
    max_pixels with fewer rays (thresholds.toml [vs_ground_truth]); cached on disk."""
    from .verdict import thresholds
    t = thresholds()["vs_ground_truth"]
    if width * height <= t["max_pixels"]:
        return scenes.ground_truth(scene, width, height)
    stride = math.ceil(math.sqrt(width * height / t["max_pixels"]))
    return scenes.ground_truth(scene, width, height, rays=t["large_rays"], stride=stride)
