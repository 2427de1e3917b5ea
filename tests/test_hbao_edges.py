"""Issue 28: hbao along the screen's edges. A sample past the edge reads the edge texel (clamp to
edge); hbao takes that texel's plane where the texel is -- the surface continued past the edge --
where it used to take the edge's depth moved off-screen, a wall that was not there. Measured on the
model (float32) on crease, whose walls and floor reach every edge, at R = 1.5 (about 100 pixels at
320x180): the mean bias against ground truth in the 8-pixel bands along the edges was up to +0.044
(left; +0.019 bottom) for every variant and is now -0.007 to -0.004 for hbao and hbao.d8. hbao.fast's
right band is -0.022 now (+0.004 before): its two directions' own noise, not the edge (its left band
went +0.059 -> +0.002). Judged at 160x90 (the same bands as at 320x180 to 0.004)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness import scenes
from harness.reference import hbao
from harness.reference.models import render_variant
from harness.stages.inputs import scene_inputs
from harness.toolchain.variants import catalog

W, H = 160, 90
BAND = 4            # 8 pixels at 320x180
BAR = 0.025         # above the largest band bias measured now (0.022, hbao.fast), under the old +0.044


def _band_biases(variant: str) -> dict[str, float]:
    """Mean AO - GT of hbao.`variant` (model) in the bands along each edge of crease at R = 1.5."""
    si = scene_inputs("crease", W, H)
    sc = dataclasses.replace(si.scene, radius=1.5)
    si = dataclasses.replace(si, scene=sc, gbuffer=scenes.gbuffer(sc, W, H),
                             params=scenes.shader_params(sc, W, H, noise_size=si.noise_size))
    gt = scenes.ground_truth(sc, W, H, radius=1.5)
    ao = render_variant("hbao", si.reference(), catalog()["hbao"].variants[variant].defines, "float32")
    d = np.where(gt.mask, ao - gt.ao, np.nan)
    bands = {"bottom": d[:BAND], "top": d[-BAND:], "left": d[:, :BAND], "right": d[:, -BAND:]}
    return {k: float(np.nanmean(b)) for k, b in bands.items()}


@pytest.mark.parametrize("variant", ["default", "d8", "fast"])
def test_hbao_has_no_band_along_the_screen_edges(variant: str) -> None:
    biases = _band_biases(variant)
    assert all(abs(b) <= BAR for b in biases.values()), biases


def test_the_edge_depth_moved_off_screen_is_a_band(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plant: the texel centre left unclamped, as hbao was, under-occludes the left edge."""
    monkeypatch.setattr(hbao, "edge_texel", lambda P, cuv, texel: cuv)
    biases = _band_biases("default")
    assert max(biases.values()) > BAR, biases
