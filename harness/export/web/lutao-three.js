// lutao-three.js -- lutao's AO as a three.js pass (three 0.187.0, the version the bundle is tested
// with), the way three's own GTAOPass is used:
//
//   const aoPass = new LutaoAOPass(scene, camera, width, height, { radius: 0.5 });
//   await aoPass.ready;
//   composer.addPass(aoPass);            // after a RenderPass; composer.setSize() resizes it too
//
// It reads the depth the scene's one render left in the composer's read buffer (a DepthTexture on the
// composer's render target; normals rebuilt from depth, or the app's normal buffer: setGBuffer), or
// else renders the scene's normals and depth itself (`depthSource: 'own'`, or a target without a
// depthTexture), encodes them (gbuffer_encode), runs the AO program, the blur and the composite onto
// the composer's read buffer (output 'composited', 'ao' or 'split').
// Each program is a RawShaderMaterial with GLSL 3 (the GLSL ES 3.00 program), its own two-triangle
// geometry, and every texture a DataTexture in the contract's state (NEAREST, no mipmaps, no flip, no
// premultiply, no colour space): three's TextureLoader defaults cost 0.088 mean AO.

import * as THREE from 'three';
import { Pass } from 'three/addons/postprocessing/Pass.js';
import { loadBundle } from './lutao-bundle.js';
import * as effect from './lutao-effect.js';
import { uniformsFromCamera } from './lutao-uniforms.js';

export { uniformsFromCamera };
export const OUTPUT = effect.OUTPUT;

