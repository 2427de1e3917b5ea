"""Stage 1: what a pass is given -- the scene's G-buffer and parameters, the noise texture, the LUT.

The LUT comes out twice: as the upload a runtime takes (bytes and a GL sized format, or WebGPU mip
levels) and as what its fetches return on the renderer at hand, including the measured renderer
quirks (quirks.toml), which is what the reference model samples.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import lutgen
from lutgen.kernels import shader_kernel

from .. import scenes, tomlfile
from ..errors import LutaoError
from ..reference import LutInput, ReferenceInputs, Sampler
from ..runners.common import DrawInputs, TextureInput
from ..toolchain.variants import Variant
from ..toolchain.variants import noise_bytes as variant_noise
from . import probes

NOISE_SEED = 0
GL_INTERNAL = {"rgba4": 0x8056, "rgb5a1": 0x8057}   # sRGB goes through TextureInput.srgb
WGPU_FORMATS = ("rgba8", "srgb8a8", "rgba16f", "rgba32f")
QUIRKS_FILE = Path(__file__).with_name("quirks.toml")
LUT_FILTERS = ("nearest", "linear", "linear_mips")


class Unsupported(LutaoError):
    """The runtime cannot represent this configuration; the reason is the message."""


@dataclass(frozen=True)
class LutSpec:
    """How a LUT is baked, stored and sampled."""
    encoding: str
    format: str = "rgba8"
    filter: str = "nearest"          # one of LUT_FILTERS
    premultiplied: bool = False      # imported by an engine that treats alpha as transparency


@dataclass
class LutData:
    stored: np.ndarray        # the format's stored values (UNORM ints or floats)
    returned: LutInput        # what a fetch returns on this renderer, for the reference model


@dataclass(frozen=True)
class SceneInputs:
    scene: scenes.Scene
    gbuffer: scenes.GBuffer
    params: dict[str, float]
    width: int
    height: int
    noise_size: int
    # The variant's _NoiseTex (Variant.noise_texture); None: the paper's random noise of noise_size.
    noise_texture: tuple | None = None

    def noise(self) -> np.ndarray:
        """The noise the pass is given and the model reads: the same bytes for both."""
        return noise_bytes(self.noise_size) if self.noise_texture is None else variant_noise(self.noise_texture)

    def reference(self) -> ReferenceInputs:
        """The same inputs as the reference model takes them."""
        return ReferenceInputs(self.gbuffer.encoded, self.noise(), dict(self.params), self.width, self.height)


@functools.cache
def scene_inputs(scene: str, width: int, height: int, noise_size: int = 16, noise_texture: tuple | None = None
                 ) -> SceneInputs:
    s = scenes.load(scene)
    return SceneInputs(s, scenes.gbuffer(s, width, height),
                       scenes.shader_params(s, width, height, noise_size=noise_size), width, height, noise_size,
                       noise_texture)


def for_variant(scene: str, width: int, height: int, variant: Variant) -> SceneInputs:
    """A scene's inputs as `variant` is given them: its own noise texture (variants.toml `noise`)."""
    return scene_inputs(scene, width, height, variant.noise_size, variant.noise_texture)


def noise_bytes(size: int = 16) -> np.ndarray:
    return lutgen.noise_bytes(size, NOISE_SEED)


@functools.cache
def _quirks() -> tuple[dict, ...]:
    try:
        return tuple(tomlfile.load(QUIRKS_FILE, "quirks").get("quirk", []))
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise LutaoError(f"{QUIRKS_FILE}: {e}") from None


def quirks_for(renderer_name: str, fmt: str, runtime: str | None = None) -> list[dict]:
    """The measured quirks of this renderer (by substring of its name) for a storage format."""
    return [q for q in _quirks() if q["renderer"] in renderer_name and fmt in q["formats"]
            and q.get("runtime", runtime) == runtime]


def _bit_replicate(stored: np.ndarray, fmt: str) -> np.ndarray:
    """UNORM channels widened to 8 bits by repeating their top bits, then read as k / 255."""
    f = lutgen.FORMATS[fmt]
    out = np.empty(stored.shape, dtype=np.float32)
    for c, b in enumerate(f.bits):  # type: ignore[arg-type]
        k = stored[..., c].astype(np.int64)
        wide = k * 255 if b == 1 else (k << (8 - b)) | (k >> (2 * b - 8))
        out[..., c] = wide / 255.0
    return out


