"""Stage 3: what the GPU should have drawn -- the NumPy reference model of the same configuration.

The model runs at the precision the generated shader computes at: binary16 for the fp16-emulating
builds, float32 otherwise. Pixels whose answer a thousandth of a pixel of interpolation error can
change are marked ambiguous (render_with_tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..reference import LutInput, ReferenceInputs, render_variant, render_with_tolerance
from ..reference.ssao import STAGES
from ..toolchain.variants import Variant


@dataclass
class Reference:
    image: np.ndarray          # (H, W) AO
    ambiguous: np.ndarray      # (H, W) bool
    precision: str             # the model precision it was computed at


@dataclass
class MediumpModels:
    """The binary16 model against the float32 one, and with one shader stage at binary16 at a time."""
    binary16: np.ndarray
    float32: np.ndarray
    by_stage: dict[str, np.ndarray]


def precision_of(variant: Variant) -> str:
    return "binary16" if variant.fp16emu else "float32"


def reference(variant: Variant, rinp: ReferenceInputs, lut: LutInput | None) -> Reference:
    prec = precision_of(variant)
    img, ambiguous = render_with_tolerance(variant.shader, rinp, variant.defines, prec, lut)
    return Reference(img, ambiguous, prec)


def needs_mediump_models(variant: Variant) -> bool:
    return variant.precision != "highp"


def mediump_models(variant: Variant, rinp: ReferenceInputs, lut: LutInput | None, ref: Reference) -> MediumpModels:
    """What mediump would do on a GPU that honours it; the reference already rendered is one of the two."""
    other_prec = "float32" if ref.precision == "binary16" else "binary16"
    other = render_variant(variant.shader, rinp, variant.defines, other_prec, lut)
    r16, r32 = (ref.image, other) if ref.precision == "binary16" else (other, ref.image)
    # The LUT's alpha code is a stage only where there is a LUT.
    stages = [s for s in STAGES if s != "alpha" or variant.shader == "ssao_lut"]
    by_stage = {s: render_variant(variant.shader, rinp, variant.defines, {s: "binary16"}, lut) for s in stages}
    return MediumpModels(r16, r32, by_stage)
