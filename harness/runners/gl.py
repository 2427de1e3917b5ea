"""moderngl over EGL (Mesa llvmpipe here, any EGL GPU elsewhere), offscreen."""

from __future__ import annotations

import functools
import os

import numpy as np

from ..errors import CompileError, LutaoError, RendererUnavailable
from ..toolchain.reflection import matrix_columns
from .common import INT_TYPES, KINDS, QUAD, DrawInputs, Program, TextureInput, uniform_block

GL_SRGB8_ALPHA8 = 0x8C43


@functools.cache
def context():
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    try:
        import moderngl
        return moderngl.create_standalone_context(backend="egl")
    except Exception as e:  # moderngl raises plain Exception when EGL cannot start
        raise RendererUnavailable(f"cannot create an EGL OpenGL context ({e}); install Mesa's EGL with "
                         "`apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri`") from None


def renderer_string() -> str:
    ctx = context()
    return f"{ctx.info['GL_RENDERER']} ({ctx.info['GL_VERSION']})"


def _texture(ctx, t: TextureInput):
    import moderngl
    dtype = {np.dtype(np.uint8): "f1", np.dtype(np.float16): "f2", np.dtype(np.float32): "f4"}[t.data.dtype]
    kw = {"internal_format": GL_SRGB8_ALPHA8} if t.srgb else {}
    if t.internal_format is not None:
        kw = {"internal_format": t.internal_format}
    data = np.ascontiguousarray(t.data).tobytes()
    if t.kind == "Texture2D":
        h, w, c = t.data.shape
        tex = ctx.texture((w, h), c, data, dtype=dtype, alignment=1, **kw)
    else:
        n, h, w, c = t.data.shape
        # moderngl takes a cube's faces in +X, -X, +Y, -Y, +Z, -Z order, as TextureInput stacks them.
        make = {"TextureCube": lambda: ctx.texture_cube((w, h), c, data, dtype=dtype, alignment=1, **kw),
                "Texture2DArray": lambda: ctx.texture_array((w, h, n), c, data, dtype=dtype, alignment=1, **kw),
                "Texture3D": lambda: ctx.texture3d((w, h, n), c, data, dtype=dtype, alignment=1, **kw)}
        if t.kind not in make:
            raise LutaoError(f"the GL runner binds {', '.join(KINDS)}; not a {t.kind}")
        tex = make[t.kind]()
    mag = moderngl.LINEAR if t.filter == "linear" else moderngl.NEAREST
    if t.mips:
        tex.build_mipmaps()
        mn = moderngl.LINEAR_MIPMAP_LINEAR if t.filter == "linear" else moderngl.NEAREST_MIPMAP_NEAREST
    else:
        mn = mag
    tex.filter = (mn, mag)
    if t.kind != "TextureCube":       # a cube's lookups never leave it: no wrap to set
        tex.repeat_x = tex.repeat_y = t.wrap == "repeat"
    if t.kind == "Texture3D":
        tex.repeat_z = t.wrap == "repeat"
    return tex


