"""The verdicts of a user's programs, pure NumPy: the differential oracle (each target against the
median of the others' images), golden images and NumPy models, each by idiff's rule -- a program
fails when any pixel differs by more than `hardfail`, or more than `failpercent` percent of pixels
by more than `fail`; it warns likewise with `warn`/`warnpercent`. A pixel's difference is its
largest over the four channels, as idiff counts it. The bars are data (thresholds.toml)."""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import tomlfile

THRESHOLDS = Path(__file__).with_name("thresholds.toml")
KEYS = ("fail", "failpercent", "hardfail", "warn", "warnpercent")


@dataclass(frozen=True)
class Bars:
    fail: float
    failpercent: float
    hardfail: float
    warn: float
    warnpercent: float
    # The largest mean signed difference allowed (None: not judged): a shift of every pixel, as a 1%
    # constant makes, hides under an 8-bit golden's per-pixel step but not under its mean, where
    # the rounding averages out.
    bias: float | None = None

    def with_overrides(self, **kw: float | None) -> Bars:
        return Bars(**{k: (kw[k] if kw.get(k) is not None else getattr(self, k)) for k in KEYS},  # type: ignore[arg-type]
                    bias=self.bias)


@functools.cache
def bars(kind: str) -> Bars:
    """The bars of `differential`, `mediump`, `expect` or `model` from thresholds.toml."""
    t = tomlfile.load(THRESHOLDS, "conformance_thresholds")[kind]
    return Bars(**{k: float(t[k]) for k in KEYS}, bias=float(t["bias"]) if "bias" in t else None)


def ambiguity() -> tuple[float, float]:
    """(jump, percent): a pixel whose spread exceeds `jump` is on an edge where no answer can be
    told right; more than `percent` of them and the run cannot judge the program."""
    d = tomlfile.load(THRESHOLDS, "conformance_thresholds")["differential"]
    return float(d["ambiguous_jump"]), float(d["ambiguous_max_percent"])


def idiff(img: np.ndarray, ref: np.ndarray, b: Bars, slack: np.ndarray | None = None,
          quantum: float | None = None) -> dict[str, object]:
    """img against ref, both (H, W, C): the metrics and `pass`, `warn` or `fail`. `slack` (H, W):
    what each pixel may differ beyond the bars (the renderers' spread), taken off before counting."""
    if img.shape != ref.shape:
        return {"verdict": "fail", "reason": f"size {img.shape[1]}x{img.shape[0]} against {ref.shape[1]}x{ref.shape[0]}"}
    d = np.abs(img.astype(np.float64) - ref.astype(np.float64))
    # A NaN or infinity where the reference is finite (or the reverse) is a failing pixel.
    d = np.where(np.isfinite(img) & np.isfinite(ref), d, np.where(np.isnan(img) & np.isnan(ref), 0.0, np.inf))
    px = d.max(axis=2)
    if slack is not None:
        px = np.maximum(px - slack, 0.0)
    # A pixel finite in one image and not in the other fails whatever the slack.
    odd = np.isfinite(img).all(axis=2) != np.isfinite(ref).all(axis=2)
    px = np.where(odd | np.isnan(px), np.inf, px)
    n = px.size
    fail_pct = 100.0 * float((px > b.fail).sum()) / n
    warn_pct = 100.0 * float((px > b.warn).sum()) / n
    worst = float(px.max())
    if worst > b.hardfail or fail_pct > b.failpercent:
        v = "fail"
    elif worst > b.warn and warn_pct > b.warnpercent:
        v = "warn"
    else:
        v = "pass"
    iy, ix = np.unravel_index(int(np.argmax(px)), px.shape)
    extra: dict[str, object] = {}
    if b.bias is not None:
        ok = np.isfinite(img).all(axis=2) & np.isfinite(ref).all(axis=2)
        # Against an 8-bit golden (`quantum` 1/255) the image is rounded to the same steps first: a
        # correct one then differs by nothing at all, whatever few values it holds (a constant image's
        # rounding does not average out), and a shift of every pixel moves the share of values that
        # round up in proportion, so the mean still shows it.
        mine = np.round(img.astype(np.float64) / quantum) * quantum if quantum else img.astype(np.float64)
        bias = float((mine - ref.astype(np.float64))[ok].mean()) if ok.any() else 0.0
        extra["bias"] = bias
        if abs(bias) > b.bias and v != "fail":
            v = "fail"
            extra["reason"] = (f"every pixel is shifted: mean difference {bias:+.2g} (over the bias bar {b.bias:g}; "
                               f"the largest pixel difference {worst:.3g} is within the per-pixel bars)")
    return extra | {"verdict": v, "max": worst, "mean": float(px.sum()) / n, "fail_percent": fail_pct, "warn_percent": warn_pct,
            # The worst pixel, top row first as the image files show it.
            "worst_pixel": [int(ix), int(px.shape[0] - 1 - iy)], "bars": b.__dict__}


