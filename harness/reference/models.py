"""The one registry of reference models: each shader's NumPy model under the shader's name, as
targets.py is for targets and runtimes.py for runtimes. Adding a model is adding an entry here."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .gtao import render_gtao
from .hbao import render_hbao
from .passes import PassAnswer, render_blur, render_composite, render_gbuffer_encode, render_ssao_upsample
from .ssao import LutInput, ReferenceInputs, render_lut, render_reflect

# (inputs, defines, precision -- one name, or one per stage for the paper's two --, LUT, jitter) -> AO
Model = Callable[[ReferenceInputs, dict[str, int], "str | dict[str, str]", "LutInput | None", tuple[float, ...]],
                 np.ndarray]


def _one_precision(precision: str | dict[str, str]) -> str:
    # The horizon models have one precision for every stage; a per-stage table means float32.
    return precision if isinstance(precision, str) else "float32"


def _lut(inp: ReferenceInputs, defines: dict[str, int], precision: str | dict[str, str], lut: LutInput | None,
         jitter: tuple[float, ...]) -> np.ndarray:
    if lut is None:
        raise ValueError("ssao_lut needs a LUT")
    return render_lut(inp, lut, defines, precision, jitter)


MODELS: dict[str, Model] = {
    "ssao_reflect": lambda inp, d, p, lut, j: render_reflect(inp, d, p, j),
    "ssao_lut": _lut,
    "hbao": lambda inp, d, p, lut, j: render_hbao(inp, d, _one_precision(p), j),
    "gtao": lambda inp, d, p, lut, j: render_gtao(inp, d, _one_precision(p), j),
}


def render_variant(shader: str, inp: ReferenceInputs, defines: dict[str, int], precision: str | dict[str, str],
                   lut: LutInput | None = None, jitter: tuple[float, ...] = (0.0, 0.0)) -> np.ndarray:
    """The model of `shader` (MODELS) on these inputs."""
    if shader not in MODELS:
        raise ValueError(f"no reference model for shader {shader!r}; the models: {', '.join(MODELS)}")
    return MODELS[shader](inp, defines, precision, lut, jitter)


# The passes a bundle runs beside its AO pass (passes.py): (texel values by texture name, as a fetch
# returns them; uniform values by name; the variant's defines) -> the draw's allowed answers.
PassModel = Callable[[dict[str, np.ndarray], dict[str, tuple[float, ...]], dict[str, int]], PassAnswer]


def _encode(tex: dict[str, np.ndarray], u: dict[str, tuple[float, ...]], d: dict[str, int]) -> PassAnswer:
    normals = None if d.get("NORMALS_FROM_DEPTH", 0) else tex["_NormalTex"]
    return render_gbuffer_encode(tex["_DepthTex"], normals, u["_ZBufferParams"], u["_CameraParams"],
                                 bool(d.get("FLIP_Y", 0)), float(np.ravel(u.get("_Orthographic", 0.0))[0]))


PASS_MODELS: dict[str, PassModel] = {
    "ssao_blur": lambda tex, u, d: render_blur(tex["_CameraDepthNormalsTexture"], tex["_AOTex"], u["_AOTexelSize"],
                                               d.get("BLUR_SIZE", 4)),
    "ssao_upsample": lambda tex, u, d: render_ssao_upsample(tex["_CameraDepthNormalsTexture"], tex["_AOTex"],
                                                            u["_AOTexelSize"]),
    "ao_composite": lambda tex, u, d: render_composite(tex["_AOTex"], tex["_ColorTex"], u["_AOParams"],
                                                       bool(d.get("FLIP_Y", 0))),
    "gbuffer_encode": _encode,
}


def render_pass(shader: str, textures: dict[str, np.ndarray], uniforms: dict[str, tuple[float, ...]],
                defines: dict[str, int]) -> PassAnswer:
    """The model of the pass `shader` (PASS_MODELS) for one draw."""
    if shader not in PASS_MODELS:
        raise ValueError(f"no reference model for the pass {shader!r}; the pass models: {', '.join(PASS_MODELS)}")
    return PASS_MODELS[shader](textures, uniforms, defines)
