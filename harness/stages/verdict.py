"""Stage 5: the judgement -- does the port compute what the model says (status), and is a LUT a
faithful replacement for the original algorithm (verdict)? Thresholds are data: thresholds.toml."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import tomlfile
from .compare import Metrics

THRESHOLDS_FILE = Path(__file__).with_name("thresholds.toml")


@functools.cache
def thresholds() -> dict:
    return tomlfile.load(THRESHOLDS_FILE, "thresholds")


@dataclass(frozen=True)
class Judgement:
    status: str          # pass | fail
    explanation: str     # why it failed; empty on a pass
    verdict: str         # faithful | degraded | broken: the worse of raw and after the blur
    verdicts: dict[str, str]   # raw, blurred


def rule_thresholds(rule: str, renderer: str = "", target: str = "", shader: str = "") -> dict:
    """The bars of a rule, with the overrides measured for this renderer, target and shader applied."""
    base = thresholds()["vs_reference"]
    t = dict(base[rule])
    for o in base.get("override", []):
        if (o["rule"] == rule and o["renderer"].lower() in renderer.lower() and target in o.get("targets", [target])
                and shader in o.get("shaders", [shader])):
            t |= {k: v for k, v in o.items() if k not in ("rule", "renderer", "targets", "shaders", "why", "proven")}
    return t


def port_status(m_ref: Metrics, img: np.ndarray, rule: str, model_gaps: list[dict], lut_filter: str | None,
                renderer: str = "", target: str = "", shader: str = "") -> tuple[str, str]:
    """pass when the GPU stays within what the model allows, by the cell's rule (thresholds.toml
    [vs_reference.<rule>]); else fail, and why. A failure in a configuration that quirks.toml lists
    as unmodelled on this renderer says so."""
    base = thresholds()["vs_reference"]
    t = rule_thresholds(rule, renderer, target, shader)
    why = []
    if not np.all(np.isfinite(img)):
        why.append("the GPU image holds NaN or infinity")
    if m_ref["ambiguous_percent"] > base["ambiguous_max_percent"]:   # type: ignore[operator]
        why.append(f"{m_ref['ambiguous_percent']:.1f}% of pixels are undetermined by the model (allowed "
                   f"{base['ambiguous_max_percent']}%): it cannot judge this cell")
    if "fail_percent" in t and m_ref["fail_percent"] > t["fail_percent"]:   # type: ignore[operator]
        why.append(f"{m_ref['fail_percent']:.2f}% of pixels are more than {t['fail']} from every answer the "
                   f"{rule} model allows (allowed {t['fail_percent']}%), max {m_ref['max']:.3g}")
    if "mean" in t and m_ref["mean"] > t["mean"]:   # type: ignore[operator]
        why.append(f"mean distance to the {rule} model {m_ref['mean']:.2g} (allowed {t['mean']:g})")
    gap = m_ref.get("model_gap_mean")
    if "mean_of_gap" in t and gap is not None and m_ref["mean"] > max(t["mean_of_gap"] * gap,  # type: ignore[operator]
                                                                     t.get("mean_floor", 0.0)):
        why.append(f"mean distance to the binary16 model {m_ref['mean']:.2g} is over {t['mean_of_gap']} of its "
                   f"distance to the float32 model ({gap:.2g}): it does not compute at binary16")
    whole = t.get("one_sample_percent", base["fail_percent_of_one_sample"])
    if m_ref.get("one_sample_percent", 0.0) > whole:   # type: ignore[operator]
        why.append(f"{m_ref['one_sample_percent']:.2f}% of pixels are a whole sample ({m_ref.get('one_sample', 0):.4f}) "
                   f"from every answer the {rule} model allows (allowed {whole}%)")
    if not why:
        return "pass", ""
    text = "; ".join(why)
    gap_q = [q for q in model_gaps if q.get("unmodelled_filter") == lut_filter]
    if gap_q:
        text += f"; known model gap, not a port bug: {gap_q[0]['why']}"
    return "fail", text


def pass_thresholds(shader: str) -> dict:
    """The bars of a pass a bundle runs beside its AO pass (thresholds.toml [vs_pass.<shader>])."""
    t = thresholds().get("vs_pass", {})
    if shader not in t:
        raise KeyError(f"{THRESHOLDS_FILE}: no [vs_pass.{shader}] bars; every pass the matrix draws needs them")
    return dict(t[shader])


def pass_status(m: Metrics, img: np.ndarray, shader: str) -> tuple[str, str]:
    """pass when every draw of the pass stays within what its model allows, by [vs_pass.<shader>];
    else fail, and why."""
    t = pass_thresholds(shader)
    base = thresholds()["vs_reference"]
    why = []
    if not np.all(np.isfinite(img)):
        why.append("the GPU image holds NaN or infinity")
    if m["ambiguous_percent"] > base["ambiguous_max_percent"]:   # type: ignore[operator]
        why.append(f"{m['ambiguous_percent']:.1f}% of values are undetermined by the model (allowed "
                   f"{base['ambiguous_max_percent']}%): it cannot judge this cell")
    if m["fail_percent"] > t["fail_percent"]:   # type: ignore[operator]
        why.append(f"{m['fail_percent']:.2f}% of values are more than {t['fail']:g} from every answer the {shader} "
                   f"model allows (allowed {t['fail_percent']}%), max {m['max']:.3g}")
    if m["mean"] > t["mean"]:   # type: ignore[operator]
        why.append(f"mean distance to the {shader} model {m['mean']:.2g} (allowed {t['mean']:g})")
    return ("fail", "; ".join(why)) if why else ("pass", "")


def floor_bound(values: list[float]) -> float:
    """The edge of what randomness alone produces: the largest seed twin's value, or mean + 3 sd."""
    v = np.abs(np.asarray(values, dtype=np.float64))
    return float(max(v.max(), v.mean() + 3.0 * v.std()))


