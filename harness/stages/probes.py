"""Probes: small draws that measure what a renderer's texture unit returns, where it departs from
the spec's formulas. Their results are committed as data beside quirks.toml, and a test re-measures
them on the renderer they were taken from, so a driver update that changes them is seen.

    .venv/bin/python -m harness.stages.probes      # re-measure on this machine's GL renderer
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..files import atomic_write

HERE = Path(__file__).parent
SRGB8_FILE = HERE / "srgb8_mesa.json"
GL_SRGB8_ALPHA8 = 0x8C43
PROBE_FRAG = """#version 330
uniform sampler2D t;
out vec4 c;
void main() { c = texelFetch(t, ivec2(int(gl_FragCoord.x), 0), 0); }
"""


def srgb8_decode_gl() -> np.ndarray:
    """What a texelFetch of each of the 256 sRGB8 codes returns on this GL renderer: float32 (256,)."""
    import moderngl

    from ..runners import gl
    ctx = gl.context()
    data = np.zeros((1, 256, 4), np.uint8)
    data[0, :, :3] = np.arange(256)[:, None]
    data[0, :, 3] = 255
    tex = ctx.texture((256, 1), 4, data.tobytes(), internal_format=GL_SRGB8_ALPHA8)
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    prog = ctx.program(vertex_shader="#version 330\nin vec2 p; void main() { gl_Position = vec4(p, 0.0, 1.0); }",
                       fragment_shader=PROBE_FRAG)
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((256, 1), 4, dtype="f4")])
    vbo = ctx.buffer(np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], np.float32).tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
    try:
        fbo.use()
        ctx.viewport = (0, 0, 256, 1)
        tex.use(0)
        prog["t"].value = 0
        vao.render()
        return np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(256, 4)[:, 0].copy()
    finally:
        for o in (vao, vbo, fbo, prog, tex):
            o.release()


def load_table(name: str) -> np.ndarray:
    """A committed probe table: float32 (256,)."""
    d = json.loads((HERE / name).read_text())
    return np.array([float.fromhex(h) for h in d["table"]], dtype=np.float32)


def main() -> int:
    from ..runners import gl
    table = srgb8_decode_gl()
    atomic_write(SRGB8_FILE, json.dumps({"renderer": gl.renderer_string(), "probe": "texelFetch of sRGB8 codes 0..255",
                                      "table": [float(v).hex() for v in table]}, indent=1) + "\n")
    print(f"{SRGB8_FILE}: measured on {gl.renderer_string()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
