// lutao-webgpu.js -- lutao's AO in WebGPU (WGSL). No dependencies.
//
// The effect, from your depth texture to your frame (lutao-effect.js plans the passes):
//
//   const ao = await createLutaoAO(device, { width, height, format: canvasFormat, radius: 0.5 });
//   ao.render(depthTexture, { near, far, fovY }, { color: colorTexture, target: canvasTexture });
//
// Textures are taken in WebGPU's own row order (top row first) and the frame is written in it: the
// flipped encode and composite passes turn lutao's bottom-up order around (contract.json `effect`).
//
// One program alone: `program` is its entry of the manifest's `programs` section (wgsl/manifest.json,
// or contract.json in a bundle).
//
//   const pass = createPass(device, program, {vertex, fragment}, {format: 'rgba8unorm'});
//   pass.upload('_SampleTex', {width, height, data});     // or pass.bind('_SampleTex', yourTextureView)
//   pass.setUniforms(uniformsFromCamera({near, far, fovY, radius, width, height}, program));
//   pass.encode(commandEncoder, targetView);               // AO in R, 1 = unoccluded
//
// Rows: row 0 of uploaded data is the bottom of the image, as in GL (the WGSL was translated so);
// never flip it for WebGPU. Textures are data, not colour: no sRGB formats, no mipmaps.

import { loadBundle, packUniformBlock } from './lutao-bundle.js';
import * as effect from './lutao-effect.js';

export { uniformsFromCamera } from './lutao-uniforms.js';
export { OUTPUT } from './lutao-effect.js';

const FORMATS = {
  rgba8: { format: 'rgba8unorm', bytes: 4, channels: 4 },
  rgb8: { format: 'rgba8unorm', bytes: 4, channels: 3 },     // WebGPU has no 3-channel format
  rgba16f: { format: 'rgba16float', bytes: 8, channels: 4 },
  rgba32f: { format: 'rgba32float', bytes: 16, channels: 4 },
  r32f: { format: 'r32float', bytes: 4, channels: 1 },
};

function rgbToRgba(data, n) {
  const out = new Uint8Array(n * 4);
  for (let i = 0; i < n; i++) {
    out[4 * i] = data[3 * i];
    out[4 * i + 1] = data[3 * i + 1];
    out[4 * i + 2] = data[3 * i + 2];
    out[4 * i + 3] = 255;
  }
  return out;
}

// Integer uniforms (a user's `int` constant) are written as 32-bit integers, not floats.

