"""The NumPy oracle: each shader variant's math with the GPU's texture semantics and precision."""

from .models import MODELS, render_variant
from .precision import PRECISIONS, Precision
from .ssao import LutInput, ReferenceInputs, render_lut, render_reflect, render_with_tolerance
from .textures import Sampler, sample

__all__ = ["MODELS", "PRECISIONS", "LutInput", "Precision", "ReferenceInputs", "Sampler", "render_lut", "render_reflect",
           "render_variant", "render_with_tolerance", "sample"]