def relative_verdict(mean: float, bias: float, mean_bound: float, bias_bound: float) -> tuple[str, float]:
    """faithful / degraded / broken by how far outside the noise floor's bounds (compare.floor_stats,
    the one place they are computed), and that ratio (1 = the floor's edge)."""
    to = thresholds()["vs_original"]
    ratio = max(mean / max(mean_bound, to["mean_negligible"]), abs(bias) / max(bias_bound, to["bias_negligible"]))
    if ratio <= 1.0:
        return "faithful", ratio
    return ("degraded" if ratio <= to["degraded_ratio"] else "broken"), ratio


RANK = {"faithful": 0, "degraded": 1, "broken": 2}
# Which of floor_stats's bounds judges which view of the difference: (mean bound, bias bound).
FLOOR_BOUNDS = {"raw": ("bound_raw", "bound_bias"), "blurred": ("bound_blurred", "bound_bias_blurred")}


def replacement_verdicts(raw: Metrics, blurred: Metrics, floor: dict) -> dict[str, str]:
    """The verdict raw and after the blur, and the cell's verdict: the worse of the two."""
    out = {}
    for view, m in (("raw", raw), ("blurred", blurred)):
        mb, bb = FLOOR_BOUNDS[view]
        out[view], _ = relative_verdict(float(m["mean"]), float(m["bias"]), float(floor[mb]), float(floor[bb]))  # type: ignore[arg-type]
    return out | {"verdict": max(out["raw"], out["blurred"], key=RANK.__getitem__)}


def vs_original(img: np.ndarray, original: np.ndarray, blurred: np.ndarray, original_blurred: np.ndarray,
                mask: np.ndarray, floor: dict) -> dict:
    """A replacement against the original, raw and after the pipeline's blur, by [vs_original]'s
    bars, with its verdicts: what the matrix, the bench and `lutao score` each judge, written once."""
    from . import compare
    to = thresholds()["vs_original"]
    raw = compare.with_bias(compare.compare(img, original, to["fail"], to["fail"] / 2, mask), img, original, mask)
    blur = compare.with_bias(compare.compare(blurred, original_blurred, to["fail"], to["fail"] / 2, mask),
                             blurred, original_blurred, mask)
    return {"raw": raw, "blurred": blur, "verdicts": replacement_verdicts(raw, blur, floor)}


def judge(metrics: dict[str, Metrics], img: np.ndarray, rule: str, model_gaps: list[dict], lut_filter: str | None,
          renderer: str = "", target: str = "", shader: str = "") -> Judgement:
    status, why = port_status(metrics["vs_reference"], img, rule, model_gaps, lut_filter, renderer, target, shader)
    v = replacement_verdicts(metrics["vs_original"], metrics["vs_original_blurred"], metrics["vs_original_floor"])  # type: ignore[arg-type]
    return Judgement(status, why, v["verdict"], {"raw": v["raw"], "blurred": v["blurred"]})