// A program that writes depth (HLSL SV_Depth; the contract's `draw.depth`) is a pipeline only with a
// depth attachment: encode(encoder, target, depthView) takes a view of a depth texture of the
// target's size and format (`depthFormat`, default the contract's), or, given the target texture
// itself rather than a view of it, makes one of its own.
export function createPass(device, program, sources, { format = 'rgba8unorm', unfilterable = [], depthFormat = null } = {}) {
  const vs = device.createShaderModule({ code: sources.vertex, label: program.stages.vertex.file });
  const fs = device.createShaderModule({ code: sources.fragment, label: program.stages.fragment.file });
  // The bind group layout from the contract, not 'auto': a slot the contract stores unfilterable
  // (r32float depth) needs a non-filtering sampler, which 'auto' never infers.
  const entries = [];
  // `unfilterable` names slots the caller fills with 32-bit float (or depth) textures, always read NEAREST.
  const isUnfilterable = (t) => t.storage.webgpu?.sample_type === 'unfilterable-float' || unfilterable.includes(t.hlsl_name);
  for (const t of program.textures) {
    const u = isUnfilterable(t);
    entries.push({ binding: t.texture_binding, visibility: GPUShaderStage.FRAGMENT,
                   texture: { sampleType: u ? 'unfilterable-float' : 'float' } });
    if (t.sampler_binding != null) {
      entries.push({ binding: t.sampler_binding, visibility: GPUShaderStage.FRAGMENT,
                     sampler: { type: u ? 'non-filtering' : 'filtering' } });
    }
  }
  // Samplers a program declares on their own (a user's HLSL SamplerState, shared by textures):
  // each at its binding with the state the contract gives it.
  const ownSamplers = program.samplers ?? [];
  for (const s of ownSamplers) {
    entries.push({ binding: s.binding, visibility: GPUShaderStage.FRAGMENT, sampler: { type: 'filtering' } });
  }
  if (program.uniforms.members.length) {
    entries.push({ binding: program.uniforms.binding, visibility: GPUShaderStage.FRAGMENT, buffer: { type: 'uniform' } });
  }
  const layout = device.createPipelineLayout({ bindGroupLayouts: [device.createBindGroupLayout({ entries })] });
  const depth = program.draw.depth ? { ...program.draw.depth, format: depthFormat || program.draw.depth.format } : null;
  const pipeline = device.createRenderPipeline({
    layout,
    vertex: {
      module: vs, entryPoint: program.stages.vertex.entry_point,
      buffers: [{ arrayStride: 8, attributes: [{ format: program.draw.attribute_format, offset: 0,
                                                 shaderLocation: program.draw.attribute.location }] }],
    },
    fragment: { module: fs, entryPoint: program.stages.fragment.entry_point, targets: [{ format }] },
    primitive: { topology: program.draw.primitive },
    ...(depth ? { depthStencil: { format: depth.format, depthWriteEnabled: true, depthCompare: depth.compare } } : {}),
  });
  const vbo = device.createBuffer({ size: program.draw.vertices.length * 4, usage: GPUBufferUsage.VERTEX | GPUBufferUsage.COPY_DST });
  device.queue.writeBuffer(vbo, 0, new Float32Array(program.draw.vertices));
  const u = program.uniforms;
  const ubo = u.members.length
    ? device.createBuffer({ size: Math.max(16, Math.ceil(u.size / 16) * 16), usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST })
    : null;
  const slots = Object.fromEntries(program.textures.map((t) => [t.hlsl_name, t]));
  const views = {};
  const owned = [];
  let ownDepth = null;     // the depth texture encode() made, at the size of the last target

  function depthAttachment(target, given) {
    if (!depth) return {};
    let view = given;
    if (!view) {
      const t = target;     // a GPUTexture has its size; a view does not
      if (typeof t.createView !== 'function') {
        throw new Error(`lutao: ${program.stages.fragment.file} writes depth (SV_Depth): give encode(encoder, target, depthView) `
                        + `a ${depth.format} view of the target's size, or the target texture instead of a view`);
      }
      if (!ownDepth || ownDepth.width !== t.width || ownDepth.height !== t.height) {
        if (ownDepth) ownDepth.destroy();
        ownDepth = device.createTexture({ size: [t.width, t.height], format: depth.format, usage: GPUTextureUsage.RENDER_ATTACHMENT });
      }
      view = ownDepth.createView();
    }
    const stencil = depth.format.includes('stencil') ? { stencilLoadOp: 'clear', stencilStoreOp: 'discard' } : {};
    // Your own depth view keeps what the program wrote; lutao's own is only there to make the pipeline draw.
    return { depthStencilAttachment: { view, depthClearValue: 1, depthLoadOp: 'clear', depthStoreOp: given ? 'store' : 'discard',
                                       ...stencil } };
  }
  const values = {};
  let bindGroup = null;

  function slotOf(name) {
    const s = slots[name];
    if (!s) throw new Error(`lutao: ${program.stages.fragment.file} has no texture ${name}; it reads ${Object.keys(slots).join(', ')}`);
    return s;
  }

  function sampler(slot, over) {
    const s = { ...slot.sampler, ...(over || {}) };
    const f = s.filter === 'linear' ? 'linear' : 'nearest';
    const w = s.wrap === 'repeat' ? 'repeat' : 'clamp-to-edge';
    return device.createSampler({ magFilter: f, minFilter: f, mipmapFilter: 'nearest', addressModeU: w, addressModeV: w,
                                  lodMaxClamp: 0 });
  }

  return {
    pipeline,
    contract: program,
    upload(name, image, fmt = null, over = null) {
      const slot = slotOf(name);
      const f = FORMATS[fmt || slot.storage.format];
      if (!f) throw new Error(`lutao: ${name}: no WebGPU storage for ${fmt || slot.storage.format}`);
      const tex = device.createTexture({ size: [image.width, image.height], format: f.format,
                                         usage: GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST });
      const data = f.channels === 3 ? rgbToRgba(image.data, image.width * image.height) : image.data;
      device.queue.writeTexture({ texture: tex }, data, { bytesPerRow: image.width * f.bytes, rowsPerImage: image.height },
                                [image.width, image.height]);
      owned.push(tex);
      views[name] = { view: tex.createView(), sampler: sampler(slot, over) };
      bindGroup = null;
      return tex;
    },
    bind(name, view, over = null) {
      const old = views[name];
      if (old && old.view === view && !over && !old.over) return;     // the same frame after frame
      views[name] = { view, over, sampler: old && !over && !old.over ? old.sampler : sampler(slotOf(name), over) };
      bindGroup = null;
    },
    setUniforms(v) {
      Object.assign(values, v);
    },
    // `target`: a view of the frame to write (or the texture itself).
    encode(encoder, target, depthView = null) {
      const targetView = viewOf(target);
      if (ubo) {
        device.queue.writeBuffer(ubo, 0, packUniformBlock(u.members, values, ubo.size));
      }
      if (!bindGroup) {
        const entries = [];
        for (const t of program.textures) {
          const b = views[t.hlsl_name];
          if (!b) throw new Error(`lutao: no texture given for ${t.hlsl_name} (${t.image})`);
          entries.push({ binding: t.texture_binding, resource: b.view });
          if (t.sampler_binding != null) entries.push({ binding: t.sampler_binding, resource: b.sampler });
        }
        for (const s of ownSamplers) entries.push({ binding: s.binding, resource: sampler({ sampler: s }, null) });
        if (ubo) entries.push({ binding: u.binding, resource: { buffer: ubo } });
        bindGroup = device.createBindGroup({ layout: pipeline.getBindGroupLayout(0), entries });
      }
      const pass = encoder.beginRenderPass({ colorAttachments: [{ view: targetView, loadOp: 'clear', storeOp: 'store',
                                                                 clearValue: [0, 0, 0, 0] }],
                                             ...depthAttachment(target, depthView) });
      pass.setPipeline(pipeline);
      pass.setBindGroup(0, bindGroup);
      pass.setVertexBuffer(0, vbo);
      pass.draw(program.draw.vertex_count);
      pass.end();
    },
    dispose() {
      for (const t of owned) t.destroy();
      vbo.destroy();
      if (ubo) ubo.destroy();
      if (ownDepth) ownDepth.destroy();
    },
  };
}


