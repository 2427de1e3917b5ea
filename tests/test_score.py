"""The accuracy score and the pipeline's blur: the blur pass on the GPU is the one the NumPy model
applies, and the headline score ranks a blank image below the original on every scene."""

from __future__ import annotations

import numpy as np
import pytest

from harness import programs, scenes
from harness.reference import render_reflect
from harness.runners.common import TextureInput
from harness.stages import inputs, render
from harness.stages.score import blur, score


def _blur_on(target: str, ao: np.ndarray, si: inputs.SceneInputs) -> np.ndarray:
    d = inputs.draw_inputs(si)
    d.textures["_AOTex"] = TextureInput(np.ascontiguousarray(np.repeat(ao[..., None], 4, axis=2).astype(np.float32)))
    d.uniforms["_AOTexelSize"] = (1.0 / si.width, 1.0 / si.height, float(si.width), float(si.height))
    return render.draw(programs.load("ssao_blur", "tile16", target), d)


@pytest.mark.parametrize("target", ["es300", "wgsl"])
def test_the_gpu_blur_is_the_modelled_blur(target: str, gl_ok: None, wgpu_ok: None) -> None:
    si = inputs.scene_inputs("steps", 96, 64)
    ao = render_reflect(si.reference(), {}, "float32")
    gpu = _blur_on(target, ao, si)
    model = blur(ao, si.gbuffer.encoded, 16)
    assert np.abs(gpu - model).max() < 1e-5
    assert np.abs(model - ao).mean() > 0.02          # and it blurs: the noise pattern is gone


def test_the_blur_keeps_depth_edges() -> None:
    si = inputs.scene_inputs("sky", 96, 96)
    ao = np.where(si.gbuffer.mask, 0.25, 1.0)         # dark objects on a white far plane
    b = blur(ao, si.gbuffer.encoded, 16)
    inside = si.gbuffer.mask & ~np.roll(~si.gbuffer.mask, 1, 0) & ~np.roll(~si.gbuffer.mask, -1, 1)
    assert np.abs(b - ao)[inside].max() < 0.01


@pytest.mark.parametrize("scene", scenes.list_scenes())
def test_a_blank_image_scores_below_the_original_on_every_scene(scene: str) -> None:
    si = inputs.scene_inputs(scene, 96, 96)
    gt = scenes.ground_truth(si.scene, 96, 96)
    orig = render_reflect(si.reference(), {}, "float32")
    args = (gt.ao, gt.stderr, si.gbuffer.encoded, si.gbuffer.mask)
    s_orig, s_blank = score(orig, *args), score(np.ones_like(orig), *args)
    assert s_orig.score < s_blank.score, (s_orig, s_blank)
    # Mean |error| alone gets it backwards on most scenes: the reason for the score.
    if scene in ("contact", "crease", "sky"):
        assert s_blank.mean_abs < s_orig.mean_abs