def bake(spec: LutSpec, samples: int, noise_size: int = 16) -> np.ndarray:
    """The float LUT as an engine would import it (premultiplied when the spec says so)."""
    lut = lutgen.bake_lut(lutgen.noise_texture(noise_size, NOISE_SEED), shader_kernel(samples), spec.encoding)
    if spec.premultiplied:
        # An engine importing with "alpha is transparency" stores RGB * A.
        lut = lut.copy()
        lut[..., :3] *= np.clip(lut[..., 3:4], 0, 1)
    return lut


def lut_for(spec: LutSpec, samples: int, renderer_name: str, runtime: str, noise_size: int = 16) -> LutData:
    """The LUT a pass uploads, and what its fetches return on this renderer (quirks.toml)."""
    if spec.filter not in LUT_FILTERS:
        raise LutaoError(f"unknown LUT filter {spec.filter!r}; valid: {', '.join(LUT_FILTERS)}")
    fmt = spec.format
    stored = lutgen.to_storage(bake(spec, samples, noise_size), fmt)
    values = lutgen.from_storage(stored, fmt)
    quirks = quirks_for(renderer_name, fmt, runtime)
    if any(q.get("unorm_expand") == "bit_replicate" for q in quirks):
        values = _bit_replicate(stored, fmt)
    table = next((q["srgb_decode"] for q in quirks if "srgb_decode" in q), None)
    if table is not None:
        # The renderer's own sRGB decode, measured code by code (probes.py); alpha stays linear.
        values = values.copy()
        values[..., :3] = probes.load_table(table)[stored[..., :3].astype(np.int64)]
    arith = next((q["filter_arithmetic"] for q in quirks if "filter_arithmetic" in q), "float")
    filt = "linear" if spec.filter in ("linear", "linear_mips") else "nearest"
    mips = spec.filter == "linear_mips"
    levels = None
    if mips:
        if any(q.get("mip_generation") == "fixed8" for q in quirks):
            levels = lutgen.mip_chain_fixed8(values)
        else:
            levels = lutgen.mip_chain(values, lambda v: lutgen.quantize(v, fmt))
    return LutData(stored, LutInput(values, Sampler(filt, "repeat", mips, arith), levels))


def upload(lut: LutData, fmt: str, runtime: str) -> TextureInput:
    """The texture a runtime is given for a LUT; Unsupported where the runtime lacks the format."""
    f = lutgen.FORMATS[fmt]
    s = lut.returned.sampler
    kw = {"filter": s.filter, "mips": s.mips, "wrap": "repeat"}
    if webgpu(runtime) and fmt not in WGPU_FORMATS:
        raise Unsupported(f"WebGPU has no {fmt} texture format (no 4444/5551 formats in the spec)")
    if f.is_float:
        data = lut.stored.astype(f.float_dtype)
        return TextureInput(data, levels=_levels(data, runtime, s.mips), **kw)
    # UNORM: upload 8-bit values that the driver converts back to exactly the stored integers.
    data = np.floor(lut.stored / f.max_values * 255 + 0.5).astype(np.uint8)
    # RGBA4/RGB5_A1 go to GL as sized internal formats, so the driver stores 4/5 bits for real.
    return TextureInput(data, srgb=f.srgb, internal_format=GL_INTERNAL.get(fmt),
                        levels=_levels(data, runtime, s.mips), **kw)


def _levels(data: np.ndarray, runtime: str, mips: bool) -> list[np.ndarray] | None:
    # WebGPU has no mipmap generator: the box-filtered chain, the one the reference model assumes
    # for a renderer without a measured generation quirk.
    return lutgen.mips.upload_levels(data) if mips and webgpu(runtime) else None


def webgpu(runtime: str) -> bool:
    """wgpu-py and the browser's WebGPU share the API's limits (formats, no mipmap generator)."""
    from .. import runtimes
    return runtimes.get(runtime).webgpu_api


def draw_inputs(si: SceneInputs, lut_tex: TextureInput | None = None) -> DrawInputs:
    """The SSAO pass's textures and uniforms, as every runner takes them."""
    tex = {"_CameraDepthNormalsTexture": TextureInput(si.gbuffer.encoded),
           "_NoiseTex": TextureInput(si.noise(), wrap="repeat")}
    if lut_tex is not None:
        tex["_SampleTex"] = lut_tex
    return DrawInputs(si.width, si.height, tex, dict(si.params))
