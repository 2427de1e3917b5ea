// Draws one program through the bundles' own modules (harness/export/web/) into a float target and
// returns its pixels: the browser runtimes of the matrix test exactly the code a bundle ships.
import { createPass as glPass } from '/web/lutao-webgl.js';
import { createPass as gpuPass } from '/web/lutao-webgpu.js';

const TYPES = { uint8: Uint8Array, float16: Uint16Array, float32: Float32Array };

function decode(b64, dtype) {
  const bin = atob(b64);
  const u8 = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  return new TYPES[dtype](u8.buffer);
}

function encode(f32) {
  const u8 = new Uint8Array(f32.buffer);
  let s = '';
  for (let i = 0; i < u8.length; i += 0x8000) s += String.fromCharCode.apply(null, u8.subarray(i, i + 0x8000));
  return btoa(s);
}

function glContext(runtime, width, height) {
  const canvas = document.createElement('canvas');
  canvas.width = width;
  canvas.height = height;
  const opts = { antialias: false, premultipliedAlpha: false, preserveDrawingBuffer: true };
  const gl = canvas.getContext(runtime === 'webgl1' ? 'webgl' : 'webgl2', opts);
  if (!gl) throw new Error(`no ${runtime} context`);
  return gl;
}

function floatTarget(gl, width, height) {
  const gl2 = typeof WebGL2RenderingContext !== 'undefined' && gl instanceof WebGL2RenderingContext;
  if (gl2 ? !gl.getExtension('EXT_color_buffer_float') : !(gl.getExtension('OES_texture_float') && gl.getExtension('WEBGL_color_buffer_float'))) {
    throw new Error('no float render target (EXT_color_buffer_float / WEBGL_color_buffer_float)');
  }
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl2 ? gl.RGBA32F : gl.RGBA, width, height, 0, gl.RGBA, gl.FLOAT, null);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  const fb = gl.createFramebuffer();
  gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
  if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error('float framebuffer incomplete');
  return fb;
}

async function renderGL(a) {
  const gl = glContext(a.runtime, a.width, a.height);
  const pass = glPass(gl, a.program, a.sources);
  for (const t of a.textures) pass.upload(t.name, { width: t.width, height: t.height, data: decode(t.data, t.dtype) }, t.format, t.sampler);
  pass.setUniforms(a.uniforms);
  const out = readGL(gl, a.width, a.height, (fb) => pass.draw({ framebuffer: fb, width: a.width, height: a.height }));
  pass.dispose();
  return out;
}

// One draw into a float framebuffer, read back: the pixels of every WebGL path, encoded.
function readGL(gl, width, height, draw) {
  draw(floatTarget(gl, width, height));
  const out = new Float32Array(width * height * 4);
  gl.readPixels(0, 0, width, height, gl.RGBA, gl.FLOAT, out);
  const err = gl.getError();
  if (err) throw new Error(`GL error 0x${err.toString(16)}`);
  return encode(out);
}

// The same for three.js: a float WebGLRenderTarget, read back by three itself.
function readThree(THREE, renderSSAO, pass, width, height) {
  const renderer = new THREE.WebGLRenderer({ canvas: document.createElement('canvas'), antialias: false });
  renderer.setSize(width, height, false);
  const target = new THREE.WebGLRenderTarget(width, height, { type: THREE.FloatType, format: THREE.RGBAFormat,
    minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, depthBuffer: false, generateMipmaps: false });
  renderSSAO(renderer, pass, target);
  const out = new Float32Array(width * height * 4);
  renderer.readRenderTargetPixels(target, 0, 0, width, height, out);
  target.dispose();
  renderer.dispose();
  return encode(out);
}

let device = null;
async function gpuDevice() {
  if (device) return device;
  if (!navigator.gpu) throw new Error('navigator.gpu is missing (WebGPU disabled or not a secure context)');
  const adapter = await navigator.gpu.requestAdapter();
  if (!adapter) throw new Error('no WebGPU adapter');
  device = await adapter.requestDevice();
  return device;
}