// ---- the AO effect -----------------------------------------------------------------------------

const viewOf = (t) => (t && typeof t.createView === 'function' ? t.createView() : t);

// The AO effect in one object. `options`: width, height (the frame), `format` (the target's format:
// the canvas's navigator.gpu.getPreferredCanvasFormat(); default rgba8unorm), the parameters of
// lutao-effect.js, `bundle` (a loadBundle() result; default: the bundle this module is in) and
// `program` (shader[.variant]; default: the bundle's own).
export async function createLutaoAO(device, options = {}) {
  const { width, height, format = 'rgba8unorm', bundle = null, program = null, ...given } = options;
  if (!(width >= 1 && height >= 1)) throw new Error(`lutao: createLutaoAO needs width and height >= 1, got ${width}x${height}`);
  // The depth buffer's conventions (reversedZ -- WebGPU's common set-up --, logarithmic,
  // orthographic): refused here if lutao cannot handle them.
  const { conventions, rest } = effect.conventions(given, { api: 'webgpu' });
  let used = { ...conventions };       // what the last frame rendered with
  const b = bundle ?? await loadBundle(new URL('./', import.meta.url));
  const params = { ...effect.defaults(b.contract), ...effect.checkParameters(rest, b.contract) };
  // WebGPU's textures are top row first: the flipped encode and composite (lutao's passes between
  // them keep row 0 at the bottom, as on every API).
  const progs = effect.programs({ ...b.contract, ssao: program ?? b.contract.ssao }, { flipped: true });
  effect.checkProgram(conventions, b.program(progs.ssao, 'wgsl').contract);
  const AO_FORMAT = 'rgba32float';          // exact, renderable; read NEAREST (unfilterable)
  // The G-buffer in float too: the DepthNormals encoding decodes to float32 precision there, so
  // depth keeps its precision at far/near = 10^5 (an RGBA8 G-buffer steps by far/65536).
  const GBUFFER_FORMAT = 'rgba32float';
  const passes = {};
  const passFor = (name, outFormat) => {
    const key = `${name}@${outFormat}`;
    if (!passes[key]) {
      const p = b.program(name, 'wgsl');
      passes[key] = createPass(device, p.contract, p.sources, { format: outFormat,
                                                                unfilterable: ['_AOTex', '_DepthTex', '_CameraDepthNormalsTexture'] });
      if (p.contract.textures.some((t) => t.hlsl_name === '_SampleTex')) passes[key].upload('_SampleTex', b.lut);
      if (p.contract.textures.some((t) => t.hlsl_name === '_NoiseTex')) passes[key].upload('_NoiseTex', b.noise);
    }
    return passes[key];
  };
  let size = { width, height };
  let targets = {};
  const usage = GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_SRC;
  const targetFor = (name, w, h) => {
    const t = targets[name];
    if (t && t.width === w && t.height === h) return t;
    if (t) t.texture.destroy();
    const fmt = name === 'gbuffer' ? GBUFFER_FORMAT : AO_FORMAT;
    const texture = device.createTexture({ size: [w, h], format: fmt, usage });
    targets[name] = { texture, view: texture.createView(), width: w, height: h, format: fmt };
    return targets[name];
  };
  const outFormatOf = (step) => (step.out === 'frame' ? format : step.out === 'gbuffer' ? GBUFFER_FORMAT : AO_FORMAT);
  const passName = (step, hasNormals) => (step.pass === 'encode' ? (hasNormals ? progs.encodeNormals : progs.encode) : progs[step.pass]);

  const api = {
    get parameters() { return { ...params }; },
    get size() { return { ...size }; },
    // The depth conventions this effect was made for, and the G-buffer's storage.
    get conventions() { return { ...used }; },
    get gbufferFormat() { return 'float'; },
    contract: b.contract,
    setParameters(values) {
      Object.assign(params, effect.checkParameters(values, b.contract));
    },
    resize(w, h) {
      if (!(w >= 1 && h >= 1)) throw new Error(`lutao: resize needs width and height >= 1, got ${w}x${h}`);
      size = { width: w, height: h };
    },
    // `depth`: your depth texture (depth32float or r32float, TEXTURE_BINDING usage) in WebGPU's own
    // row order; `camera`: {near, far, fovY (degrees)}; `color`: the scene's colour texture (unless
    // output is 'ao'); `target`: the texture (or view) to write, e.g. context.getCurrentTexture();
    // `encoder`: a command encoder to record into (default: one of its own, submitted here).
    render(depth, camera, { color = null, normal = null, target, encoder = null } = {}) {
      if (!depth) throw new Error('lutao: render(depth, camera, { target }) needs your depth texture');
      if (!target) throw new Error('lutao: render needs { target }: the texture to write (context.getCurrentTexture())');
      if (!color && params.output !== 'ao') {
        throw new Error(`lutao: output '${params.output}' needs { color } (your scene's colour texture); or setParameters({ output: 'ao' })`);
      }
      const enc = encoder ?? device.createCommandEncoder();
      const cam = effect.checkCamera(camera, { ...conventions, api: 'webgpu' });
      used = { reversedZ: cam.reversedZ, logarithmic: cam.logarithmic, orthographic: cam.orthographic };
      // A 16-bit depth buffer steps by 1/65536 of window depth: bands and contours in the AO.
      if (depth.format === 'depth16unorm') effect.refuseDepth16('a depth16unorm depth texture', cam, 'depth24plus or depth32float');
      const images = { depth: viewOf(depth), normal: viewOf(normal), color: viewOf(color) };
      for (const step of effect.plan(params, size.width, size.height)) {
        const name = passName(step, !!normal);
        const pass = passFor(name, outFormatOf(step));
        for (const [slot, from] of Object.entries(effect.bindings(step, pass.contract))) {
          const img = images[from];
          if (!img) {
            if (slot === '_NormalTex') continue;
            throw new Error(`lutao: ${name} needs ${from} for ${slot}`);
          }
          pass.bind(slot, img);
        }
        pass.setUniforms(effect.uniforms(step, pass.contract, params, camera, { ...conventions, api: 'webgpu' }));
        if (step.out === 'frame') {
          pass.encode(enc, viewOf(target));
        } else {
          const t = targetFor(step.out, step.width, step.height);
          pass.encode(enc, t.view);
          images[step.out] = t.view;
        }
      }
      if (!encoder) device.queue.submit([enc.finish()]);
    },
    // What a pass wrote in the last frame (gbuffer, ao, ao_full, ao_blurred), RGBA floats in 0..1,
    // row 0 = bottom (lutao's order): for tests and for looking at the AO alone.
    async read(name) {
      const t = targets[name];
      if (!t) throw new Error(`lutao: nothing named ${name} was drawn; drawn: ${Object.keys(targets).join(', ')}`);
      const bytes = t.format === 'rgba8unorm' ? 4 : 16;
      const bpr = Math.ceil((t.width * bytes) / 256) * 256;
      const buf = device.createBuffer({ size: bpr * t.height, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
      const enc = device.createCommandEncoder();
      enc.copyTextureToBuffer({ texture: t.texture }, { buffer: buf, bytesPerRow: bpr }, [t.width, t.height]);
      device.queue.submit([enc.finish()]);
      await buf.mapAsync(GPUMapMode.READ);
      const raw = buf.getMappedRange();
      const out = new Float32Array(t.width * t.height * 4);
      for (let y = 0; y < t.height; y++) {
        const row = bytes === 4 ? Float32Array.from(new Uint8Array(raw, y * bpr, t.width * 4), (v) => v / 255)
          : new Float32Array(raw, y * bpr, t.width * 4);
        out.set(row, y * t.width * 4);
      }
      buf.unmap();
      buf.destroy();
      return { width: t.width, height: t.height, data: out };
    },
    dispose() {
      for (const p of Object.values(passes)) p.dispose();
      for (const t of Object.values(targets)) t.texture.destroy();
      targets = {};
    },
  };
  // Parameters as properties (ao.radius = 3) and a sealed object: a mistyped property (ao.raduis = 3)
  // throws instead of changing nothing.
  effect.parameterProperties(api, () => params, api.setParameters, b.contract);
  return effect.guarded(api, 'the AO effect');
}
