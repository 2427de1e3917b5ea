"""One full-screen pass of each generated program on each real renderer, checked by hand.

Constant G-buffer: every neighbour's depth equals the centre's, so each sample scores
step(f, 0) * (1 - smoothstep(f, a, 0)). With _Falloff = -1, _Area = 1: f = -1/2048, a = 1/2048,
t = (0 - f) / (a - f) = 1/2, smoothstep = t^2 (3 - 2t) = 1/2, so AO = 1 - mean(1 - 1/2) = 0.5.
If a uniform were not bound (0), AO would be 0 (_Falloff) or 1 (_Area) instead.
"""

from __future__ import annotations

import numpy as np
import pytest

import lutgen
from harness import programs
from harness.runners import gl, wgpu_runner
from harness.runners.common import DrawInputs, TextureInput


def _inputs() -> DrawInputs:
    g = np.broadcast_to(np.array([128, 128, 100, 50], np.uint8), (32, 32, 4)).copy()
    lut = lutgen.to_storage(lutgen.bake_lut(lutgen.noise_texture(16, 0)), "rgba8").astype(np.uint8)
    noise = lutgen.noise_bytes(16, 0)
    return DrawInputs(40, 24, {"_CameraDepthNormalsTexture": TextureInput(g),
                               "_SampleTex": TextureInput(lut, wrap="repeat"),
                               "_NoiseTex": TextureInput(noise, wrap="repeat")},
                      {"_SampleRange": 20.0, "_Falloff": -1.0, "_Area": 1.0, "_NoiseFactor": 4.0,
                       "_ProjectionParams": (1.0, 0.1, 100.0, 0.01)})


@pytest.mark.parametrize("shader", ["ssao_lut", "ssao_reflect"])
@pytest.mark.parametrize("target", ["es100", "es300", "es300-naga"])
def test_gl_program_draws_the_hand_computed_value(gl_ok: None, shader: str, target: str) -> None:
    img = gl.render(programs.load(shader, "default", target), _inputs())
    assert img.shape == (24, 40, 4)
    np.testing.assert_allclose(img[..., 0], 0.5, atol=1e-5)
    np.testing.assert_allclose(img[..., 3], 1.0)


@pytest.mark.parametrize("shader", ["ssao_lut", "ssao_reflect"])
def test_wgsl_program_draws_the_hand_computed_value(wgpu_ok: None, shader: str) -> None:
    img = wgpu_runner.render(programs.load(shader, "default", "wgsl"), _inputs())
    np.testing.assert_allclose(img[..., 0], 0.5, atol=1e-5)


def test_unbound_uniform_would_be_caught(gl_ok: None) -> None:
    inp = _inputs()
    inp.uniforms["_Area"] = 0.0   # what an unbound uniform reads
    img = gl.render(programs.load("ssao_lut", "default", "es300"), inp)
    assert not np.allclose(img[..., 0], 0.5, atol=1e-3)
