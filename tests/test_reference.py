"""The reference model: texture semantics, precision behaviour, and agreement with the GPU."""

from __future__ import annotations

import numpy as np
import pytest

import lutgen
from harness import scenes
from harness.reference import (
    LutInput,
    ReferenceInputs,
    Sampler,
    render_lut,
    render_reflect,
    sample,
)
from harness.reference.textures import quad_lod
from lutgen import mip_chain, mip_chain_fixed8


def _inputs(name: str = "crease", w: int = 96, h: int = 96) -> ReferenceInputs:
    s = scenes.load(name)
    gb = scenes.gbuffer(s, w, h)
    noise = lutgen.noise_bytes(16, 0)
    return ReferenceInputs(gb.encoded, noise, scenes.shader_params(s, w, h), w, h)


def _lut(enc: str = "paper", fmt: str = "rgba8", n: int = 16) -> LutInput:
    kern = lutgen.kernels.shader_kernel(n)
    return LutInput(lutgen.quantize(lutgen.bake_lut(lutgen.noise_texture(16, 0), kern, enc), fmt))


def test_nearest_samples_texel_centres_with_wrap_and_clamp() -> None:
    tex = np.arange(4, dtype=np.float64).reshape(1, 4, 1)
    uv = np.array([[0.0, 0.5], [0.2499, 0.5], [0.25, 0.5], [1.1, 0.5], [-0.1, 0.5]])
    np.testing.assert_array_equal(sample(tex, uv, Sampler("nearest", "clamp"))[:, 0], [0, 0, 1, 3, 0])
    np.testing.assert_array_equal(sample(tex, uv, Sampler("nearest", "repeat"))[:, 0], [0, 0, 1, 0, 3])


def test_linear_interpolates_between_texel_centres() -> None:
    tex = np.array([[[0.0], [1.0]]])
    uv = np.array([[0.25, 0.5], [0.5, 0.5], [0.75, 0.5]])
    np.testing.assert_allclose(sample(tex, uv, Sampler("linear", "clamp"))[:, 0], [0.0, 0.5, 1.0])
    edges = np.array([[0.0, 0.5], [1.0, 0.5]])
    np.testing.assert_allclose(sample(tex, edges, Sampler("linear", "clamp"))[:, 0], [0.0, 1.0])
    np.testing.assert_allclose(sample(tex, edges, Sampler("linear", "repeat"))[:, 0], [0.5, 0.5])


def test_mip_selection_follows_the_screen_derivative() -> None:
    tex = np.zeros((4, 4, 1))
    tex[:2, :2] = 1.0
    levels = mip_chain(tex)
    assert [lv.shape[:2] for lv in levels] == [(4, 4), (2, 2), (1, 1)] and levels[2][0, 0, 0] == 0.25
    x = (np.arange(8) + 0.5) / 8
    uv = np.stack(np.meshgrid(x, x), -1)
    assert np.all(quad_lod(uv, (4, 4)) == -1.0)           # magnified: level 0
    assert np.all(quad_lod(uv * 4, (4, 4)) == 1.0)        # two texels per pixel: level 1
    out = sample(levels, uv * 8, Sampler("nearest", "repeat", True), quad_lod(uv * 8, (4, 4)))
    assert np.allclose(out, 0.25)                          # four texels per pixel: the 1x1 level


@pytest.mark.parametrize("shader", ["reflect", "lut"])
def test_float32_differs_from_float64_only_where_a_threshold_flips(shader: str) -> None:
    inp = _inputs("steps", 96, 96)
    trace: dict[str, np.ndarray] = {}
    if shader == "reflect":
        a32 = render_reflect(inp, {}, "float32")
        a64 = render_reflect(inp, {}, "float64", trace=trace)
    else:
        a32 = render_lut(inp, _lut(), {}, "float32")
        a64 = render_lut(inp, _lut(), {}, "float64")
        render_reflect(inp, {}, "float64", trace=trace)   # same G-buffer lookups' neighbourhood
    diff = np.abs(a32 - a64)
    assert diff.max() < 1.0                                # never wholesale different
    big = diff > 1e-4
    assert big.mean() < 0.05
    if shader == "reflect":
        near_edge = (trace["texel"] < 1e-3) | (trace["step"] < 1e-5) | (trace["sign"] < 1e-5)
        assert np.all(near_edge[big]), "a float32/float64 difference away from every discontinuity"
    small = diff[~big]
    assert small.max() < 1e-4


def test_binary16_changes_the_image_where_mediump_matters() -> None:
    inp = _inputs("crease", 96, 96)
    a32 = render_lut(inp, _lut(), {}, "float32")
    a16 = render_lut(inp, _lut(), {}, "binary16")
    # Depth decoded at half precision keeps ~11 bits: neighbour depth differences near the
    # _Falloff threshold flip; elsewhere the image stays the same.
    changed = np.abs(a16 - a32) > 0.01
    assert 0.01 < changed.mean() < 0.5


def test_reference_sees_rgba4_destroy_the_paper_lut() -> None:
    inp = _inputs()
    good = render_lut(inp, _lut("paper", "rgba8"), {}, "float32")
    bad = render_lut(inp, _lut("paper", "rgba4"), {}, "float32")
    assert np.abs(good - bad).mean() > 0.01


def test_llvmpipe_mip_generation_rounds_each_lerp() -> None:
    # Texels 0, 1 / 1, 2 (bytes): the box mean is exactly 1, but llvmpipe's blit lerps x then y in
    # 8-bit fixed point with rounding: lerp(0, 1) = 1, lerp(1, 2) = 2, lerp(1, 2) = 2 -> 2.
    tex = np.array([[[0.0], [1.0]], [[1.0], [2.0]]]) / 255.0
    assert mip_chain_fixed8(tex)[1][0, 0, 0] * 255 == pytest.approx(2.0)
    assert np.round(mip_chain(tex, lambda v: np.floor(v * 255 + 0.5) / 255)[1][0, 0, 0] * 255) == 1.0
