"""ao_upsample (half-resolution AO back to the frame) against its NumPy model on every target it is
built for, and the comparison proven by planted bugs of a port's size: the edge taps one texel off, the
bilinear fetch an eighth of a texel off, the edge tolerance 1.1x, the edge test dropped."""

from __future__ import annotations

import numpy as np
import pytest

from harness import programs
from harness.reference.ssao import decode_depth_bytes
from harness.reference.textures import sample
from harness.reference.upsample import LINEAR, UPSAMPLE_TOLERANCE, pixel_centres, render_upsample
from harness.runners.common import DrawInputs, TextureInput
from harness.stages import inputs, render

FRAME = (96, 96)
# GPU against the model: measured on llvmpipe and lavapipe (Mesa 22.3.6) at most 9.3e-6 (edge-aware)
# and 2.2e-6 (bilinear) on these inputs, no pixel's edge test going the other way; ten times that,
# and no pixel over it. (A GPU filtering with 8-bit weights would need ~2e-3: not measured here.)
ATOL = 1e-4
EDGE_TIES = 0


def _case() -> tuple[np.ndarray, np.ndarray]:
    """The steps scene's G-buffer at the frame and its point-sampled half-resolution depth beside a
    seeded random AO (the AO's texel-to-texel contrast makes any misplaced fetch visible)."""
    full = inputs.scene_inputs("steps", *FRAME).gbuffer.encoded
    half = inputs.scene_inputs("steps", FRAME[0] // 2, FRAME[1] // 2).gbuffer.encoded
    ao = np.random.default_rng(7).uniform(0.2, 1.0, half.shape[:2])
    tex = np.zeros((*half.shape[:2], 4), np.float16)
    tex[..., 0], tex[..., 1], tex[..., 3] = ao, decode_depth_bytes(half), 1.0
    return tex, full


def _draw(variant: str, target: str, tex: np.ndarray, full: np.ndarray) -> np.ndarray:
    prog = programs.load("ao_upsample", variant, target)
    h, w = tex.shape[:2]
    d = DrawInputs(full.shape[1], full.shape[0],
                   {"_CameraDepthNormalsTexture": TextureInput(full), "_AOTex": TextureInput(tex, filter="linear")},
                   {"_AOTexelSize": (1.0 / w, 1.0 / h, float(w), float(h))})
    return render.draw(prog, d)


def agrees(img: np.ndarray, model: np.ndarray) -> bool:
    return int((np.abs(img - model) > ATOL).sum()) <= EDGE_TIES


CELLS = [("default", "es300"), ("default", "es300-naga"), ("bilinear", "es300"), ("bilinear", "es100"),
         ("implicit_lod", "es100"), ("default", "wgsl"), ("default", "wgsl-unroll"), ("bilinear", "wgsl")]


@pytest.mark.parametrize(("variant", "target"), CELLS)
def test_the_upsample_draws_its_model(variant: str, target: str, request: pytest.FixtureRequest) -> None:
    request.getfixturevalue("wgpu_ok" if target.startswith("wgsl") else "gl_ok")
    tex, full = _case()
    img = _draw(variant, target, tex, full)
    model = render_upsample(tex, full, edge_aware=variant != "bilinear")
    assert agrees(img, model), float(np.abs(img - model).max())


def _shifted(tex: np.ndarray, full: np.ndarray, du: float) -> np.ndarray:
    """The model's bilinear fetch moved by du texels: what a wrong texel-centre convention gives."""
    uv = pixel_centres(full.shape[1], full.shape[0]) + np.array([du / tex.shape[1], 0.0])
    return sample(tex.astype(np.float64), uv, LINEAR)[..., 0]


def test_planted_upsample_bugs_of_a_ports_size_are_seen(gl_ok: None) -> None:
    tex, full = _case()
    img = _draw("default", "es300", tex, full)
    edge = render_upsample(tex, full) != render_upsample(tex, full, edge_aware=False)
    assert 0 < edge.mean() < 0.2                       # the scene has edges, and they are few
    rolled = tex.copy()
    rolled[..., 0] = np.roll(tex[..., 0], 1, axis=1)    # the edge taps' AO one texel to the side
    bugs = {"edge taps one texel off": np.where(edge, render_upsample(rolled, full), render_upsample(tex, full)),
            "bilinear 1/8 texel off": np.where(edge, render_upsample(tex, full), _shifted(tex, full, 0.125)),
            "tolerance 1.1x": render_upsample(tex, full, tolerance=1.1 * UPSAMPLE_TOLERANCE),
            "no edge test": render_upsample(tex, full, edge_aware=False)}
    for name, bad in bugs.items():
        assert not agrees(img, bad), name
