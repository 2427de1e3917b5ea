"""wgpu-py over Vulkan (Mesa lavapipe here), offscreen, for the committed WGSL."""

from __future__ import annotations

import functools
import os

import numpy as np

from ..errors import CompileError, LutaoError, RendererUnavailable
from .common import QUAD, DrawInputs, Program, TextureInput, uniform_block

FORMATS = {(np.dtype(np.uint8), False): "rgba8unorm", (np.dtype(np.uint8), True): "rgba8unorm-srgb",
           (np.dtype(np.float16), False): "rgba16float", (np.dtype(np.float32), False): "rgba32float"}


@functools.cache
def device():
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    # Only Vulkan: wgpu-native's GL back end would make its own EGL context current under moderngl's.
    os.environ.setdefault("WGPU_BACKEND_TYPE", "Vulkan")
    try:
        import wgpu
        # wgpu installs its own logger class on import; only after that may its level change.
        wgpu.logger.setLevel("ERROR")
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    except Exception as e:
        raise RendererUnavailable(f"no Vulkan adapter for wgpu ({type(e).__name__}: {e}); install lavapipe "
                                  "with `apt-get install mesa-vulkan-drivers libvulkan1`") from None
    wanted = [f for f in ("float32-filterable", "shader-f16", "timestamp-query") if f in adapter.features]
    return adapter, adapter.request_device_sync(required_features=wanted)


def renderer_string() -> str:
    adapter, _ = device()
    i = adapter.info
    return f"{i['device']} ({i['backend_type']}, {i.get('description', '')})".strip()


def gpu_reason(e: Exception) -> str:
    """wgpu's validation error as one line: its causes, not the bare 'Validation Error'."""
    lines = [ln.strip() for ln in str(e).splitlines()
             if ln.strip() and ln.strip() not in ("Validation Error", "Caused by:") and not ln.strip().startswith("In wgpu")]
    return "; ".join(lines[:4])[:500] or str(e).splitlines()[0]


def _rgba(data: np.ndarray) -> np.ndarray:
    if data.shape[-1] == 4:
        return data
    pad = np.ones((*data.shape[:-1], 4 - data.shape[-1]), dtype=data.dtype)
    if data.dtype == np.uint8:
        pad *= 255
    return np.concatenate([data, pad], axis=-1)


