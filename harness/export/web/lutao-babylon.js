// lutao-babylon.js -- lutao's AO in Babylon.js (9.35.0, the version the bundle is tested with), on the
// GLSL ES 1.00 programs: Babylon converts ES 1.00 for WebGL 2 itself. The effect is a post-process
// render pipeline, as Babylon's own SSAO2RenderingPipeline is (the `BABYLON` global: babylon.js by a
// script tag, before this module is imported):
//
//   const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, { radius: 0.5 });
//   await ao.ready;
//
// It enables the scene's depth renderer itself (window depth, 32-bit float), draws the G-buffer, the
// AO and the blur right after the depth map each frame, and composites onto the camera's frame.
//
// One program alone (`BABYLON` passed in):
//   const pp = createPostProcess(BABYLON, camera, bundle.program('ssao_lut', 'es100'), bundle,
//                                {textures: {_CameraDepthNormalsTexture: gbufferTexture}, camera: {...}});
//   const fx = createEffect(BABYLON, engine, bundle.program('ssao_lut', 'es100'), bundle);  // EffectRenderer path
//   fx.render(renderTargetWrapper);

import { loadBundle } from './lutao-bundle.js';
import * as effect from './lutao-effect.js';
import { uniformsFromCamera } from './lutao-uniforms.js';

export { uniformsFromCamera };
export const OUTPUT = effect.OUTPUT;

