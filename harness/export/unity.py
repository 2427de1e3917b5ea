"""Unity (built-in render pipeline): ShaderLab around the canonical HLSL, a C# image effect, the baked
LUT with import settings that keep its sign code, and the paper's C# bake (figure 4) as an editor
script. Unity itself is not available here: the shader program is checked with glslang's HLSL front
end under a UnityCG-shaped prelude (tests/unity_prelude/); nothing checks the C# or the import."""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

from ..scenes.export import write_image
from ..toolchain.variants import HLSL_DIR, Variant
from . import bundle, unity_text

HLSL = ("depthnormals.hlsli", "fullscreen.hlsli", "kernels.hlsli", "ssao_common.hlsli", "ssao_lut.hlsl",
        "ssao_reflect.hlsl", "ssao_blur.hlsl", "horizon.hlsli", "hbao.hlsl")


def guid(name: str) -> str:
    """A stable 32-hex-digit asset GUID, so a re-export does not break references in a project."""
    return hashlib.md5(f"lutao:{name}".encode()).hexdigest()


def build(b: bundle.Bundle, v: Variant) -> None:
    shader, _ = bundle.split(b.ssao)
    for f in HLSL:
        b.add(f"Shaders/{f}", (HLSL_DIR / f).read_text())
    b.add("Shaders/LutaoSSAO.shader", unity_text.shader(shader, v))
    b.add("Shaders/LutaoBlur.shader", unity_text.BLUR_SHADER)
    b.add("Shaders/LutaoComposite.shader", unity_text.COMPOSITE_SHADER)
    b.add("Scripts/LutaoSSAO.cs", unity_text.component(shader, v))
    b.add("Editor/LutaoBakeLUT.cs", unity_text.BAKE_SCRIPT)
    bundle.add_lut(b, v.samples, v.noise_size)
    if b.lut is not None:
        image = b.lut["image"]
        b.add(f"Textures/{image}", b.files.pop(image))
        b.files.pop("lut.bin")
        b.add(f"Textures/{image}.meta", unity_text.texture_meta(guid(image), b.lut["format"]))
    b.add("Textures/noise.png", _png(v.noise_bytes()))
    b.add("Textures/noise.png.meta", unity_text.texture_meta(guid("noise.png"), "rgba8"))
    b.add("README.md", unity_text.README.format(ssao=b.ssao))


def _png(pixels) -> bytes:
    """RGB8 pixels (row 0 = bottom, as Unity's GetPixel(x, 0)) as a top-down PNG file."""
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "noise.png"
        write_image(p, pixels, "uint8")
        return p.read_bytes()
