// lutao-babylon-umd.js -- lutao's AO in Babylon.js (9.35.0, the version the bundle is tested with),
// written against a Babylon namespace object it is given, never a global: lutao-babylon.js (the
// README's import) gives it the @babylonjs/core ES modules; a page on the `babylonjs` script-tag
// build gives it its BABYLON itself:
//
//   import { lutaoBabylon } from './lutao/lutao-babylon-umd.js';
//   const { LutaoAORenderingPipeline } = lutaoBabylon(BABYLON);
//
// Only Babylon's public API is used: no `_`-prefixed member of any Babylon object is read or
// written (the prepass is asked for through PostProcess.setPrePassRenderer, overridden; pixels are
// read through BaseTexture.readPixels). The effect runs on the GLSL ES 1.00 programs: Babylon
// converts ES 1.00 for WebGL 2 itself.
//
// One program alone (`BABYLON` the namespace):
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
  const wgsl = isWGSL(p);
  const store = BABYLON.ShaderStore.GetShadersStore(wgsl ? BABYLON.ShaderLanguage.WGSL : BABYLON.ShaderLanguage.GLSL);
  store[`${name}VertexShader`] = wgsl ? p.sources.vertex : toBabylon(p.sources.vertex, p.contract, 'vertex');
  store[`${name}FragmentShader`] = wgsl ? p.sources.fragment : toBabylon(p.sources.fragment, p.contract, 'fragment');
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
  const owned = [];
  const values = {};
  const api = {
    upload(name, image, format = null, sampler = null) {
      if (!slots[name]) throw new Error(`lutao: ${c.stages.fragment.file} has no texture ${name}`);
      textures[name] = rawTexture(BABYLON, owner, slots[name], image, format, sampler);
      owned.push(textures[name]);
      return textures[name];
    },
    texture(name) {
      if (!textures[name]) throw new Error(`lutao: no texture given for ${name}`);
      return textures[name];
    },
    // The textures it uploaded (the LUT, the noise); the ones given it are the caller's.
    dispose() { for (const t of owned.splice(0)) t.dispose(); },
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
  if (inputs.lut && '_SampleTex' in slots) api.upload('_SampleTex', inputs.lut);
  if (inputs.noise && '_NoiseTex' in slots) api.upload('_NoiseTex', inputs.noise);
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
  const disposeUploads = s.dispose;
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
    dispose() { wrapper.dispose(); renderer.dispose(); disposeUploads(); },
  });
}


// ---- the AO effect as a post-process render pipeline --------------------------------------------

// Where the pipeline takes the scene's depth from (`depthSource`): 'auto' (the scene's
// PrePassRenderer where the engine has one -- WebGL 2, WebGPU --, else its own depth render),
// 'prepass' (refused by name where there is none), 'own' (the scene's depth renderer: one more
// render of the scene a frame).
export const DEPTH_SOURCES = ['auto', 'prepass', 'own'];

// The effect's steps, each a PostProcess of the camera's chain, in order. Babylon's post-process k
// draws into post-process k+1's own texture (its `inputTexture`, at its size and type): the steps'
// outputs are the next steps' inputs, so each holds what the step before it wrote.
const STEPS = ['encode', 'ssao', 'upsample', 'blur', 'composite'];

// The pipeline's own state, under a symbol: no name of Babylon's (its members are `_`-prefixed) can
// collide with it, and a user's typo cannot reach it.
const STATE = Symbol('lutao');

// The classes on `BABYLON` (a namespace: the @babylonjs/core modules or the babylonjs global). One
// set per namespace: the pipeline class extends that namespace's PostProcessRenderPipeline.
const made = new WeakMap();

export function lutaoBabylon(BABYLON) {
  if (!BABYLON?.PostProcessRenderPipeline) {
    throw new Error('lutao: lutaoBabylon(BABYLON) takes the Babylon.js namespace (the babylonjs build\'s BABYLON, or ' +
                    "the @babylonjs/core modules: import from './lutao-babylon.js' instead)");
  }
  if (!made.has(BABYLON)) made.set(BABYLON, define(BABYLON));
  return made.get(BABYLON);
}

