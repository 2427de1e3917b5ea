"""Level apart from shape: the one intensity exponent k per method (AO -> AO^k, the same k on every
scene) that minimises its mean score over the scenes. The score as drawn punishes a wrong AO level
through its error term; the score at the fitted k is what is left when the level is free (a method's
shape: where it occludes, and how much relative to elsewhere). Pure: images in, numbers out."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..reference.ssao import decode_depth_bytes
from ..stages import score

# Exponents tried: a coarse grid of factors of sqrt(2) from 1/4 to 8, then steps of 2^(1/8) around the best.
COARSE = [2.0 ** (j / 2) for j in range(-4, 7)]
FINE_STEPS = [2.0 ** (i / 8) for i in range(-3, 4)]


@dataclass(frozen=True)
class Target:
    """One scene's ground truth and the depth-aware blur of score.py with its weights computed once."""
    gt: np.ndarray
    mask: np.ndarray
    weights: np.ndarray      # (taps, H, W), normalised per pixel
    offsets: tuple           # (oy, ox) per tap, into the edge-padded image
    pad: tuple               # (lo, hi)

    @classmethod
    def of(cls, gt: np.ndarray, mask: np.ndarray, gbuffer: np.ndarray, size: int) -> Target:
        depth = decode_depth_bytes(gbuffer)
        h, w = depth.shape
        lo, hi = size // 2, size - size // 2 - 1
        dpad = np.pad(depth, ((lo, hi), (lo, hi)), mode="edge")
        scale = score.BLUR_SIGMA * depth
        offs = [(oy, ox) for oy in range(size) for ox in range(size)]
        wt = np.empty((len(offs), h, w))
        for t, (oy, ox) in enumerate(offs):
            rel = (depth - dpad[oy:oy + h, ox:ox + w]) / scale
            wt[t] = 1.0 / (1.0 + rel * rel)
        wt /= wt.sum(axis=0)
        return cls(np.asarray(gt, np.float64), mask, wt, tuple(offs), (lo, hi))

    def blur(self, stack: np.ndarray) -> np.ndarray:
        """score.blur of each image of a (K, H, W) stack."""
        lo, hi = self.pad
        h, w = stack.shape[1:]
        apad = np.pad(stack, ((0, 0), (lo, hi), (lo, hi)), mode="edge")
        acc = np.zeros(stack.shape)
        for t, (oy, ox) in enumerate(self.offsets):
            acc += apad[:, oy:oy + h, ox:ox + w] * self.weights[t]
        return acc

    def scores(self, ao: np.ndarray, exponents: list[float]) -> np.ndarray:
        """score.score(ao ** k).score for each k (the same formula, the blur's weights shared)."""
        a = np.clip(np.nan_to_num(np.asarray(ao, np.float64), nan=1.0), 0.0, 1.0)
        b = self.blur(np.stack([a ** k for k in exponents]))[:, self.mask]
        g = self.gt[self.mask]
        mae = np.abs(b - g).mean(axis=1)
        r = np.array([score._corr(bk, g) for bk in b])
        return mae + (1.0 - r) * float(g.std())


def fit(images: dict[str, dict[str, np.ndarray]], target_of) -> dict[str, dict]:
    """Per method (`images`: method -> scene -> AO), the exponent minimising its mean score over its
    scenes, with each scene's score there. Scene by scene (`target_of(scene)` builds one Target; one
    is held at a time: its weights are taps x pixels), a coarse pass then a fine one around each best."""
    methods = list(images)
    scene_names = list(dict.fromkeys(s for m in methods for s in images[m]))

    def per_scene(grids: dict[str, list[float]]) -> dict[str, np.ndarray]:
        out = {m: np.zeros((len(images[m]), len(grids[m]))) for m in methods}
        for sn in scene_names:
            t = target_of(sn)
            for m in methods:
                if sn in images[m]:
                    out[m][list(images[m]).index(sn)] = t.scores(images[m][sn], grids[m])
        return out

    coarse = per_scene({m: COARSE for m in methods})
    fine = {m: [COARSE[int(np.argmin(coarse[m].mean(axis=0)))] * f for f in FINE_STEPS] for m in methods}
    per = per_scene(fine)
    result = {}
    for m in methods:
        i = int(np.argmin(per[m].mean(axis=0)))
        result[m] = {"exponent": fine[m][i], "score_mean": float(per[m][:, i].mean()),
                     "scores": {sn: float(per[m][j, i]) for j, sn in enumerate(images[m])}}
    return result