class WgpuRun:
    def __init__(self, program: Program, inputs: DrawInputs):
        import wgpu
        self.wgpu = wgpu
        _adapter, dev = self.adapter, self.dev = device()
        try:
            vs = dev.create_shader_module(code=program.vert_src)
            fs = dev.create_shader_module(code=program.frag_src)
        except wgpu.GPUError as e:
            raise CompileError(f"{program.frag.file}: wgpu rejected the shader: {e}") from None
        self.size = (inputs.width, inputs.height)
        # One attachment per colour output (SV_Target0..N-1); the one asked for is read back.
        self.targets = [dev.create_texture(size=(*self.size, 1), format="rgba32float",
                                           usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
                        for _ in range(inputs.outputs)]
        self.target = self.targets[inputs.output]
        layouts = self._vertex_buffers(program, inputs)
        # A program that writes SV_Depth (WGSL frag_depth) is a pipeline only with a depth attachment;
        # its depth is not judged (the colour is), so it is written and dropped.
        from ..toolchain.reflect_text import writes_depth
        self.depth = (dev.create_texture(size=(*self.size, 1), format="depth32float",
                                         usage=wgpu.TextureUsage.RENDER_ATTACHMENT)
                      if writes_depth(program.frag_src) else None)
        depth_state = ({"format": "depth32float", "depth_write_enabled": True, "depth_compare": "always"}
                       if self.depth is not None else None)
        try:
            self.pipeline = dev.create_render_pipeline(depth_stencil=depth_state,
                layout="auto",
                vertex={"module": vs, "entry_point": program.vert.meta.get("entry", "main"), "buffers": layouts},
                fragment={"module": fs, "entry_point": program.frag.meta.get("entry", "main"),
                          "targets": [{"format": "rgba32float"}] * len(self.targets)},
                primitive={"topology": "triangle-list"})
        except wgpu.GPUError as e:
            # A pair whose stages do not fit (a varying the vertex stage does not write): the
            # program's own failure, said as wgpu says it.
            raise CompileError(f"{program.frag.file}: wgpu makes no pipeline of its stages: {gpu_reason(e)}") from None
        entries = self._entries(program, inputs)
        self.bind_group = dev.create_bind_group(layout=self.pipeline.get_bind_group_layout(0), entries=entries)

    def _vertex_buffers(self, program: Program, inputs: DrawInputs) -> list[dict]:
        """The vertex buffers (self.vbos, self.count) and their layouts: lutao's quad into its own
        vertex stage, or a pair's mesh, one buffer per input at the location the stage declares."""
        wgpu, dev = self.wgpu, self.dev
        if inputs.attributes is None:
            self.vbos = [dev.create_buffer_with_data(data=QUAD.tobytes(), usage=wgpu.BufferUsage.VERTEX)]
            self.count = 6
            return [{"array_stride": 8, "attributes": [
                {"format": "float32x2", "offset": 0, "shader_location": program.vert.inputs[0].location}]}]
        fmt = {1: "float32", 2: "float32x2", 3: "float32x3", 4: "float32x4"}
        self.vbos = [dev.create_buffer_with_data(data=np.ascontiguousarray(a.data, dtype=np.float32).tobytes(),
                                                 usage=wgpu.BufferUsage.VERTEX) for a in inputs.attributes]
        self.count = len(inputs.attributes[0].data) if inputs.attributes else 0
        return [{"array_stride": 4 * a.data.shape[1], "attributes": [
            {"format": fmt[a.data.shape[1]], "offset": 0, "shader_location": a.location}]} for a in inputs.attributes]

    def _entries(self, program: Program, inputs: DrawInputs) -> list[dict]:
        """Bind group 0: each texture and its sampler, the program's own samplers, the uniform buffers."""
        wgpu, dev = self.wgpu, self.dev
        entries = []
        for t in program.frag.textures:
            if t.hlsl_name not in inputs.textures:
                raise LutaoError(f"{program.frag.file}: no input for texture {t.hlsl_name}")
            ti = inputs.textures[t.hlsl_name]
            view = self._texture(ti)
            mip = "linear" if ti.filter == "linear" else "nearest"
            addr = "repeat" if ti.wrap == "repeat" else "clamp-to-edge"
            sampler = dev.create_sampler(mag_filter=mip, min_filter=mip, mipmap_filter=mip,
                                         address_mode_u=addr, address_mode_v=addr, address_mode_w=addr,
                                         lod_max_clamp=32.0 if ti.mips else 0.0)
            entries.append({"binding": t.unit, "resource": view})
            if t.sampler_binding is not None:
                entries.append({"binding": t.sampler_binding, "resource": sampler})
        # A program's own separate samplers (a user's WGSL), each with the state the run gives it.
        for name, binding in dict(program.frag.meta.get("samplers", {})).items():
            filt, wrap = inputs.samplers.get(name, ("linear", "clamp"))
            addr = "repeat" if wrap == "repeat" else "clamp-to-edge"
            entries.append({"binding": binding, "resource": dev.create_sampler(
                mag_filter=filt, min_filter=filt, mipmap_filter=filt, address_mode_u=addr, address_mode_v=addr, address_mode_w=addr)})
        # Each stage's uniform buffer; one binding both stages declare (HLSL's $Globals) is one
        # buffer, written by the fragment stage's layout (the same struct in both).
        for stage in (program.frag, program.vert):
            if stage.uniform_block is None or any(e["binding"] == stage.uniform_block_binding for e in entries):
                continue
            ubo = dev.create_buffer_with_data(data=uniform_block(stage, inputs.uniforms),
                                              usage=wgpu.BufferUsage.UNIFORM)
            entries.append({"binding": stage.uniform_block_binding,
                            "resource": {"buffer": ubo, "offset": 0, "size": ubo.size}})
        return entries

    def _texture(self, ti: TextureInput):
        wgpu = self.wgpu
        data = _rgba(ti.data)
        key = (data.dtype, ti.srgb)
        if key not in FORMATS:
            raise LutaoError(f"texture of {data.dtype} (sRGB={ti.srgb}) has no WebGPU format")
        if ti.mips and ti.levels is None:
            raise LutaoError("WebGPU has no mipmap generator: a mipmapped texture needs its levels in TextureInput.levels")
        if ti.kind != "Texture2D":
            return self._layered(ti, data, FORMATS[key])
        levels = [_rgba(lv) for lv in ti.levels] if ti.mips and ti.levels else [data]
        h, w, _ = data.shape
        tex = self.dev.create_texture(size=(w, h, 1), format=FORMATS[key], mip_level_count=len(levels),
                                      usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        for lvl, a in enumerate(levels):
            a = np.ascontiguousarray(a)
            self.dev.queue.write_texture({"texture": tex, "mip_level": lvl}, a.tobytes(),
                                         {"bytes_per_row": a.shape[1] * a.itemsize * 4, "rows_per_image": a.shape[0]},
                                         (a.shape[1], a.shape[0], 1))
        return tex.create_view()

    def _layered(self, ti: TextureInput, data: np.ndarray, fmt: str):
        """A cube (six array layers, viewed as a cube: WebGPU's face order is GL's), an array or a
        volume, from the (N, H, W, 4) stack TextureInput holds."""
        wgpu = self.wgpu
        views = {"TextureCube": ("2d", "cube"), "Texture2DArray": ("2d", "2d-array"), "Texture3D": ("3d", "3d")}
        if ti.kind not in views:
            raise LutaoError(f"the wgpu runner binds Texture2D, {', '.join(views)}; not a {ti.kind}")
        if ti.mips:
            raise LutaoError(f"a mipmapped {ti.kind} is not drawn yet; give it one level")
        dim, view = views[ti.kind]
        n, h, w, _ = data.shape
        a = np.ascontiguousarray(data)
        tex = self.dev.create_texture(size=(w, h, n), format=fmt, dimension=dim,
                                      usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        self.dev.queue.write_texture({"texture": tex}, a.tobytes(),
                                     {"bytes_per_row": w * a.itemsize * 4, "rows_per_image": h}, (w, h, n))
        return tex.create_view(dimension=view)

    def draw(self, timestamps: bool = False) -> None:
        enc = self.dev.create_command_encoder()
        kw: dict = {}
        if self.depth is not None:
            kw["depth_stencil_attachment"] = {"view": self.depth.create_view(), "depth_load_op": "clear",
                                              "depth_store_op": "discard", "depth_clear_value": 1.0}
        if timestamps:
            kw["timestamp_writes"] = {"query_set": self._qs, "beginning_of_pass_write_index": 0,
                                      "end_of_pass_write_index": 1}
        rp = enc.begin_render_pass(color_attachments=[{"view": t.create_view(), "load_op": "clear", "store_op": "store",
                                                       "clear_value": (0, 0, 0, 0)} for t in self.targets], **kw)
        rp.set_pipeline(self.pipeline)
        rp.set_bind_group(0, self.bind_group)
        for slot, vbo in enumerate(self.vbos):
            rp.set_vertex_buffer(slot, vbo)
        rp.draw(self.count)
        rp.end()
        if timestamps:
            enc.resolve_query_set(self._qs, 0, 2, self._qbuf, 0)
        self.dev.queue.submit([enc.finish()])

    def timed_draw(self) -> tuple[float, float | None]:
        """Wall-clock ms around draw + finish, and the render pass's GPU timestamps in ms."""
        import time
        has_ts = "timestamp-query" in self.dev.features
        if has_ts and not hasattr(self, "_qs"):
            self._qs = self.dev.create_query_set(type="timestamp", count=2)
            self._qbuf = self.dev.create_buffer(size=16, usage=self.wgpu.BufferUsage.QUERY_RESOLVE
                                                | self.wgpu.BufferUsage.COPY_SRC)
        t0 = time.perf_counter()
        self.draw(timestamps=has_ts)
        self.finish()
        wall = (time.perf_counter() - t0) * 1000.0
        if not has_ts:
            return wall, None
        ts = np.frombuffer(self.dev.queue.read_buffer(self._qbuf), dtype=np.uint64)
        # wgpu reports timestamps in nanoseconds on Vulkan (lavapipe's timestampPeriod is 1).
        return wall, float(ts[1] - ts[0]) / 1e6

    def finish(self) -> None:
        # Reading one texel back waits for all submitted work, the only portable "finish".
        self.dev.queue.read_texture({"texture": self.target, "origin": (0, 0, 0)},
                                    {"bytes_per_row": 256, "rows_per_image": 1}, (1, 1, 1))

    def read(self) -> np.ndarray:
        w, h = self.size
        data = self.dev.queue.read_texture({"texture": self.target}, {"bytes_per_row": w * 16, "rows_per_image": h},
                                           (w, h, 1))
        # No flip: glslang keeps HLSL's y-up clip space in SPIR-V, and naga's SPIR-V reader turns
        # it into WebGPU's, so framebuffer row 0 is scrPos.y = 0, the texture's row 0 -- as in GL.
        return np.frombuffer(data, dtype=np.float32).reshape(h, w, 4).copy()

    def release(self) -> None:
        for t in self.targets:
            t.destroy()


def render(program: Program, inputs: DrawInputs) -> np.ndarray:
    run = WgpuRun(program, inputs)
    try:
        run.draw()
        return run.read()
    finally:
        run.release()


Run = WgpuRun
