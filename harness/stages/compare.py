"""Image comparison with OpenImageIO's ImageBufAlgo.compare (the idiff convention), with masks.

OIIO's compare has no mask; excluded pixels (sky, model-ambiguous pixels) are made equal in both
images before comparing, and the pixel share is taken over the pixels that remain.
"""

from __future__ import annotations

import math

import numpy as np
import OpenImageIO as oiio


def _buf(a: np.ndarray) -> oiio.ImageBuf:
    return oiio.ImageBuf(np.ascontiguousarray(a.astype(np.float32)[..., None]))


def compare(a: np.ndarray, b: np.ndarray, fail: float, warn: float, mask: np.ndarray | None = None,
            ) -> dict[str, float | None]:
    """Metrics of a against b over mask (True = compared): mean, RMS, max, share over fail/warn, PSNR."""
    if a.shape != b.shape:
        raise ValueError(f"images differ in shape: {a.shape} against {b.shape}")
    mask = np.ones(a.shape, bool) if mask is None else mask
    n = int(mask.sum())
    if n == 0:
        return {"mean": 0.0, "rms": 0.0, "max": 0.0, "fail_percent": 0.0, "warn_percent": 0.0, "psnr": None,
                "pixels": 0}
    # A pixel that is not finite in either image is a failing pixel: far apart in both directions,
    # so a NaN reference can never pass, not even against a NaN image.
    a2 = np.nan_to_num(np.where(mask, a, b), nan=1e6, posinf=1e6, neginf=-1e6)
    b = np.nan_to_num(np.where(mask, b, a2), nan=-1e6, posinf=-1e6, neginf=1e6)
    r = oiio.ImageBufAlgo.compare(_buf(a2), _buf(b), fail, warn)
    total = a.size
    # OIIO averages over every pixel; rescale to the compared ones.
    mean = r.meanerror * total / n
    rms = math.sqrt(r.rms_error ** 2 * total / n)
    # Identical images have no finite PSNR; None keeps the records strict JSON.
    psnr = None if rms == 0 else 20 * math.log10(1.0 / rms)
    return {"mean": float(mean), "rms": float(rms), "max": float(r.maxerror),
            "fail_percent": 100.0 * r.nfail / n, "warn_percent": 100.0 * r.nwarn / n, "psnr": psnr,
            "pixels": n}


Metrics = dict[str, float | None]
# What float rounding alone may move a pixel (the rules' own per-pixel `fail`): a pixel off by one
# sample, less this, has a whole sample wrong.
ROUNDING = 1e-3


def one_sample(samples: int) -> float:
    """The smallest distance that counts as a whole sample wrong, for an AO of `samples` samples:
    one sample is worth 1/samples of AO (0.0625 of 16), less what rounding may take off it."""
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    return 1.0 / samples - ROUNDING


def vs_reference(img: np.ndarray, lo: np.ndarray, hi: np.ndarray, ambiguous: np.ndarray, t: dict,
                 gap_mean: float | None = None, samples: int = 16) -> Metrics:
    """The GPU against the answers the model allows, pixel by pixel: the distance of each GPU value
    to the range [lo, hi] (zero inside it), over every pixel; the undetermined share is recorded,
    and the share of pixels a whole sample of `samples` away (at every precision)."""
    allowed = np.clip(np.nan_to_num(img, nan=np.inf), lo, hi)
    m = compare(img, allowed, t["fail"], t["warn"])
    with np.errstate(invalid="ignore"):
        m["one_sample_percent"] = 100.0 * float(np.mean(~(np.abs(img - allowed) < one_sample(samples))))
    m["one_sample"] = one_sample(samples)
    m["ambiguous_percent"] = 100.0 * float(ambiguous.mean())
    if gap_mean is not None:
        m["model_gap_mean"] = gap_mean
    return m


def mediump_metrics(binary16: np.ndarray, float32: np.ndarray, by_stage: dict[str, np.ndarray],
                    mask: np.ndarray, samples: int = 16) -> dict[str, object]:
    """How far mediump moves the image, in all and per shader stage (models only, over geometry);
    `fail_percent` counts pixels moved by a whole sample, `warn_percent` by more than ROUNDING."""
    whole = one_sample(samples)
    return {"mediump_vs_highp_model": compare(binary16, float32, whole, ROUNDING, mask),
            "mediump_by_stage": {s: compare(img, float32, whole, ROUNDING, mask) for s, img in by_stage.items()}}


def with_bias(m: Metrics, a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> Metrics:
    """Add the signed mean of a - b over mask: which way a differs, not only how much."""
    m["bias"] = float((a - b)[mask].mean()) if mask.any() else 0.0
    return m


def floor_stats(images: np.ndarray, blurred: np.ndarray, mask: np.ndarray) -> dict[str, object]:
    """The seed twins (images[1:]) against seed 0, raw and blurred: mean |difference| and signed bias
    per twin over mask, and the bound each verdict is judged by (verdict.floor_bound)."""
    from .verdict import floor_bound
    out: dict[str, object] = {"seeds": len(images) - 1}
    for name, stack in (("raw", images), ("blurred", blurred)):
        d = [float(np.abs(x - stack[0])[mask].mean()) for x in stack[1:]]
        b = [float((x - stack[0])[mask].mean()) for x in stack[1:]]
        key_b = "bias" if name == "raw" else "bias_blurred"
        out |= {name: d, key_b: b, f"bound_{name}": floor_bound(d), f"bound_{key_b}": floor_bound(b)}
    return out
