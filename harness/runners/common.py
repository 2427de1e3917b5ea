"""What a runner takes: textures in their storage form, uniform values, a resolution."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..targets import Target
from ..toolchain.reflection import StageReflection, matrix_columns

# Two triangles covering the viewport; corners are what fullscreen.hlsl reads as POSITION.
QUAD = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], dtype=np.float32)


# The texture kinds the runners bind (HLSL's names), and how many images each one's data stacks.
KINDS = ("Texture2D", "TextureCube", "Texture2DArray", "Texture3D")


@dataclass
class TextureInput:
    # (H, W, C) row 0 = bottom; uint8 for UNORM, float16/float32 for float. A TextureCube, a
    # Texture2DArray or a Texture3D stacks its images first, (N, H, W, C): the cube's six faces in
    # +X, -X, +Y, -Y, +Z, -Z order (each face's top row first, as cube maps store them), an array's
    # layers and a volume's slices in order (row 0 = bottom, as a 2D texture's).
    data: np.ndarray
    srgb: bool = False
    filter: str = "nearest"   # nearest | linear
    mips: bool = False
    wrap: str = "clamp"       # clamp | repeat
    internal_format: int | None = None   # GL sized internal format, when it is not implied by data
    # Mip levels to upload (level 0 first) where the runtime has no generator (WebGPU); GL
    # generates its own from level 0 when `mips` is set and this is None.
    levels: list[np.ndarray] | None = None
    kind: str = "Texture2D"


@dataclass
class Attribute:
    """One vertex input of a user's vertex stage and its values (a vertex + fragment pair's draw)."""
    name: str            # the input's name in the target's code (GL binds attributes by name)
    location: int | None  # its location (WGSL, GLSL ES 3.00); None where the language has none
    data: np.ndarray     # (N, width) float32, a triangle list


@dataclass
class DrawInputs:
    width: int
    height: int
    textures: dict[str, TextureInput]
    uniforms: dict[str, float | tuple[float, ...]] = field(default_factory=dict)
    # Separate samplers by name, (filter, wrap), for programs that declare their own (WGSL of a
    # user's shader); lutao's programs sample with each texture's own state.
    samplers: dict[str, tuple[str, str]] = field(default_factory=dict)
    # A vertex + fragment pair's mesh; None: lutao's full-screen quad into its own vertex stage.
    attributes: list[Attribute] | None = None
    # Colour attachments to draw into (a program's SV_Target0..N-1) and the one read back.
    outputs: int = 1
    output: int = 0


@dataclass
class Program:
    target: Target
    vert: StageReflection
    frag: StageReflection
    vert_src: str
    frag_src: str
    # The program's entry of the manifest's `programs` section: what an engine (and the browser
    # runner, which draws through the exported bundles' modules) needs beyond the sources.
    contract: dict | None = None


def uniform_block(refl: StageReflection, values: dict[str, float | tuple[float, ...]]) -> bytes:
    """The uniform block's bytes at the offsets the reflection gives (std140 / WGSL uniform layout)."""
    # Rounded up to 16 bytes: a WGSL uniform struct's size is a multiple of its alignment (at most
    # 16), which can exceed the SPIR-V block's size (vec4 + f32 is 20 bytes there, 32 in WGSL).
    size = -(-(refl.uniform_block_size or 0) // 16) * 16
    buf = np.zeros(max(size, 16) // 4, dtype=np.float32)
    for u in refl.uniforms:
        if u.member not in values:
            continue
        if u.type.startswith(INT_TYPES):
            v = np.atleast_1d(np.asarray(values[u.member], dtype=np.int32)).view(np.float32)
        else:
            v = np.atleast_1d(np.asarray(values[u.member], dtype=np.float32))
        if u.matrix_order:
            # A matrix: each uploaded column a matrix_stride apart (16: a vec3 column is padded).
            for i, col in enumerate(matrix_columns(u.type, u.matrix_order, list(v))):
                at = (u.offset + i * (u.matrix_stride or 16)) // 4
                buf[at: at + len(col)] = col
            continue
        if u.count:
            # An array: element i at offset + i * stride (16 in every HLSL cbuffer and in WGSL).
            per = len(v) // u.count
            for i in range(u.count):
                at = (u.offset + i * (u.stride or 16)) // 4
                buf[at: at + per] = v[i * per:(i + 1) * per]
            continue
        buf[u.offset // 4: u.offset // 4 + len(v)] = v
    return buf.tobytes()


# Uniform types whose buffer bytes are 32-bit integers (GLSL and WGSL spellings).
INT_TYPES = ("int", "uint", "ivec", "uvec", "i32", "u32", "vec2<i32>", "vec3<i32>", "vec4<i32>", "vec2<u32>",
             "vec3<u32>", "vec4<u32>", "vec2i", "vec3i", "vec4i", "vec2u", "vec3u", "vec4u", "bool")