class GLRun:
    """One program bound to one set of inputs; draw() may be repeated (bench)."""

    def __init__(self, program: Program, inputs: DrawInputs):
        ctx = self.ctx = context()
        import moderngl
        try:
            self.prog = ctx.program(vertex_shader=program.vert_src, fragment_shader=program.frag_src)
        except moderngl.Error as e:
            raise CompileError(f"{program.frag.file}: the GL driver rejected the program: {e}") from None
        self.mesh = inputs.attributes is not None
        if inputs.attributes is None:
            self.vbos = [ctx.buffer(QUAD.tobytes())]
            self.vao = ctx.vertex_array(self.prog, [(self.vbos[0], "2f", program.vert.inputs[0].name)])
        else:
            # A pair's own vertex stage: each input it has (the driver drops unread ones) from the mesh.
            used = [a for a in inputs.attributes if a.name in self.prog]
            self.vbos = [ctx.buffer(np.ascontiguousarray(a.data, dtype=np.float32).tobytes()) for a in used]
            self.vao = ctx.vertex_array(self.prog, [(b, f"{a.data.shape[1]}f", a.name)
                                                    for b, a in zip(self.vbos, used, strict=True)])
        self.textures = []
        for t in program.frag.textures:
            if t.hlsl_name not in inputs.textures:
                raise LutaoError(f"{program.frag.file}: no input for texture {t.hlsl_name}")
            tex = _texture(ctx, inputs.textures[t.hlsl_name])
            tex.use(location=t.unit)
            if t.name in self.prog:
                self.prog[t.name].value = t.unit
            self.textures.append((tex, t.unit))
        self.ubos = []
        if program.target.uniforms == "block" and program.frag.uniform_block:
            # One block per stage (naga names them per stage), each at its own binding point.
            for point, stage in enumerate((program.frag, program.vert)):
                if stage.uniform_block and stage.uniform_block in self.prog:
                    ubo = ctx.buffer(uniform_block(stage, inputs.uniforms))
                    self.prog[stage.uniform_block].binding = point
                    ubo.bind_to_uniform_block(point)
                    self.ubos.append((ubo, point))
        else:
            # GL links both stages' uniforms into one program: each name is set once.
            seen = {u.name for u in program.frag.uniforms}
            for u in [*program.frag.uniforms, *(v for v in program.vert.uniforms if v.name not in seen)]:
                if u.member in inputs.uniforms and u.name in self.prog:
                    gu = self.prog[u.name]
                    if u.matrix_order:
                        gu.value = tuple(x for col in matrix_columns(u.type, u.matrix_order,
                                                                     list(inputs.uniforms[u.member])) for x in col)
                    elif u.count:
                        # An array, element after element; the driver may keep fewer than declared
                        # (those past the last one the program reads are not active).
                        dt = "i4" if u.type.startswith(INT_TYPES) else "f4"
                        data = np.asarray(inputs.uniforms[u.member], dtype=dt)
                        gu.write(data[: gu.array_length * gu.dimension].tobytes())
                    else:
                        gu.value = inputs.uniforms[u.member]
        self.fbo = ctx.framebuffer(color_attachments=[ctx.texture((inputs.width, inputs.height), 4, dtype="f4")
                                                      for _ in range(inputs.outputs)])
        self.output = inputs.output
        self.size = (inputs.width, inputs.height)

    def draw(self) -> None:
        self.fbo.use()
        self.ctx.viewport = (0, 0, *self.size)
        if self.mesh:
            # A mesh need not cover every pixel: those it leaves read (0, 0, 0, 0), as on wgpu.
            self.fbo.clear(0.0, 0.0, 0.0, 0.0)
        for tex, unit in self.textures:
            tex.use(location=unit)
        for ubo, point in self.ubos:
            ubo.bind_to_uniform_block(point)
        self.vao.render()

    def finish(self) -> None:
        self.ctx.finish()

    def timed_draw(self) -> tuple[float, float | None]:
        """Wall-clock ms around draw + finish, and the GL timer query's ms for the same draw."""
        import time
        q = self.ctx.query(time=True)
        t0 = time.perf_counter()
        with q:
            self.draw()
        self.ctx.finish()
        wall = (time.perf_counter() - t0) * 1000.0
        return wall, q.elapsed / 1e6

    def read(self) -> np.ndarray:
        data = self.fbo.read(components=4, dtype="f4", attachment=self.output)
        return np.frombuffer(data, dtype=np.float32).reshape(self.size[1], self.size[0], 4).copy()

    def release(self) -> None:
        for obj in (self.vao, *self.vbos, self.prog, *self.fbo.color_attachments, self.fbo, *(t for t, _ in self.textures),
                    *(u for u, _ in self.ubos)):
            obj.release()


def render(program: Program, inputs: DrawInputs) -> np.ndarray:
    run = GLRun(program, inputs)
    try:
        run.draw()
        return run.read()
    finally:
        run.release()


Run = GLRun
