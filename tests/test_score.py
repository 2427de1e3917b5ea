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


def test_the_blur_of_a_stack_is_each_image_blurred_and_matches_a_pixel_worked_by_hand() -> None:
    from harness.reference.ssao import decode_depth_bytes
    from harness.stages.score import BLUR_SIGMA
    si = inputs.scene_inputs("steps", 40, 24)
    g = si.gbuffer.encoded
    rng = np.random.default_rng(3)
    stack = rng.random((3, 24, 40))
    b = blur(stack, g, 8)
    for k in range(3):
        assert np.array_equal(b[k], blur(stack[k], g, 8))
    depth = decode_depth_bytes(g)
    for y, x in [(0, 0), (23, 39), (12, 5), (2, 38)]:       # corners and edges exercise the clamp
        num = den = 0.0
        for dy in range(-4, 4):
            for dx in range(-4, 4):
                yy, xx = min(max(y + dy, 0), 23), min(max(x + dx, 0), 39)
                wt = 1.0 / (1.0 + ((depth[y, x] - depth[yy, xx]) / (BLUR_SIGMA * depth[y, x])) ** 2)
                num, den = num + stack[1, yy, xx] * wt, den + wt
        assert abs(b[1, y, x] - num / den) < 1e-6    # the weights are float32 arithmetic; one tap is ~1e-2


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


# --- lutao scenes export / lutao score ----------------------------------------------------------------

def _write_ao(path, ao: np.ndarray, fmt: str = "float") -> None:
    import OpenImageIO as oiio
    assert oiio.ImageBuf(np.ascontiguousarray(ao[::-1, :, None].astype(np.float32))).write(str(path), fmt)


def test_exported_inputs_are_the_ones_the_shaders_sample(tmp_path) -> None:
    import json

    import OpenImageIO as oiio

    from .conftest import lutao
    res = lutao("scenes", "export", "--out", str(tmp_path), "--scene", "steps", "--resolution", "64x48")
    assert res.returncode == 0, res.stderr
    si = inputs.scene_inputs("steps", 64, 48)
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    png = oiio.ImageInput.open(str(tmp_path / "steps_64x48.depthnormals.png"), cfg).read_image("uint8")
    assert np.array_equal(np.asarray(png)[::-1], si.gbuffer.encoded)          # bytes exact, row 0 = last row
    depth = np.asarray(oiio.ImageInput.open(str(tmp_path / "steps_64x48.depth.exr")).read_image("float"))[::-1, :, 0]
    np.testing.assert_allclose(depth, si.gbuffer.depth, atol=1e-7)
    meta = json.loads((tmp_path / "steps_64x48.json").read_text())
    assert meta["shader_params"]["_NoiseFactor"] == 4.0 and "row_order" in meta["notes"]


@pytest.mark.parametrize("scene", scenes.list_scenes())
def test_lutao_score_ranks_a_blank_image_below_the_original(scene: str, tmp_path) -> None:
    import json

    from .conftest import lutao
    si = inputs.scene_inputs(scene, 96, 96)
    _write_ao(tmp_path / "orig.exr", render_reflect(si.reference(), {}, "float32"))
    _write_ao(tmp_path / "blank.png", np.ones((96, 96)), "uint8")
    got = {}
    for name in ("orig.exr", "blank.png"):
        res = lutao("score", str(tmp_path / name), "--scene", scene, "--json")
        assert res.returncode == 0, res.stderr
        got[name] = json.loads(res.stdout)["score"]
    assert got["orig.exr"] < got["blank.png"]


@pytest.mark.parametrize(("args", "message"), [
    (["--scene", "nowhere"], "unknown scene 'nowhere'"),
    (["--scene", "crease", "--resolution", "128x128"], "is 96x96, not the --resolution 128x128"),
    (["--scene", "crease", "--resolution", "big"], "give WxH"),
])
def test_lutao_score_refuses_bad_input(args: list[str], message: str, tmp_path) -> None:
    from .conftest import lutao
    _write_ao(tmp_path / "x.exr", np.ones((96, 96)))
    res = lutao("score", str(tmp_path / "x.exr"), *args)
    assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr
    (tmp_path / "junk.png").write_bytes(b"not an image")
    res = lutao("score", str(tmp_path / "junk.png"), "--scene", "crease")
    assert res.returncode == 2 and "junk.png" in res.stderr and "Traceback" not in res.stderr