// three writes its own `#version 300 es` line: a second one fails to compile.
const stripVersion = (src) => src.replace(/^\s*#version[^\n]*\n/, '');

function rgbToRgba(data, n) {
  const out = new Uint8Array(n * 4);
  for (let i = 0; i < n; i++) {
    out.set(data.subarray(3 * i, 3 * i + 3), 4 * i);
    out[4 * i + 3] = 255;
  }
  return out;
}

// A DataTexture in the contract's storage and sampler state; row 0 of `image.data` = bottom.
export function dataTexture(slot, image, format = null, sampler = null) {
  const fmt = format || image.format || slot.storage.format;
  const s = { ...slot.sampler, ...(sampler || {}) };
  let data = image.data;
  let type = THREE.UnsignedByteType;
  if (fmt === 'rgb8') data = rgbToRgba(data, image.width * image.height);
  else if (fmt === 'rgba16f') type = THREE.HalfFloatType;
  else if (fmt === 'rgba32f') type = THREE.FloatType;
  else if (fmt !== 'rgba8') throw new Error(`lutao: ${slot.hlsl_name}: no three.js storage for ${fmt}`);
  const t = new THREE.DataTexture(data, image.width, image.height, THREE.RGBAFormat, type);
  applySampler(t, s);
  t.needsUpdate = true;
  return t;
}

// The contract's sampler state on any texture (an engine's own render target's texture included).
export function applySampler(t, s) {
  const f = s.filter === 'linear' ? THREE.LinearFilter : THREE.NearestFilter;
  const w = s.wrap === 'repeat' ? THREE.RepeatWrapping : THREE.ClampToEdgeWrapping;
  t.minFilter = f;
  t.magFilter = f;
  t.wrapS = w;
  t.wrapT = w;
  t.generateMipmaps = false;
  t.flipY = false;
  t.premultiplyAlpha = false;
  t.unpackAlignment = 1;
  t.colorSpace = THREE.NoColorSpace;
  return t;
}

export function createMaterial(program, sources) {
  const uniforms = {};
  const u = program.uniforms;
  if (u.set_by === 'struct') {
    // three sets a struct uniform from an object value, member by member by name.
    uniforms[u.struct] = { value: Object.fromEntries(u.members.map((m) => [m.member, m.default])) };
  } else if (u.set_by !== 'none') {
    throw new Error(`lutao: three.js takes the struct-uniform GLSL ES 3.00 program (es300), not ${program.target}`);
  }
  for (const t of program.textures) uniforms[t.name] = { value: null };
  return new THREE.RawShaderMaterial({
    glslVersion: THREE.GLSL3, vertexShader: stripVersion(sources.vertex), fragmentShader: stripVersion(sources.fragment),
    uniforms, depthTest: false, depthWrite: false, blending: THREE.NoBlending,
  });
}

function fullScreenMesh(program, material) {
  const g = new THREE.BufferGeometry();
  const a = new THREE.Float32BufferAttribute(program.draw.vertices, 2);
  g.setAttribute(program.draw.attribute.name, a);
  // There is no `position` attribute to count vertices from or to bound: draw range and bounds are given.
  g.setDrawRange(0, program.draw.vertex_count);
  g.boundingSphere = new THREE.Sphere(new THREE.Vector3(), Infinity);
  const mesh = new THREE.Mesh(g, material);
  mesh.frustumCulled = false;
  return mesh;
}

// One lutao program drawn full screen by three: the shared part of SSAOPass and GBufferPass.
export class ProgramPass extends Pass {
  constructor(p) {
    super();
    this.contract = p.contract;
    this.material = createMaterial(p.contract, p.sources);
    this.mesh = fullScreenMesh(p.contract, this.material);
    this.scene = new THREE.Scene();
    this.scene.add(this.mesh);
    this.camera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.slots = Object.fromEntries(p.contract.textures.map((t) => [t.hlsl_name, t]));
    this.uploaded = [];          // the DataTextures it made (the LUT, the noise): its to dispose
  }

  slot(name) {
    const s = this.slots[name];
    if (!s) throw new Error(`lutao: ${this.contract.stages.fragment.file} has no texture ${name}`);
    return s;
  }

  upload(name, image, format = null, sampler = null) {
    const t = dataTexture(this.slot(name), image, format, sampler);
    this.material.uniforms[this.slot(name).name].value = t;
    this.uploaded.push(t);
    return t;
  }

  setTexture(name, texture) {
    this.material.uniforms[this.slot(name).name].value = applySampler(texture, this.slot(name).sampler);
  }

  setUniforms(values) {
    const u = this.contract.uniforms;
    if (u.set_by !== 'struct') return;
    const v = this.material.uniforms[u.struct].value;
    for (const m of u.members) if (values[m.member] !== undefined) v[m.member] = values[m.member];
  }

  setCamera(camera) {
    this.setUniforms(uniformsFromCamera(camera, this.contract));
  }

  dispose() {
    this.mesh.geometry.dispose();
    this.material.dispose();
    for (const t of this.uploaded) t.dispose();
    this.uploaded = [];
  }
}

// One lutao program with the bundle's LUT or noise uploaded (the low-level path; LutaoAOPass below
// is the effect). Not called SSAOPass: three has its own.
export class LutaoProgramPass extends ProgramPass {
  // `p` is bundle.program(name, 'es300'); `inputs` the bundle (its lut and noise).
  constructor(p, inputs = {}) {
    super(p);
    if (inputs.lut && this.slots._SampleTex) this.upload('_SampleTex', inputs.lut);
    if (inputs.noise && this.slots._NoiseTex) this.upload('_NoiseTex', inputs.noise);
    this.needsSwap = true;
  }

  setGBuffer(texture) {
    this.setTexture('_CameraDepthNormalsTexture', texture);
  }

  // EffectComposer: draw into writeBuffer (or the screen when renderToScreen).
  render(renderer, writeBuffer) {
    renderer.setRenderTarget(this.renderToScreen ? null : writeBuffer);
    renderer.render(this.scene, this.camera);
  }
}

// gbuffer_encode: three's own depth texture (and view normals, for the default variant) to the
// DepthNormals encoding, in a render target of its own (`target.texture` feeds SSAOPass).
export class LutaoGBufferPass extends ProgramPass {
  constructor(p, width = 1, height = 1) {
    super(p);
    this.target = new THREE.WebGLRenderTarget(width, height, { type: THREE.UnsignedByteType, format: THREE.RGBAFormat,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, depthBuffer: false, generateMipmaps: false });
    this.needsSwap = false;
  }

  // `camera` a PerspectiveCamera (near, far, fov in degrees, aspect) or {near, far, fovY, width, height}.
  setDepth(depthTexture, camera, normalTexture = null) {
    this.setTexture('_DepthTex', depthTexture);
    if (normalTexture) this.setTexture('_NormalTex', normalTexture);
    const img = depthTexture.image || {};
    const width = camera.width ?? img.width;
    const height = camera.height ?? img.height;
    this.setSize(width, height);
    this.setCamera({ near: camera.near, far: camera.far, fovY: camera.fovY ?? camera.fov, radius: 1, width, height });
  }

  setSize(width, height) {
    this.target.setSize(width, height);
  }

  render(renderer) {
    const prev = renderer.getRenderTarget();
    renderer.setRenderTarget(this.target);
    renderer.render(this.scene, this.camera);
    renderer.setRenderTarget(prev);
  }

  dispose() {
    super.dispose();
    this.target.dispose();
  }
}

// The plain function: one draw of `pass` into a WebGLRenderTarget (or the canvas when null).
export function renderProgram(renderer, pass, target = null) {
  const prev = renderer.getRenderTarget();
  renderer.setRenderTarget(target);
  renderer.render(pass.scene, pass.camera);
  renderer.setRenderTarget(prev);
}


// ---- the AO effect as an EffectComposer pass ------------------------------------------------------

function target(width, height, type = THREE.UnsignedByteType, depth = false) {
  const t = new THREE.WebGLRenderTarget(width, height, { type, format: THREE.RGBAFormat, minFilter: THREE.NearestFilter,
    magFilter: THREE.NearestFilter, depthBuffer: depth, generateMipmaps: false });
  t.texture.colorSpace = THREE.NoColorSpace;
  if (depth) {
    // 32-bit float depth: what a reversed depth buffer needs to keep its precision (and no worse
    // than 24 bits for a standard one).
    t.depthTexture = new THREE.DepthTexture(width, height);
    t.depthTexture.type = THREE.FloatType;
  }
  return t;
}

// The depth conventions three.js renders with: the camera's kind, and the renderer's
// reversedDepthBuffer / logarithmicDepthBuffer (WebGLRenderer options, in renderer.capabilities).
// three writes gl_FragCoord.z for an orthographic camera even with logarithmicDepthBuffer on
// (logdepthbuf_fragment: vIsPerspective == 0): its depth is then linear, not logarithmic.
function threeConventions(camera, renderer = null) {
  const orthographic = !!camera?.isOrthographicCamera;
  return { orthographic,
           reversedZ: !!renderer?.capabilities?.reversedDepthBuffer,
           logarithmic: !!renderer?.capabilities?.logarithmicDepthBuffer && !orthographic };
}

// The camera as lutao takes it. An OrthographicCamera's extents come from its projection matrix
// (2 / (right - left) and 2 / (top - bottom) on the diagonal), so zoom and setViewOffset are in; the
// view's centre does not change the AO.
function threeCamera(cam, conv) {
  if (!conv.orthographic) return { near: cam.near, far: cam.far, fovY: cam.fov, ...conv };
  const e = cam.projectionMatrix.elements;
  return { near: cam.near, far: cam.far, left: -1 / e[0], right: 1 / e[0], bottom: -1 / e[5], top: 1 / e[5], ...conv };
}

// Where the pass takes the scene's depth from (`depthSource`): 'auto' (the texture setGBuffer gave,
// else the composer's read buffer's depthTexture, else its own render), 'composer' (the read buffer's
// depthTexture, refused by name when the target has none), 'own' (it renders normals and depth itself:
// one more scene render a frame).
export const DEPTH_SOURCES = ['auto', 'composer', 'own'];

export class LutaoAOPass extends Pass {
  // The output modes, as GTAOPass.OUTPUT.
  static OUTPUT = effect.OUTPUT;

  // `scene`, `camera` (a PerspectiveCamera: near, far, fov in degrees), the frame's size, and the
  // parameters of lutao-effect.js (radius in world units, intensity, bias, blur, scale, output, split)
  // plus `depthSource` (DEPTH_SOURCES), `depthTexture` / `normalTexture` (the app's own: as
  // setGBuffer), `normals` (own render only; true: render view normals for the G-buffer, false: rebuild
  // them from depth), `bundle` (a loadBundle() result; default: this folder's) and `program`
  // (shader[.variant]).
  constructor(scene, camera, width, height, options = {}) {
    super();
    const { bundle = null, program = null, normals = true, depthSource = 'auto', depthTexture = null,
            normalTexture = null, ...params } = options;
    if (!DEPTH_SOURCES.includes(depthSource)) {
      throw new Error(`lutao: depthSource ${JSON.stringify(depthSource)}; valid: ${DEPTH_SOURCES.join(', ')}`);
    }
    // A convention lutao cannot handle is refused here, by name (the renderer's are read each frame).
    effect.conventions(threeConventions(camera));
    this.scene = scene;
    this.camera = camera;
    this.width = width;
    this.height = height;
    this.normals = normals;
    this.depthSource = depthSource;
    this.depthTexture = null;
    this.normalTexture = null;
    if (depthTexture) this.setGBuffer(depthTexture, normalTexture);
    // Which depth the last frame used: 'given' (setGBuffer), 'composer' or 'own'.
    this.depthUsed = null;
    this.needsSwap = true;
    this.params = { ...effect.defaults(), ...effect.checkParameters(params) };
    this.targets = {};
    this.programs = {};
    this.normalMaterial = new THREE.MeshNormalMaterial();
    this.bundle = null;
    this.plan = null;
    this.lastRenderer = null;
    this.conventions = null;
    // Parameters as properties (aoPass.radius = 3, aoPass.output = LutaoAOPass.OUTPUT.AO), as GTAOPass's.
    effect.parameterProperties(this, () => this.params, (v) => this.setParameters(v));
    // Behind a guard: a mistyped property (aoPass.raduis = 3) throws instead of changing nothing.
    const self = effect.guarded(this, 'LutaoAOPass');
    this.ready = (bundle ? Promise.resolve(bundle) : loadBundle(new URL('./', import.meta.url))).then((b) => {
      this.bundle = b;
      this.plan = effect.programs({ ...b.contract, ssao: program ?? b.contract.ssao });
      // An orthographic camera needs an AO program that has an orthographic mode: refused by name if not.
      effect.checkProgram(threeConventions(camera), b.program(this.plan.ssao, 'es300').contract);
      for (const n of [this.plan.encode, this.plan.encodeNormals, this.plan.ssao, this.plan.upsample, this.plan.blur,
                       this.plan.composite]) this.programFor(n);
      return self;
    });
    return self;
  }

  get contract() { return this.bundle.contract; }

  get size() { return { width: this.width, height: this.height }; }

  get parameters() { return { ...this.params }; }

  // The G-buffer's storage: float (full precision), as the AO targets.
  get gbufferFormat() { return 'float'; }

  // The app's own G-buffer, as GTAOPass.setGBuffer takes it: a DepthTexture the scene's render filled
  // (a float one keeps reversed Z and far/near = 10^5 exact) and, optionally, view-space normals packed
  // as MeshNormalMaterial writes them (n * 0.5 + 0.5); without one, normals are rebuilt from depth.
  // setGBuffer(null) goes back to depthSource.
  setGBuffer(depthTexture, normalTexture = null) {
    if (depthTexture && !depthTexture.isDepthTexture) throw new Error('lutao: setGBuffer takes a THREE.DepthTexture');
    if (depthTexture?.type === THREE.UnsignedShortType) {
      throw new Error('lutao: a 16-bit depth texture (UnsignedShortType) steps by 1/65536 of the depth range: bands ' +
                      'and contours in the AO; give a FloatType (or UnsignedIntType) DepthTexture');
    }
    this.depthTexture = depthTexture || null;
    this.normalTexture = depthTexture ? normalTexture || null : null;
  }

  // The depth (and normals) of this frame: the app's, the composer's or the pass's own render.
  gbufferInputs(renderer, readBuffer) {
    if (this.depthSource !== 'own') {
      if (this.depthTexture) return { depth: this.depthTexture, normal: this.normalTexture, used: 'given' };
      const d = readBuffer?.depthTexture;
      if (d) {
        this.setGBuffer(d);          // its type checked; not kept: the composer swaps its buffers
        this.depthTexture = null;
        return { depth: d, normal: null, used: 'composer' };
      }
      if (this.depthSource === 'composer') {
        throw new Error("lutao: depthSource 'composer': the composer's read buffer has no depthTexture; give the " +
                        'EffectComposer a WebGLRenderTarget with one (the README), or use depthSource: \'auto\'');
      }
    }
    const t = this.renderNormals(renderer);
    return { depth: t.depthTexture, normal: this.normals ? t.texture : null, used: 'own' };
  }

  programFor(name) {
    if (!this.programs[name]) this.programs[name] = new LutaoProgramPass(this.bundle.program(name, 'es300'), this.bundle);
    return this.programs[name];
  }

  setParameters(values) {
    Object.assign(this.params, effect.checkParameters(values, this.bundle?.contract));
  }

  setSize(width, height) {
    this.width = width;
    this.height = height;
  }

  targetFor(name, w, h) {
    const t = this.targets[name];
    if (t && t.width === w && t.height === h) return t;
    t?.dispose();
    // The G-buffer in float, as the AO: the DepthNormals encoding decodes to float32 precision there
    // (an RGBA8 G-buffer steps by far/65536: bands at far/near = 10^5).
    this.targets[name] = name === 'normal' ? target(w, h, THREE.UnsignedByteType, true) : target(w, h, THREE.FloatType);
    return this.targets[name];
  }

  // The scene's view normals (MeshNormalMaterial: normal * 0.5 + 0.5) and its depth, in one target.
  renderNormals(renderer) {
    const t = this.targetFor('normal', this.width, this.height);
    const saved = { override: this.scene.overrideMaterial, background: this.scene.background,
                    clear: renderer.getClearColor(new THREE.Color()), alpha: renderer.getClearAlpha(),
                    autoClear: renderer.autoClear, target: renderer.getRenderTarget() };
    this.scene.overrideMaterial = this.normalMaterial;
    this.scene.background = null;
    renderer.setClearColor(0x8080ff, 1);
    renderer.autoClear = true;
    renderer.setRenderTarget(t);
    renderer.render(this.scene, this.camera);
    this.scene.overrideMaterial = saved.override;
    this.scene.background = saved.background;
    renderer.setClearColor(saved.clear, saved.alpha);
    renderer.autoClear = saved.autoClear;
    renderer.setRenderTarget(saved.target);
    return t;
  }

  // EffectComposer: the AO of what the scene shows, composited onto readBuffer, into writeBuffer.
  render(renderer, writeBuffer, readBuffer) {
    if (!this.bundle) throw new Error('lutao: LutaoAOPass is not ready: await aoPass.ready before the first frame');
    this.lastRenderer = renderer;
    const cam = this.camera;
    const conv = threeConventions(cam, renderer);
    const camera = threeCamera(cam, conv);
    this.conventions = conv;
    const g = this.gbufferInputs(renderer, readBuffer);
    this.depthUsed = g.used;
    const images = { depth: g.depth, normal: g.normal, color: readBuffer?.texture };
    const prev = renderer.getRenderTarget();
    for (const step of effect.plan(this.params, this.width, this.height)) {
      const name = step.pass === 'encode' ? (g.normal ? this.plan.encodeNormals : this.plan.encode) : this.plan[step.pass];
      const pass = this.programFor(name);
      for (const [slot, from] of Object.entries(effect.bindings(step, pass.contract))) {
        if (!images[from]) throw new Error(`lutao: ${name} needs ${from} for ${slot}`);
        // The composer's own buffer and the app's depth and normals are sampled as they are (same
        // size: pixel centres), never changed.
        if (from === 'color' || (g.used !== 'own' && (from === 'depth' || from === 'normal'))) pass.material.uniforms[pass.slot(slot).name].value = images[from];
        else pass.setTexture(slot, images[from]);
      }
      pass.setUniforms(effect.uniforms(step, pass.contract, this.params, camera));
      let out = null;
      if (step.out !== 'frame') out = this.targetFor(step.out, step.width, step.height);
      else if (!this.renderToScreen) out = writeBuffer;
      renderer.setRenderTarget(out);
      renderer.render(pass.scene, pass.camera);
      if (step.out !== 'frame') images[step.out] = out.texture;
    }
    renderer.setRenderTarget(prev);
  }

  // What a pass wrote in the last frame (gbuffer, ao, ao_full, ao_blurred), RGBA floats in 0..1,
  // row 0 = bottom: for tests and for looking at the AO alone. Needs the renderer.
  read(name, renderer = this.lastRenderer) {
    const t = this.targets[name];
    if (!t) throw new Error(`lutao: nothing named ${name} was drawn; drawn: ${Object.keys(this.targets).join(', ')}`);
    const float = t.texture.type === THREE.FloatType;
    const px = float ? new Float32Array(t.width * t.height * 4) : new Uint8Array(t.width * t.height * 4);
    renderer.readRenderTargetPixels(t, 0, 0, t.width, t.height, px);
    return { width: t.width, height: t.height, data: float ? px : Float32Array.from(px, (v) => v / 255) };
  }

  // Every GPU resource it made: its targets (and their depth textures), programs, geometry, the
  // LUT and noise textures; the app's textures (setGBuffer, the composer's) are the app's.
  dispose() {
    for (const t of Object.values(this.targets)) {
      t.depthTexture?.dispose();
      t.dispose();
    }
    this.targets = {};
    for (const p of Object.values(this.programs)) p.dispose();
    this.programs = {};
    this.normalMaterial.dispose();
  }
}
