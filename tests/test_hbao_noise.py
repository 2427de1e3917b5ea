"""Issue 28: the contact cross-hatch is gone. hbao reads its per-pixel rotation from _NoiseTex; over the
paper's random 16x16 noise the pipeline's 4x4 blur averages a different, incomplete set of rotations
in each window and leaves a pattern of period 16 (the hatch under the sphere of contact at R = 1.5).
The horizon variants are given lutgen.rotation_noise's tile instead (variants.toml `noise`), whose every
4x4 window holds all 16 rotations of the variant's period. Measured as bench/contact_hatch.py does, on
the float32 model at 320x180: the AO after the 4x4 blur against its rotation-averaged image, the
residual folded by (x mod 16, y mod 16). The paper's programs keep the paper's noise (their LUT is
baked from it)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

import lutgen
from harness import scenes
from harness.reference.models import render_variant
from harness.stages import inputs, score
from harness.toolchain.variants import catalog

RES = (320, 180)
BLUR = 4
ROTATIONS = 16
# The period-16 part measured (bench/contact_hatch.py, this module's measure): the paper's random noise
# 0.0031 / 0.0007 / 0.0065 (hbao, hbao.d8, hbao.fast), the rotation tile 0.00042 / 0.00025 / 0.00097.
BAR = {"default": 0.0015, "d8": 0.0004, "fast": 0.0025}


@functools.cache
def _contact() -> tuple[scenes.Scene, scenes.GBuffer, np.ndarray]:
    sc = dataclasses.replace(scenes.load("contact"), radius=1.5)
    return sc, scenes.gbuffer(sc, *RES), scenes.ground_truth(sc, *RES, radius=1.5).mask


def _render(variant: str, noise: np.ndarray) -> np.ndarray:
    sc, g, _ = _contact()
    rinp = inputs.ReferenceInputs(g.encoded, noise, scenes.shader_params(sc, *RES), *RES)
    return render_variant("hbao", rinp, catalog()["hbao"].variants[variant].defines, "float32")


def _constant(variant: str, frac: float) -> np.ndarray:
    """Every texel one rotation, `frac` of the variant's period, in the channels it reads."""
    _, size, period, encoding = catalog()["hbao"].variants[variant].noise_texture
    turn = 2 * np.pi * frac * period
    texel = [np.cos(turn) * 0.5 + 0.5, np.sin(turn) * 0.5 + 0.5, 0.5] if encoding == "unit" else [frac * period, 0.5, 0.5]
    return np.broadcast_to(np.round(np.array(texel) * 255).astype(np.uint8), (size, size, 3)).copy()


@functools.cache
def _ideal(variant: str) -> np.ndarray:
    _, g, _ = _contact()
    mean = np.mean([_render(variant, _constant(variant, (k + 0.5) / ROTATIONS)) for k in range(ROTATIONS)], axis=0)
    return score.blur(mean, g.encoded, BLUR)


def period16(variant: str, noise: np.ndarray) -> float:
    """The rms of the blurred AO's residual (against the rotation-averaged image) folded by 16 x 16."""
    _, g, mask = _contact()
    res = np.where(mask, score.blur(_render(variant, noise), g.encoded, BLUR) - _ideal(variant), np.nan)
    means = [np.nanmean(res[y::16, x::16]) for y in range(16) for x in range(16)]
    return float(np.sqrt(np.nanmean(np.square(means))))


@pytest.mark.parametrize("variant", sorted(BAR))
def test_the_rotation_tile_leaves_no_cross_hatch_and_the_papers_noise_does(variant: str) -> None:
    v = catalog()["hbao"].variants[variant]
    assert v.noise == "rotations"
    tiled, paper = period16(variant, v.noise_bytes()), period16(variant, lutgen.noise_bytes(16, 0))
    assert tiled < BAR[variant] < paper, f"hbao.{variant}: period-16 residual {tiled:.5f} (tile), {paper:.5f} (paper)"


def test_each_program_is_given_its_own_noise() -> None:
    """The horizon variants their rotation tile (R as turns, or RG as a unit vector, by how each reads
    it); the paper's programs the paper's noise; and inputs.for_variant hands the pass and the model
    the same bytes."""
    cat = catalog()
    paper = lutgen.noise_bytes(16, 0)
    for shader in ("ssao_reflect", "ssao_lut"):
        for v in cat[shader].variants.values():
            assert v.noise == "paper" and np.array_equal(v.noise_bytes(), lutgen.noise_bytes(v.noise_size, 0))
    want = {"default": (0.25, "angle"), "d8": (0.125, "angle"), "lut": (0.25, "unit"), "fast": (0.5, "unit"),
            "half": (0.5, "unit")}
    for name, (period, encoding) in want.items():
        v = cat["hbao"].variants[name]
        assert v.noise_texture[2:] == (period, encoding)
        si = inputs.for_variant("crease", 32, 24, v)
        assert np.array_equal(si.noise(), v.noise_bytes()) and np.array_equal(si.reference().noise, v.noise_bytes())
        assert np.array_equal(inputs.draw_inputs(si).textures["_NoiseTex"].data, v.noise_bytes())
        assert not np.array_equal(v.noise_bytes(), paper)
    # Every 4x4 window of the tile holds all 16 rotations, every row of it four evenly spaced ones.
    order = lutgen.kernels.ROTATION_ORDER
    assert sorted(order.ravel()) == list(range(16))
    assert all(set(order[y] % 4) == {y} and sorted(order[y] // 4) == [0, 1, 2, 3] for y in range(4))
    assert all(sorted(order[:, x] // 4) == [0, 1, 2, 3] for x in range(4))
    assert all(sorted(np.tile(order, (2, 2))[y:y + 4, x:x + 4].ravel()) == list(range(16))
               for y in range(4) for x in range(4))