// Babylon draws full-screen quads with its own vertex buffer, `position` in [-1, 1]: lutao's vertex
// stage reads it under that name; Babylon adds its own version and converts ES 1.00 for WebGL 2.
function toBabylon(source, program, stage) {
  let s = source.replace(/^\s*#version[^\n]*\n/, '');
  if (stage === 'vertex') s = s.replace(new RegExp(`\\b${program.draw.attribute.name}\\b`, 'g'), 'position');
  else s = s.replace(/gl_FragData\[0\]/g, 'gl_FragColor');
  return s;
}

const isWGSL = (p) => p.contract.language === 'wgsl';

// GLSL: converted here; WGSL: the bundle ships it already in Babylon's dialect (babylon_wgsl.py).
function register(BABYLON, p) {
  const name = `lutao_${p.key.replace(/\W/g, '_')}`;
  if (isWGSL(p)) {
    BABYLON.ShaderStore.ShadersStoreWGSL[`${name}VertexShader`] = p.sources.vertex;
    BABYLON.ShaderStore.ShadersStoreWGSL[`${name}FragmentShader`] = p.sources.fragment;
  } else {
    BABYLON.Effect.ShadersStore[`${name}VertexShader`] = toBabylon(p.sources.vertex, p.contract, 'vertex');
    BABYLON.Effect.ShadersStore[`${name}FragmentShader`] = toBabylon(p.sources.fragment, p.contract, 'fragment');
  }
  return name;
}

// Babylon's name of a uniform: GLSL the struct member's GL name, WGSL the member itself.
const uniformName = (p, m) => (isWGSL(p) ? m.member : m.name);

// A RawTexture in the contract's state: NEAREST, no mipmaps, invertY false (row 0 = bottom).
export function rawTexture(BABYLON, sceneOrEngine, slot, image, format = null, sampler = null) {
  const fmt = format || image.format || slot.storage.format;
  const s = { ...slot.sampler, ...(sampler || {}) };
  const C = BABYLON.Constants;
  let data = image.data;
  let type = C.TEXTURETYPE_UNSIGNED_BYTE;
  if (fmt === 'rgb8') {
    const n = image.width * image.height;
    data = new Uint8Array(n * 4);
    for (let i = 0; i < n; i++) { data.set(image.data.subarray(3 * i, 3 * i + 3), 4 * i); data[4 * i + 3] = 255; }
  } else if (fmt === 'rgba16f') type = C.TEXTURETYPE_HALF_FLOAT;
  else if (fmt === 'rgba32f') type = C.TEXTURETYPE_FLOAT;
  else if (fmt !== 'rgba8') throw new Error(`lutao: ${slot.hlsl_name}: no Babylon.js storage for ${fmt}`);
  const sampling = s.filter === 'linear' ? C.TEXTURE_BILINEAR_SAMPLINGMODE : C.TEXTURE_NEAREST_SAMPLINGMODE;
  const t = new BABYLON.RawTexture(data, image.width, image.height, C.TEXTUREFORMAT_RGBA, sceneOrEngine, false, false,
                                   sampling, type);
  const wrap = s.wrap === 'repeat' ? C.TEXTURE_WRAP_ADDRESSMODE : C.TEXTURE_CLAMP_ADDRESSMODE;
  t.wrapU = wrap;
  t.wrapV = wrap;
  t.gammaSpace = false;
  return t;
}

function setUniform(effect, name, v) {
  const a = [].concat(v);
  if (a.length === 1) effect.setFloat(name, a[0]);
  else if (a.length === 2) effect.setFloat2(name, a[0], a[1]);
  else if (a.length === 3) effect.setFloat3(name, a[0], a[1], a[2]);
  else effect.setFloat4(name, a[0], a[1], a[2], a[3]);
}

// What both paths share: textures by slot, uniform values, applying them to an effect.
function state(BABYLON, owner, p, inputs) {
  const c = p.contract;
  const slots = Object.fromEntries(c.textures.map((t) => [t.hlsl_name, t]));
  const textures = {};
  const values = {};
  const api = {
    upload(name, image, format = null, sampler = null) {
      if (!slots[name]) throw new Error(`lutao: ${c.stages.fragment.file} has no texture ${name}`);
      textures[name] = rawTexture(BABYLON, owner, slots[name], image, format, sampler);
      return textures[name];
    },
    setTexture(name, texture) { textures[name] = texture; },
    setUniforms(v) { Object.assign(values, v); },
    setCamera(camera) { Object.assign(values, uniformsFromCamera(camera, c)); },
    apply(effect) {
      for (const t of c.textures) {
        if (!textures[t.hlsl_name]) throw new Error(`lutao: no texture given for ${t.hlsl_name} (${t.image})`);
        effect.setTexture(t.name, textures[t.hlsl_name]);
      }
      for (const m of c.uniforms.members) {
        const v = values[m.member] ?? m.default;
        if (v !== undefined) setUniform(effect, uniformName(p, m), v);
      }
    },
  };
  if (inputs.lut && slots._SampleTex) api.upload('_SampleTex', inputs.lut);
  if (inputs.noise && slots._NoiseTex) api.upload('_NoiseTex', inputs.noise);
  for (const [k, t] of Object.entries(inputs.textures || {})) api.setTexture(k, t);
  if (inputs.camera) api.setCamera(inputs.camera);
  return api;
}

// A camera PostProcess (Babylon's own chain). `options.ratio` scales its size (0.5: half resolution).
export function createPostProcess(BABYLON, camera, p, inputs = {}, options = {}) {
  const name = register(BABYLON, p);
  const c = p.contract;
  const scene = camera.getScene();
  const s = state(BABYLON, scene, p, inputs);
  const pp = new BABYLON.PostProcess(name, name, {
    uniforms: c.uniforms.members.map((m) => uniformName(p, m)), samplers: c.textures.map((t) => t.name),
    size: options.ratio ?? 1.0, camera, samplingMode: BABYLON.Constants.TEXTURE_NEAREST_SAMPLINGMODE,
    engine: scene.getEngine(), textureType: BABYLON.Constants.TEXTURETYPE_UNSIGNED_BYTE, vertexUrl: name,
    shaderLanguage: isWGSL(p) ? BABYLON.ShaderLanguage.WGSL : BABYLON.ShaderLanguage.GLSL });
  pp.onApply = (effect) => s.apply(effect);
  return Object.assign(s, { postProcess: pp });
}

// Babylon's EffectRenderer path: one full-screen draw into any render target wrapper.
export function createEffect(BABYLON, engine, p, inputs = {}) {
  const name = register(BABYLON, p);
  const c = p.contract;
  const wrapper = new BABYLON.EffectWrapper({ engine, name, vertexShader: name, fragmentShader: name, useShaderStore: true,
    attributeNames: ['position'], uniformNames: c.uniforms.members.map((m) => uniformName(p, m)),
    samplerNames: c.textures.map((t) => t.name),
    shaderLanguage: isWGSL(p) ? BABYLON.ShaderLanguage.WGSL : BABYLON.ShaderLanguage.GLSL });
  const renderer = new BABYLON.EffectRenderer(engine);
  const s = state(BABYLON, engine, p, inputs);
  wrapper.onApplyObservable.add(() => s.apply(wrapper.effect));
  return Object.assign(s, {
    wrapper,
    async render(target) {
      await new Promise((resolve, reject) => {
        const t0 = performance.now();
        const poll = () => {
          if (wrapper.effect.isReady()) resolve();
          else if (wrapper.effect.getCompilationError?.()) reject(new Error(`lutao: ${c.stages.fragment.file}: ${wrapper.effect.getCompilationError()}`));
          else if (performance.now() - t0 > 20000) reject(new Error('lutao: Babylon effect not ready after 20 s'));
          else setTimeout(poll, 5);
        };
        poll();
      });
      renderer.render(wrapper, target);
    },
    dispose() { wrapper.dispose(); renderer.dispose(); },
  });
}


// ---- the AO effect as a post-process render pipeline --------------------------------------------

const B = globalThis.BABYLON;
const Base = B?.PostProcessRenderPipeline ?? class {
  constructor() { throw new Error('lutao: load babylon.js (the BABYLON global) before lutao-babylon.js'); }
};

// Babylon's fov is radians; lutao's fovY degrees: converted here, never left to the user. maxZ = 0
// is Babylon's infinite far plane; engine.useReverseDepthBuffer its reversed Z.
const cameraOf = (c) => ({ near: c.minZ, far: c.maxZ === 0 ? Infinity : c.maxZ, fovYRadians: c.fov,
                           ...babylonConventions(c) });

function babylonConventions(camera) {
  const engine = camera.getScene().getEngine();
  return { orthographic: camera.mode === B.Constants.ORTHOGRAPHIC_CAMERA, reversedZ: !!engine.useReverseDepthBuffer };
}

export class LutaoAORenderingPipeline extends Base {
  // The output modes, as three's GTAOPass.OUTPUT.
  static OUTPUT = effect.OUTPUT;

  // `name`, `scene`, the camera (or cameras) to attach to, and the parameters of lutao-effect.js
  // (radius in world units, intensity, bias, blur, scale, output, split), plus `bundle` (a loadBundle()
  // result; default: this folder's) and `program` (shader[.variant]).
  constructor(name, scene, cameras, options = {}) {
    super(scene.getEngine(), name);
    const { bundle = null, program = null, ...params } = options;
    this._scene = scene;
    this._aoCameras = [].concat(cameras);
    // An orthographic camera is refused here, by name; reversed Z is read from the engine.
    for (const c of this._aoCameras) effect.conventions(babylonConventions(c));
    this.params = { ...effect.defaults(), ...effect.checkParameters(params) };
    this.targets = {};
    // Parameters as properties (ao.radius = 3), as SSAO2RenderingPipeline's; checked, never clamped.
    effect.parameterProperties(this, () => this.params, (v) => this.setParameters(v));
    this.ready = (bundle ? Promise.resolve(bundle) : loadBundle(new URL('./', import.meta.url)))
      .then((b) => this._build(b, program));
  }

  get contract() { return this.bundle.contract; }

  get size() { const e = this._scene.getEngine(); return { width: e.getRenderWidth(), height: e.getRenderHeight() }; }

  get parameters() { return { ...this.params }; }

  // The G-buffer's storage: float (full precision), as the AO targets.
  get gbufferFormat() { return 'float'; }

  // The depth conventions read from the engine and the camera.
  get conventions() { return babylonConventions(this._aoCameras[0]); }

  setParameters(values) {
    Object.assign(this.params, effect.checkParameters(values, this.bundle?.contract));
  }

  async _build(b, program) {
    this.bundle = b;
    const scene = this._scene;
    const engine = scene.getEngine();
    const camera = this._aoCameras[0];
    this.plan = effect.programs({ ...b.contract, ssao: program ?? b.contract.ssao });
    // Window depth (non-linear) in 32-bit float: a half-float map bands the depth into rings.
    this.depthRenderer = scene.enableDepthRenderer(camera, true, true, B.Constants.TEXTURE_NEAREST_SAMPLINGMODE);
    // Where nothing is drawn the depth map keeps its clear colour: the cleared depth of a reversed
    // depth buffer is 0 (Babylon clears the map to 1 whatever the depth buffer's direction).
    if (engine.useReverseDepthBuffer) this.depthRenderer.clearColor = new B.Color4(0, 0, 0, 0);
    this._fxRenderer = new B.EffectRenderer(engine);
    this.passes = {};
    for (const n of [this.plan.encode, this.plan.ssao, this.plan.upsample, this.plan.blur]) {
      const p = b.program(n, 'es100');
      const name = register(B, p);
      const wrapper = new B.EffectWrapper({ engine, name, vertexShader: name, fragmentShader: name, useShaderStore: true,
        attributeNames: ['position'], uniformNames: p.contract.uniforms.members.map((m) => uniformName(p, m)),
        samplerNames: p.contract.textures.map((t) => t.name) });
      const st = state(B, engine, p, b);
      wrapper.onApplyObservable.add(() => st.apply(wrapper.effect));
      this.passes[n] = { wrapper, state: st, contract: p.contract };
    }
    const cp = b.program(this.plan.composite, 'es100');
    const cname = register(B, cp);
    const slot = (n) => cp.contract.textures.find((t) => t.hlsl_name === n).name;
    this.composite = new B.PostProcess(cname, cname, {
      uniforms: cp.contract.uniforms.members.map((m) => uniformName(cp, m)), samplers: cp.contract.textures.map((t) => t.name),
      size: 1.0, camera: null, samplingMode: B.Constants.TEXTURE_NEAREST_SAMPLINGMODE, engine,
      textureType: B.Constants.TEXTURETYPE_UNSIGNED_BYTE, vertexUrl: cname });
    this.composite.onApply = (fx) => {
      const u = effect.uniforms(this.lastCompositeStep, cp.contract, this.params, cameraOf(camera));
      for (const m of cp.contract.uniforms.members) {
        const v = u[m.member] ?? m.default;
        if (v !== undefined) setUniform(fx, uniformName(cp, m), v);
      }
      fx.setTexture(slot('_AOTex'), this.targets[this.lastAO].thin);
      // The camera's frame as the scene rendered it: this post-process's own input.
      fx.setTextureFromPostProcess(slot('_ColorTex'), this.composite);
    };
    // Every effect compiled before the first frame.
    await Promise.all(Object.values(this.passes).map((x) => new Promise((resolve, reject) => {
      const poll = () => (x.wrapper.effect.isReady() ? resolve()
        : x.wrapper.effect.getCompilationError?.() ? reject(new Error(`lutao: ${x.contract.stages.fragment.file}: ${x.wrapper.effect.getCompilationError()}`))
          : setTimeout(poll, 5));
      poll();
    })));
    this.addEffect(new B.PostProcessRenderEffect(engine, 'lutaoAOComposite', () => [this.composite]));
    scene.postProcessRenderPipelineManager.addPipeline(this);
    scene.postProcessRenderPipelineManager.attachCamerasToRenderPipeline(this._name, this._aoCameras);
    // Targets are made (or resized) before the frame starts: making one binds a framebuffer, which
    // in the middle of Babylon's frame would send the scene's render to the wrong place.
    this._sizeObserver = scene.onBeforeRenderObservable.add(() => this._ensureTargets());
    // Right after the depth map is drawn, before the frame's post-processes bind their targets.
    this._observer = this.depthRenderer.getDepthMap().onAfterRenderObservable.add(() => this._renderAO());
    globalThis.lutaoDebug?.instances?.push(this);
    return this;
  }

  _target(name, w, h) {
    const t = this.targets[name];
    if (t && t.width === w && t.height === h) return t;
    if (t) t.wrapper.dispose();
    const engine = this._scene.getEngine();
    // The G-buffer in float, as the AO: the DepthNormals encoding decodes to float32 precision there
    // (an RGBA8 G-buffer steps by far/65536: bands at maxZ/minZ = 10^5).
    const float = true;
    const wrapper = engine.createRenderTargetTexture({ width: w, height: h }, { generateMipMaps: false, generateDepthBuffer: false,
      type: float ? B.Constants.TEXTURETYPE_FLOAT : B.Constants.TEXTURETYPE_UNSIGNED_BYTE,
      samplingMode: B.Constants.TEXTURE_NEAREST_SAMPLINGMODE, format: B.Constants.TEXTUREFORMAT_RGBA });
    const thin = new B.ThinTexture(wrapper.texture);
    thin.wrapU = thin.wrapV = B.Constants.TEXTURE_CLAMP_ADDRESSMODE;
    this.targets[name] = { wrapper, thin, width: w, height: h, float };
    return this.targets[name];
  }

  _ensureTargets() {
    const { width, height } = this.size;
    for (const step of effect.plan(this.params, width, height)) {
      if (step.out !== 'frame') this._target(step.out, step.width, step.height);
    }
  }

  // The G-buffer, the AO and the blur, each frame after the depth map is drawn.
  _renderAO() {
    const { width, height } = this.size;
    const camera = cameraOf(this._aoCameras[0]);
    const images = { depth: this.depthRenderer.getDepthMap() };
    // The scene renders right after this: its depth, cull, stencil and viewport state must survive.
    const engine = this._scene.getEngine();
    const bound = engine._currentRenderTarget;      // what Babylon was drawing into: put back after
    this._fxRenderer.saveStates?.();
    try {
      this._drawSteps(width, height, camera, images);
    } finally {
      this._fxRenderer.restoreStates?.();
      if (bound) engine.bindFramebuffer(bound);
      else engine.restoreDefaultFramebuffer();
    }
  }

  _drawSteps(width, height, camera, images) {
    for (const step of effect.plan(this.params, width, height)) {
      if (step.pass === 'composite') {
        this.lastCompositeStep = step;
        break;
      }
      const name = this.plan[step.pass];
      const pass = this.passes[name];
      for (const [slot, from] of Object.entries(effect.bindings(step, pass.contract))) {
        if (!images[from]) {
          if (slot === '_NormalTex') continue;
          throw new Error(`lutao: ${name} needs ${from} for ${slot}`);
        }
        pass.state.setTexture(slot, images[from]);
      }
      pass.state.setUniforms(effect.uniforms(step, pass.contract, this.params, camera));
      const t = this._target(step.out, step.width, step.height);
      this._fxRenderer.render(pass.wrapper, t.wrapper);
      images[step.out] = t.thin;
      this.lastAO = step.out;
    }
  }

  // What a pass wrote in the last frame (gbuffer, ao, ao_full, ao_blurred), RGBA floats in 0..1,
  // row 0 = bottom: for tests and for looking at the AO alone.
  async read(name) {
    const t = this.targets[name];
    if (!t) throw new Error(`lutao: nothing named ${name} was drawn; drawn: ${Object.keys(this.targets).join(', ')}`);
    const px = await this._scene.getEngine()._readTexturePixels(t.wrapper.texture, t.width, t.height);
    const data = t.float ? new Float32Array(px.buffer, px.byteOffset, t.width * t.height * 4)
      : Float32Array.from(px, (v) => v / 255);
    return { width: t.width, height: t.height, data };
  }

  dispose() {
    this.depthRenderer?.getDepthMap().onAfterRenderObservable.remove(this._observer);
    this._scene.onBeforeRenderObservable.remove(this._sizeObserver);
    this._scene.postProcessRenderPipelineManager.detachCamerasFromRenderPipeline(this._name, this._aoCameras);
    this.composite?.dispose();
    for (const t of Object.values(this.targets)) t.wrapper.dispose();
    for (const p of Object.values(this.passes ?? {})) p.wrapper.dispose();
    this._fxRenderer?.dispose();
    super.dispose();
  }
}
