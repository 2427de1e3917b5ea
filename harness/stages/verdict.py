"""Stage 5: the judgement -- does the port compute what the model says (status), and is a LUT a
faithful replacement for the original algorithm (verdict)? Thresholds are data: thresholds.toml."""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LutaoError
from .compare import Metrics

THRESHOLDS_FILE = Path(__file__).with_name("thresholds.toml")


@functools.cache
def thresholds() -> dict:
    try:
        return tomllib.loads(THRESHOLDS_FILE.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise LutaoError(f"{THRESHOLDS_FILE}: {e}") from None


@dataclass(frozen=True)
class Judgement:
    status: str          # pass | fail
    explanation: str     # why it failed; empty on a pass
    verdict: str         # faithful | degraded | broken


def port_status(m_ref: Metrics, img: np.ndarray, model_gaps: list[dict], lut_filter: str | None,
                ) -> tuple[str, str]:
    """pass when few enough pixels disagree with the model and none is NaN; else fail and why.

    A failure in a configuration that quirks.toml lists as unmodelled on this renderer says so."""
    t = thresholds()["vs_reference"]
    if m_ref["fail_percent"] <= t["fail_percent"] and np.all(np.isfinite(img)):   # type: ignore[operator]
        return "pass", ""
    why = (f"{m_ref['fail_percent']:.2f}% of pixels differ from the reference model by more "
           f"than {t['fail']} (allowed {t['fail_percent']}%), max {m_ref['max']:.3f}")
    gap = [q for q in model_gaps if q.get("unmodelled_filter") == lut_filter]
    if gap:
        why += f"; known model gap, not a port bug: {gap[0]['why']}"
    return "fail", why


def replacement_verdict(m_orig: Metrics) -> str:
    """faithful / degraded / broken, from the difference to the original on the same renderer."""
    to = thresholds()["vs_original"]
    if m_orig["mean"] <= to["faithful_mean"] and m_orig["fail_percent"] <= to["faithful_percent"]:  # type: ignore[operator]
        return "faithful"
    if m_orig["mean"] <= to["degraded_mean"]:   # type: ignore[operator]
        return "degraded"
    return "broken"


def judge(metrics: dict[str, Metrics], img: np.ndarray, model_gaps: list[dict], lut_filter: str | None,
          ) -> Judgement:
    status, why = port_status(metrics["vs_reference"], img, model_gaps, lut_filter)
    return Judgement(status, why, replacement_verdict(metrics["vs_original"]))