function define(B) {
  const C = B.Constants;

  // Babylon's fov is radians; lutao's fovY degrees: converted here, never left to the user. maxZ = 0
  // is Babylon's infinite far plane; engine.useReverseDepthBuffer its reversed Z. An orthographic
  // camera's extents come from its projection matrix (orthoLeft..orthoTop, or the render size where
  // they are null, as Babylon fills them in): 2 / (right - left) and 2 / (top - bottom) on the diagonal.
  const cameraOf = (c) => {
    const conv = babylonConventions(c);
    const base = { near: c.minZ, far: c.maxZ === 0 ? Infinity : c.maxZ, ...conv };
    if (!conv.orthographic) return { ...base, fovYRadians: c.fov };
    const m = c.getProjectionMatrix().m;
    return { ...base, left: -1 / m[0], right: 1 / m[0], bottom: -1 / m[5], top: 1 / m[5] };
  };

  function babylonConventions(camera) {
    const engine = camera.getScene().getEngine();
    return { orthographic: camera.mode === C.ORTHOGRAPHIC_CAMERA, reversedZ: !!engine.useReverseDepthBuffer };
  }

  // The first step's post-process asks the scene's prepass for its depth as Babylon's own do:
  // the prepass calls setPrePassRenderer on each post-process of the camera's chain, and one that
  // returns true (with its configuration added) turns the prepass on for that chain.
  class PrePassStep extends B.PostProcess {
    setPrePassRenderer(prePassRenderer) {
      if (!this.lutaoPrePass) return super.setPrePassRenderer(prePassRenderer);
      this.lutaoPrePass = prePassRenderer.addEffectConfiguration(this.lutaoPrePass);
      this.lutaoPrePass.enabled = true;
      return true;
    }
  }

  // The scene's depth: its PrePassRenderer's screen-space depth (gl_FragCoord.z of the scene's one
  // render, 32-bit float), or the depth renderer's map (window depth, 32-bit float: a half-float map
  // bands the AO into rings).
  function useDepth(self, scene, camera) {
    const st = self[STATE];
    const engine = scene.getEngine();
    const pre = st.depthSource === 'own' ? null : scene.enablePrePassRenderer();
    if (pre) {
      // Where nothing is drawn the prepass keeps its clear colour: the far depth (1, or 0 with a
      // reversed depth buffer), as the G-buffer encoder reads the sky.
      const far = engine.useReverseDepthBuffer ? 0 : 1;
      st.prePassConfig = { name: 'lutaoAO', enabled: true, texturesRequired: [C.PREPASS_SCREENSPACE_DEPTH_TEXTURE_TYPE],
                           clearColor: new B.Color4(far, far, far, far) };
      st.prePass = pre;
      self.depthUsed = 'prepass';
      return () => {
        const t = pre.getRenderTarget().textures[pre.getIndex(C.PREPASS_SCREENSPACE_DEPTH_TEXTURE_TYPE)];
        // Babylon makes it bilinear: a silhouette's depth would be blended with the sky's (a depth
        // is never filtered; at pixel centres nearest reads the same values).
        if (t.samplingMode !== C.TEXTURE_NEAREST_SAMPLINGMODE) t.updateSamplingMode(C.TEXTURE_NEAREST_SAMPLINGMODE);
        return t;
      };
    }
    if (st.depthSource === 'prepass') {
      throw new Error("lutao: depthSource 'prepass': this engine has no PrePassRenderer (it needs WebGL 2 or " +
                      "WebGPU); use depthSource: 'auto' (the scene's depth renderer then)");
    }
    self.depthRenderer = scene.enableDepthRenderer(camera, true, true, C.TEXTURE_NEAREST_SAMPLINGMODE);
    // Babylon clears the map to 1 whatever the depth buffer's direction; a reversed one's far is 0.
    if (engine.useReverseDepthBuffer) self.depthRenderer.clearColor = new B.Color4(0, 0, 0, 0);
    self.depthUsed = 'own';
    return () => self.depthRenderer.getDepthMap();
  }

  async function build(self, b, program) {
    const st = self[STATE];
    self.bundle = b;
    const scene = st.scene;
    const engine = scene.getEngine();
    self.plan = effect.programs({ ...b.contract, ssao: program ?? b.contract.ssao });
    // An orthographic camera needs an AO program that has an orthographic mode: refused by name if not.
    for (const c of st.cameras) effect.checkProgram(babylonConventions(c), b.program(self.plan.ssao, 'es100').contract);
    st.depth = useDepth(self, scene, st.cameras[0]);
    // Each step's post-process: its own texture holds its input (ratio, type); see STEPS.
    const own = { encode: [1, C.TEXTURETYPE_UNSIGNED_BYTE], ssao: [1, C.TEXTURETYPE_FLOAT], upsample: [0.5, C.TEXTURETYPE_FLOAT],
                  blur: [1, C.TEXTURETYPE_FLOAT], composite: [1, C.TEXTURETYPE_FLOAT] };
    for (const step of STEPS) {
      const p = b.program(self.plan[step], 'es100');
      const name = register(B, p);
      const [ratio, textureType] = own[step];
      const pp = new (step === 'encode' ? PrePassStep : B.PostProcess)(`${self.name}_${step}`, name, {
        uniforms: p.contract.uniforms.members.map((m) => uniformName(p, m)), samplers: p.contract.textures.map((t) => t.name),
        size: ratio, camera: null, samplingMode: C.TEXTURE_NEAREST_SAMPLINGMODE, engine, textureType, vertexUrl: name });
      const uploads = state(B, scene, p, b);         // the LUT and the noise, uploaded once
      pp.onApply = (fx) => apply(self, step, fx);
      self.passes[step] = { pp, state: uploads, program: p };
    }
    // Every effect compiled before the first frame.
    await Promise.all(Object.values(self.passes).map(({ pp, program: p }) => new Promise((resolve, reject) => {
      const poll = () => (pp.isReady() ? resolve()
        : pp.getEffect()?.getCompilationError?.() ? reject(new Error(`lutao: ${p.contract.stages.fragment.file}: ${pp.getEffect().getCompilationError()}`))
          : setTimeout(poll, 5));
      poll();
    })));
    if (st.prePassConfig) self.passes.encode.pp.lutaoPrePass = st.prePassConfig;
    for (const step of STEPS) {
      self.addEffect(new B.PostProcessRenderEffect(engine, effectName(step), () => [self.passes[step].pp]));
    }
    scene.postProcessRenderPipelineManager.addPipeline(self);
    scene.postProcessRenderPipelineManager.attachCamerasToRenderPipeline(self.name, st.cameras);
    st.attached = true;
    enableSteps(self);
    st.prePass?.markAsDirty();
    return self;
  }

  const effectName = (step) => `lutaoAO_${step}`;

  // The upsample runs at half scale only, the blur when it is on: the others are taken out of the chain.
  function enableSteps(self) {
    const st = self[STATE];
    const m = st.scene.postProcessRenderPipelineManager;
    const on = { upsample: self.params.scale < 1, blur: self.params.blur };
    for (const [step, want] of Object.entries(on)) {
      if (want === st.enabled?.[step]) continue;
      if (want) m.enableEffectInPipeline(self.name, effectName(step), st.cameras);
      else m.disableEffectInPipeline(self.name, effectName(step), st.cameras);
    }
    st.enabled = on;
  }

  // The frame's plan, at the sizes Babylon gives its post-processes (the AO: the upsample's texture).
  function framePlan(self) {
    const { width, height } = self.size;
    const up = self.passes.upsample.pp;
    const steps = effect.plan(self.params, width, height);
    for (const s of steps) {
      if (self.params.scale < 1 && s.pass === 'ssao' && up.width) Object.assign(s, { width: up.width, height: up.height });
      if (self.params.scale < 1 && s.pass === 'upsample' && up.width) s.from = { width: up.width, height: up.height };
    }
    return Object.fromEntries(steps.map((s) => [s.pass, s]));
  }

  // The post-process whose own texture holds a named image of this frame.
  function holder(self, image) {
    const next = (after) => STEPS.slice(STEPS.indexOf(after) + 1)
      .find((s) => s === 'composite' || (s === 'upsample' ? self.params.scale < 1 : s === 'blur' ? self.params.blur : true));
    const from = { gbuffer: 'encode', ao: 'ssao', ao_full: 'upsample', ao_blurred: 'blur' }[image];
    return from ? self.passes[next(from)].pp : null;
  }

  function apply(self, step, fx) {
    const s = framePlan(self)[step];
    const { state: uploads, program: p } = self.passes[step];
    for (const t of p.contract.textures) {
      const from = s.inputs[t.hlsl_name];
      if (from === 'depth') fx.setTexture(t.name, self[STATE].depth());
      else if (from === 'color') fx.setTextureFromPostProcess(t.name, self.passes.encode.pp);   // the scene's colour
      else if (from) fx.setTextureFromPostProcess(t.name, holder(self, from));
      else fx.setTexture(t.name, uploads.texture(t.hlsl_name));       // the LUT, the noise
    }
    const u = effect.uniforms(s, p.contract, self.params, cameraOf(self[STATE].cameras[0]));
    for (const m of p.contract.uniforms.members) {
      const v = u[m.member] ?? m.default;
      if (v !== undefined) setUniform(fx, uniformName(p, m), v);
    }
  }

  class LutaoAORenderingPipeline extends B.PostProcessRenderPipeline {
    // The output modes, as three's GTAOPass.OUTPUT: ao.output = LutaoAORenderingPipeline.OUTPUT.AO.
    static OUTPUT = effect.OUTPUT;

    // `name`, `scene`, the camera (or cameras) to attach to, and the parameters of lutao-effect.js
    // (radius in world units, intensity, bias, blur, scale, output, split), plus `depthSource`
    // (DEPTH_SOURCES), `bundle` (a loadBundle() result; default: this folder's) and `program`
    // (shader[.variant]).
    constructor(name, scene, cameras, options = {}) {
      super(scene.getEngine(), name);
      const { bundle = null, program = null, depthSource = 'auto', ...params } = options;
      if (!DEPTH_SOURCES.includes(depthSource)) {
        throw new Error(`lutao: depthSource ${JSON.stringify(depthSource)}; valid: ${DEPTH_SOURCES.join(', ')}`);
      }
      this[STATE] = { scene, cameras: [].concat(cameras), depthSource, attached: false };
      // Which depth the frames use: 'prepass' or 'own' (set when the pipeline is built).
      this.depthUsed = null;
      this.depthRenderer = null;
      this.bundle = null;
      this.plan = null;
      // A convention lutao cannot handle is refused here, by name; reversed Z is read from the engine.
      for (const c of this[STATE].cameras) effect.conventions(babylonConventions(c));
      this.params = { ...effect.defaults(), ...effect.checkParameters(params) };
      this.passes = {};
      // Parameters as properties (ao.radius = 3), as SSAO2RenderingPipeline's; checked, never clamped.
      effect.parameterProperties(this, () => this.params, (v) => this.setParameters(v));
      // Behind a guard: a property it does not have (SSAO2's ao.totalStrength = 3, a typo) throws,
      // naming the parameters, instead of changing nothing.
      const self = effect.guarded(this, 'LutaoAORenderingPipeline');
      this.ready = (bundle ? Promise.resolve(bundle) : loadBundle(new URL('./', import.meta.url)))
        .then((b) => build(self, b, program));
      return self;
    }

    get contract() { return this.bundle.contract; }

    get size() { const e = this[STATE].scene.getEngine(); return { width: e.getRenderWidth(), height: e.getRenderHeight() }; }

    get parameters() { return { ...this.params }; }

    // The G-buffer's storage: float (full precision), as the AO targets.
    get gbufferFormat() { return 'float'; }

    // The depth conventions read from the engine and the camera.
    get conventions() { return babylonConventions(this[STATE].cameras[0]); }

    setParameters(values) {
      Object.assign(this.params, effect.checkParameters(values, this.bundle?.contract));
      if (this[STATE].attached) enableSteps(this);
    }

    // What a pass wrote in the last frame (gbuffer, ao, ao_full, ao_blurred), RGBA floats in 0..1,
    // row 0 = bottom: for tests and for looking at the AO alone (Babylon's public readPixels).
    async read(name) {
      const pp = holder(this, name);
      const wrapper = pp?.inputTexture;
      if (!wrapper || (name === 'ao_full' && this.params.scale === 1) || (name === 'ao_blurred' && !this.params.blur)) {
        throw new Error(`lutao: nothing named ${name} was drawn in the last frame (scale ${this.params.scale}, blur ${this.params.blur})`);
      }
      const t = new B.BaseTexture(this[STATE].scene.getEngine(), wrapper.texture);
      const { width, height } = t.getSize();
      const px = await t.readPixels();
      const data = px instanceof Float32Array ? px : Float32Array.from(px, (v) => v / 255);
      return { width, height, data };
    }

    // Every GPU resource it made: its post-processes (their textures and effects), the LUT and noise,
    // the depth renderer it turned on; the prepass stays the scene's (its configuration turned off,
    // and the prepass told: it turns itself off when nothing else asks for it).
    dispose() {
      const st = this[STATE];
      const m = st.scene.postProcessRenderPipelineManager;
      if (st.attached) {
        m.detachCamerasFromRenderPipeline(this.name, st.cameras);
        m.removePipeline(this.name);
      }
      st.attached = false;
      for (const { pp, state: uploads } of Object.values(this.passes)) {
        pp.dispose();
        uploads.dispose();
      }
      this.passes = {};
      if (st.prePassConfig) st.prePassConfig.enabled = false;
      st.prePass?.markAsDirty();
      if (this.depthRenderer) st.scene.disableDepthRenderer(st.cameras[0]);
      this.depthRenderer = null;
      super.dispose();
    }
  }

  return {
    LutaoAORenderingPipeline, OUTPUT: effect.OUTPUT, DEPTH_SOURCES, uniformsFromCamera,
    rawTexture: (...a) => rawTexture(B, ...a),
    createPostProcess: (...a) => createPostProcess(B, ...a),
    createEffect: (...a) => createEffect(B, ...a),
  };
}