async function readGPU(dev, width, height, draw) {
  dev.pushErrorScope('validation');
  const target = dev.createTexture({ size: [width, height], format: 'rgba32float',
                                     usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC });
  const bpr = Math.ceil((width * 16) / 256) * 256;
  const buf = dev.createBuffer({ size: bpr * height, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
  const enc = dev.createCommandEncoder();
  draw(enc, target.createView(), target);
  enc.copyTextureToBuffer({ texture: target }, { buffer: buf, bytesPerRow: bpr, rowsPerImage: height }, [width, height]);
  dev.queue.submit([enc.finish()]);
  const err = await dev.popErrorScope();
  if (err) throw new Error(`WebGPU: ${err.message}`);
  await buf.mapAsync(GPUMapMode.READ);
  const src = new Uint8Array(buf.getMappedRange());
  const out = new Float32Array(width * height * 4);
  const o8 = new Uint8Array(out.buffer);
  for (let y = 0; y < height; y++) o8.set(src.subarray(y * bpr, y * bpr + width * 16), y * width * 16);
  buf.unmap();
  buf.destroy();
  target.destroy();
  return encode(out);
}

async function renderGPU(a) {
  const dev = await gpuDevice();
  const pass = gpuPass(dev, a.program, a.sources, { format: 'rgba32float' });
  for (const t of a.textures) pass.upload(t.name, { width: t.width, height: t.height, data: decode(t.data, t.dtype) }, t.format, t.sampler);
  pass.setUniforms(a.uniforms);
  // The target texture itself: a program that writes depth gets a depth attachment of its size.
  const out = await readGPU(dev, a.width, a.height, (enc, _view, target) => pass.encode(enc, target));
  pass.dispose();
  return out;
}

// three.js: the bundle's LutaoProgramPass (one program).
async function renderThree(a) {
  const THREE = await import('three');
  const { LutaoProgramPass: SSAOPass, renderProgram: renderSSAO } = await import('/web/lutao-three.js');
  const pass = new SSAOPass({ contract: a.program, sources: a.sources });
  for (const t of a.textures) pass.upload(t.name, { width: t.width, height: t.height, data: decode(t.data, t.dtype) }, t.format, t.sampler);
  pass.setUniforms(a.uniforms);
  const out = readThree(THREE, renderSSAO, pass, a.width, a.height);
  pass.dispose();
  return out;
}

window.lutaoRender = async (a) => ({ webgpu: renderGPU, threejs: renderThree }[a.runtime] || renderGL)(a);

// An exported bundle as a user loads it: its own loader, module, LUT, noise and uniform formulas;
// only the G-buffer comes from the caller (a scene of lutao's). Returns float pixels, row 0 = bottom.
window.lutaoBundleRender = async (a) => {
  const base = new URL(a.base, location.href);
  const { loadBundle } = await import(new URL('lutao-bundle.js', base));
  const b = await loadBundle(base);
  const p = b.program(a.program, a.target);
  const gbuffer = { width: a.gbuffer.width, height: a.gbuffer.height, data: decode(a.gbuffer.data, 'uint8') };
  const [w, h] = [a.gbuffer.width, a.gbuffer.height];
  if (a.engine === 'threejs') {
    const THREE = await import('three');
    const { LutaoProgramPass: SSAOPass, renderProgram: renderSSAO } = await import(new URL('lutao-three.js', base));
    const pass = new SSAOPass(p, b);
    pass.upload('_CameraDepthNormalsTexture', gbuffer);
    pass.setCamera(a.camera);
    return readThree(THREE, renderSSAO, pass, w, h);
  }
  if (a.engine === 'babylonjs') return renderBabylon(base, b, p, gbuffer, a.camera);
  const mod = await import(new URL(a.engine === 'webgpu' ? 'lutao-webgpu.js' : 'lutao-webgl.js', base));
  const inputs = (pass) => {
    const slots = p.contract.textures.map((t) => t.hlsl_name);
    if (slots.includes('_SampleTex')) pass.upload('_SampleTex', b.lut);
    if (slots.includes('_NoiseTex')) pass.upload('_NoiseTex', b.noise);
    pass.upload('_CameraDepthNormalsTexture', gbuffer);
    pass.setUniforms(mod.uniformsFromCamera(a.camera, p.contract));
  };
  if (a.engine === 'webgpu') {
    const dev = await gpuDevice();
    const pass = mod.createPass(dev, p.contract, p.sources, { format: 'rgba32float' });
    inputs(pass);
    return readGPU(dev, w, h, (enc, view) => pass.encode(enc, view));
  }
  const gl = glContext(a.target === 'es100' ? 'webgl1' : 'webgl2', w, h);
  const pass = mod.createPass(gl, p.contract, p.sources);
  inputs(pass);
  return readGL(gl, w, h, (fb) => pass.draw({ framebuffer: fb, width: w, height: h }));
};

function loadScript(src) {
  return new Promise((resolve, reject) => {
    const el = document.createElement('script');
    el.src = src;
    el.onload = resolve;
    el.onerror = () => reject(new Error(`cannot load ${src}`));
    document.head.appendChild(el);
  });
}

// Babylon.js: the bundle's EffectRenderer path into a float render target, read back by Babylon.
async function renderBabylon(base, b, p, gbuffer, camera) {
  if (!window.BABYLON) await loadScript('/node_modules/babylonjs/babylon.js');
  const BABYLON = window.BABYLON;
  // The bundle's script-tag entry (lutao-babylon.js imports the @babylonjs/core modules instead).
  const { createEffect } = await import(new URL('lutao-babylon-umd.js', base));
  const [w, h] = [gbuffer.width, gbuffer.height];
  const canvas = document.createElement('canvas');
  canvas.width = w;
  canvas.height = h;
  let engine;
  if (p.contract.language === 'wgsl') {
    document.body.appendChild(canvas);
    engine = new BABYLON.WebGPUEngine(canvas, { enableAllFeatures: false, setMaximumLimits: false });
    await engine.initAsync();
  } else {
    engine = new BABYLON.Engine(canvas, false, { preserveDrawingBuffer: true, premultipliedAlpha: false });
  }
  const fx = createEffect(BABYLON, engine, p, b);
  fx.upload('_CameraDepthNormalsTexture', gbuffer);
  fx.setCamera(camera);
  const C = BABYLON.Constants;
  const scene = new BABYLON.Scene(engine);
  const rtt = new BABYLON.RenderTargetTexture('lutao-ao', { width: w, height: h }, scene,
    { type: C.TEXTURETYPE_FLOAT, format: C.TEXTUREFORMAT_RGBA, generateMipMaps: false,
      samplingMode: C.TEXTURE_NEAREST_SAMPLINGMODE, generateDepthBuffer: false, generateStencilBuffer: false });
  await fx.render(rtt.renderTarget);
  const got = await rtt.readPixels(0, 0, null, true);
  if (!(got instanceof Float32Array) || got.length < w * h * 4) {
    throw new Error(`Babylon read back ${got?.constructor?.name} of ${got?.length}, not ${w * h * 4} floats`);
  }
  const out = got.slice(0, w * h * 4);
  rtt.dispose();
  scene.dispose();
  fx.dispose();
  engine.dispose();
  return encode(out);
}

// What the browser's GL (ANGLE) reports of each program: active uniforms, blocks and attributes.
window.lutaoActiveUniforms = async (programs) => {
  const out = {};
  for (const p of programs) {
    const gl = glContext(p.target === 'es100' ? 'webgl1' : 'webgl2', 1, 1);
    const prog = gl.createProgram();
    for (const [type, src] of [[gl.VERTEX_SHADER, p.vertex], [gl.FRAGMENT_SHADER, p.fragment]]) {
      const sh = gl.createShader(type);
      gl.shaderSource(sh, src);
      gl.compileShader(sh);
      gl.attachShader(prog, sh);
    }
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) { out[p.key] = { error: gl.getProgramInfoLog(prog) }; continue; }
    const n = gl.getProgramParameter(prog, gl.ACTIVE_UNIFORMS);
    const uniforms = [];
    for (let i = 0; i < n; i++) {
      const name = gl.getActiveUniform(prog, i).name;
      // Uniforms inside a block are the block's, not loose uniforms.
      const inBlock = p.target !== 'es100' && gl.getActiveUniforms(prog, [i], gl.UNIFORM_BLOCK_INDEX)[0] !== -1;
      if (!inBlock) uniforms.push(name);
    }
    const blocks = [];
    if (p.target !== 'es100') {
      const nb = gl.getProgramParameter(prog, gl.ACTIVE_UNIFORM_BLOCKS);
      for (let i = 0; i < nb; i++) blocks.push(gl.getActiveUniformBlockName(prog, i));
    }
    const na = gl.getProgramParameter(prog, gl.ACTIVE_ATTRIBUTES);
    const attributes = [];
    for (let i = 0; i < na; i++) attributes.push(gl.getActiveAttrib(prog, i).name);
    out[p.key] = { uniforms, blocks, attributes };
    gl.getExtension('WEBGL_lose_context')?.loseContext();
  }
  return out;
};

window.lutaoRenderer = async (runtime) => {
  if (runtime === 'webgpu') {
    const dev = await gpuDevice();
    const info = dev.adapterInfo || {};
    return `WebGPU ${[info.vendor, info.architecture, info.description].filter(Boolean).join(' ')}`;
  }
  if (runtime === 'threejs') {
    const THREE = await import('three');
    const gl = glContext('webgl2', 1, 1);
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    return `three.js r${THREE.REVISION} on WebGL 2 ${ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)}`;
  }
  const gl = glContext(runtime, 1, 1);
  const ext = gl.getExtension('WEBGL_debug_renderer_info');
  return `${runtime === 'webgl1' ? 'WebGL 1' : 'WebGL 2'} ${ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)}`;
};
window.lutaoReady = true;