def finite(img: np.ndarray) -> dict[str, object] | None:
    """The one rule for a non-finite output, written once: a program that draws NaN or infinity
    anywhere fails, whatever it is judged against -- NaN against NaN is no difference, so a shader
    returning 0/0 on every target would otherwise pass every comparison. None when all is finite."""
    bad = ~np.isfinite(img)
    if not bad.any():
        return None
    px = bad.any(axis=2)
    return {"verdict": "fail", "nan_pixels": int(np.isnan(img).any(axis=2).sum()),
            "inf_pixels": int(np.isinf(img).any(axis=2).sum()),
            "reason": f"{100.0 * float(px.mean()):.3g}% of pixels are NaN or infinite; a shader's output must be "
                      "finite (look for 0/0, sqrt or log of a negative, normalize of a zero vector, an overflow)"}


def degenerate(img: np.ndarray, black: np.ndarray | None, textures: list[str]) -> dict[str, object] | None:
    """An output that cannot tell a right program from a wrong one fails, whatever it agrees with:
    the same value at every pixel (blank, or the inputs do not exercise the program), or the same
    image when every texture is black (it does not read them: an unbound or mistyped texture samples
    black on every target alike, which a differential judges equal). None when it is neither."""
    flat = img.reshape(-1, img.shape[2]).astype(np.float64)
    # Constant as its user sees it: no channel moves by an 8-bit step (a half-float image's rounding
    # alone moved an edge detect of a linear ramp by 3.5e-4, past an exact test).
    if (np.ptp(flat, axis=0) < 1.0 / 255.0).all():
        exact = (flat == flat[0]).all()
        return {"verdict": "fail", "reason": ("every pixel is (" if exact else "every pixel is within an 8-bit step of (")
                + ", ".join(f"{v:.4g}" for v in flat[0]) + "): a constant image cannot show a bug; give inputs the "
                "program's output varies with (a textured image, other uniforms), or judge a constant program with --expect"}
    if textures and black is not None and np.array_equal(img, black.astype(img.dtype)):
        return {"verdict": "fail", "reason": f"the image is the same with every texture black ({', '.join(textures)}): "
                "the program does not read its textures at these inputs, or samples one that is not bound"}
    return None


def strict(obj: object) -> object:
    """`obj` with every NaN or infinite float as None: results files are strict JSON (json.dumps
    would write a bare NaN or Infinity, which JSON readers other than Python's refuse)."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    return obj


def consensus(images: list[np.ndarray]) -> np.ndarray:
    """The per-value median of the targets' images: one target's bug cannot move it when three or
    more agree."""
    stack = np.stack([i.astype(np.float64) for i in images])
    # A NaN in one image does not make the median NaN (which every other image would then fail);
    # where all are NaN it stays NaN, without numpy's warning about it.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(stack, axis=0)


def spread(base: np.ndarray, shifted: list[np.ndarray]) -> np.ndarray:
    """(H, W): how far the image moves when every sample position moves by a renderer's coordinate
    precision (1/256 pixel, the GPUs' 8-bit sub-texel step) one way or the other -- how far two
    conforming renderers that round a coordinate differently may be apart at each pixel. Small
    where LINEAR filtering blends (a weight step times the texels' contrast); a jump at a texel
    edge under NEAREST, a depth edge or a comparison on a knife edge."""
    b = base.astype(np.float64)
    out = np.zeros(base.shape[:2])
    for s in shifted:
        d = np.abs(s.astype(np.float64) - b)
        # NaN under both positions is no movement; a NaN that comes and goes is not slack either
        # (idiff fails a non-finite pixel against a finite one whatever the slack).
        d = np.where(np.isnan(d), 0.0, d)
        out = np.maximum(out, np.where(np.isfinite(d), d, 0.0).max(axis=2))
    return out


def differential(images: dict[str, np.ndarray], b: Bars, slack: np.ndarray | None = None,
                 ) -> dict[str, dict[str, object]]:
    """Each target against the median of all the targets' images: with three or more, one
    target's bug cannot move the median where the others agree. With two, each is judged against
    the other, and a disagreement fails both (which one is wrong needs a third target, --expect or
    --model); one alone is unjudged."""
    out: dict[str, dict[str, object]] = {}
    if len(images) == 1:
        return {k: {"verdict": "unjudged", "reason": "the only target drawn: nothing to compare it with"} for k in images}
    med = consensus(list(images.values())) if len(images) >= 3 else None
    for k, img in images.items():
        others = sorted(j for j in images if j != k)
        ref = med if med is not None else images[others[0]]
        out[k] = idiff(img, ref, b, slack) | {"against": others}
    return out


def translator_split(verdicts: dict[str, str], translator_of: dict[str, str]) -> tuple[str, str] | None:
    """(failing, passing) translators when every image of one translator fails the differential and
    every image of another passes: the median then only says which translator has more votes
    (naga writes three targets, SPIRV-Cross two), not which one is right."""
    by: dict[str, set[str]] = {}
    for k, v in verdicts.items():
        by.setdefault(translator_of[k], set()).add(v)
    failing = [t for t, vs in by.items() if vs == {"fail"}]
    passing = [t for t, vs in by.items() if "fail" not in vs]
    return (failing[0], passing[0]) if failing and passing else None
