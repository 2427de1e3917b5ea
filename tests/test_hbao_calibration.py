"""Issue 28: lutao's horizon variants are calibrated by construction -- at intensity 1 their model's
mean bias against ground truth (AO - GT over each scene's geometry) is within +-0.01 on every scene
the bench scores, at the scenes' own radius R = 0.5. Judged at 160x90, where the bias is that of
bench/hbao_bias.py's 320x180 to 0.001 (at 96x96 hbao.fast's steps reads 0.012: too coarse)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness import scenes
from harness.reference.models import render_variant
from harness.stages.inputs import for_variant
from harness.toolchain.variants import catalog

W, H = 160, 90
BAR = 0.01
VARIANTS = ("default", "d8", "fast")


def _biases(variant: str, area_scale: float = 1.0, jitter: tuple[float, ...] = (0.0, 0.0)) -> dict[str, float]:
    """Mean AO - GT per bench scene for hbao.`variant` (float32 model), its distance limit
    (_Area) scaled by `area_scale` and its horizon cosines moved by jitter[3]."""
    v = catalog()["hbao"].variants[variant]
    defines = v.defines
    out = {}
    for name in scenes.list_scenes():
        si = for_variant(name, W, H, v)
        rinp = si.reference()
        rinp = dataclasses.replace(rinp, params=dict(rinp.params, _Area=rinp.params["_Area"] * area_scale))
        gt = scenes.ground_truth(si.scene, W, H)
        ao = render_variant("hbao", rinp, defines, "float32", None, jitter)
        out[name] = float(np.mean((ao - gt.ao)[gt.mask]))
    return out


@pytest.mark.parametrize("variant", VARIANTS)
def test_hbao_is_calibrated_at_intensity_1(variant: str) -> None:
    assert scenes.list_scenes(), "no bench scenes"
    assert all(scenes.load(n).radius == 0.5 for n in scenes.list_scenes())
    bias = _biases(variant)
    off = {k: round(v, 4) for k, v in bias.items() if abs(v) > BAR}
    assert not off, f"hbao.{variant}: mean bias beyond +-{BAR} at R = 0.5: {off}"


@pytest.mark.parametrize(("what", "area_scale", "jitter"), [
    # The distance limit at 0.8 R while ground truth counts hits to R: crease +0.016, steps +0.014.
    ("distance limit 20% short", 0.8, (0.0, 0.0)),
    # The old HORIZON_BIAS 0.1 put back (every horizon's cosine 0.1 lower): crease +0.012, steps +0.016.
    ("horizon bias 0.1", 1.0, (0.0, 0.0, 0.0, -0.1)),
])
def test_the_calibration_check_fails_a_miscalibrated_estimator(what: str, area_scale: float,
                                                               jitter: tuple[float, ...]) -> None:
    bias = _biases("d8", area_scale, jitter)
    assert max(abs(v) for v in bias.values()) > BAR, f"{what}: {bias}"
