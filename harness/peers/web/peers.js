// Other people's AO in their own engines, on lutao's scenes (harness/peers/). One generator per engine
// builds the scene from its spec (scene_spec.py); each entry is a peer or one of lutao's bundles,
// drawn with only its AO shown and read back as floats (row 0 = bottom), or timed.
import * as THREE from 'three';
import { EffectComposer } from 'three/addons/postprocessing/EffectComposer.js';
import { RenderPass } from 'three/addons/postprocessing/RenderPass.js';
import { GTAOPass } from 'three/addons/postprocessing/GTAOPass.js';
import { SSAOPass } from 'three/addons/postprocessing/SSAOPass.js';
import { N8AOPass } from 'n8ao';

const B = window.BABYLON;

function encode(f32) {
  const u8 = new Uint8Array(f32.buffer, f32.byteOffset, f32.byteLength);
  let s = '';
  for (let i = 0; i < u8.length; i += 0x8000) s += String.fromCharCode.apply(null, u8.subarray(i, i + 0x8000));
  return btoa(s);
}

// The heavy scene's instanced spheres (scene_spec.heavy): one index array of rings x segments quads
// (two triangles each), the same in both engines.
export function sphereArrays(rings, segs, r) {
  const pos = [], nor = [], idx = [];
  for (let j = 0; j <= rings; j++) {
    const t = (j / rings) * Math.PI;
    for (let i = 0; i <= segs; i++) {
      const ph = (i / segs) * 2 * Math.PI;
      const n = [Math.sin(t) * Math.cos(ph), Math.cos(t), Math.sin(t) * Math.sin(ph)];
      pos.push(n[0] * r, n[1] * r, n[2] * r);
      nor.push(...n);
    }
  }
  for (let j = 0; j < rings; j++) {
    for (let i = 0; i < segs; i++) {
      const a = j * (segs + 1) + i, b = a + 1, c = a + segs + 1, d = c + 1;
      idx.push(a, b, c, b, d, c);
    }
  }
  return { pos, nor, idx };
}

// ---- three.js --------------------------------------------------------------------------------------

export function threeScene(spec) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0, 0, 0);
  // The surfaces' colour: white, or the spec's (a test's check that only AO is read back).
  const colour = new THREE.Color(...(spec.colour || [1, 1, 1]));
  const mat = new THREE.MeshStandardMaterial({ color: colour, roughness: 1 });
  for (const p of spec.primitives) {
    let mesh;
    if (p.type === 'quad') {
      const g = new THREE.BufferGeometry();
      const c = p.centre, u = p.u, v = p.v;
      const at = (a, b) => [c[0] + a * u[0] + b * v[0], c[1] + a * u[1] + b * v[1], c[2] + a * u[2] + b * v[2]];
      g.setAttribute('position', new THREE.Float32BufferAttribute([...at(-1, -1), ...at(1, -1), ...at(1, 1), ...at(-1, -1), ...at(1, 1), ...at(-1, 1)], 3));
      g.setAttribute('normal', new THREE.Float32BufferAttribute(Array(6).fill(p.normal).flat(), 3));
      mesh = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: colour, roughness: 1, side: THREE.DoubleSide }));
    } else if (p.type === 'instances') {
      const m = sphereArrays(p.rings, p.segments, p.radius);
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(m.pos, 3));
      g.setAttribute('normal', new THREE.Float32BufferAttribute(m.nor, 3));
      g.setIndex(m.idx);
      mesh = new THREE.InstancedMesh(g, mat, p.at.length);
      const t = new THREE.Matrix4();
      p.at.forEach((c, i) => mesh.setMatrixAt(i, t.makeTranslation(c[0], c[1], c[2])));
    } else if (p.type === 'sphere') {
      mesh = new THREE.Mesh(new THREE.SphereGeometry(p.radius, 192, 96), mat);
      mesh.position.set(...p.centre);
    } else {
      mesh = new THREE.Mesh(new THREE.BoxGeometry(...p.size), mat);
      mesh.position.set(...p.centre);
    }
    scene.add(mesh);
  }
  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 2));
  const c = spec.camera;
  const camera = new THREE.PerspectiveCamera(c.fov_y, spec.width / spec.height, c.near, c.far);
  camera.position.set(...c.position);
  camera.up.set(0, 1, 0);
  camera.lookAt(...c.target);
  camera.updateMatrixWorld();
  return { scene, camera };
}

// A renderer (a WebGL context) of its own for every entry: three's GTAOPass draws differently when
// another one was made in the same context before it (measured: a quarter of the pixels, up to 0.35),
// so no entry may inherit another's state.
function renderer3(w, h) {
  const r = new THREE.WebGLRenderer({ antialias: false });
  r.setPixelRatio(1);
  r.setSize(w, h, false);
  return r;
}

async function threeEntry(spec, entry) {
  const { width: w, height: h } = spec;
  const renderer = renderer3(w, h);
  const { scene, camera } = threeScene(spec);
  const rt = new THREE.WebGLRenderTarget(w, h, { type: THREE.FloatType, depthBuffer: true });
  const composer = new EffectComposer(renderer, rt);
  composer.renderToScreen = false;
  composer.setSize(w, h);
  const s = entry.settings || {};
  let pass = null;
  if (entry.kind !== 'n8ao') composer.addPass(new RenderPass(scene, camera));
  if (entry.kind === 'three-gtao') {
    pass = new GTAOPass(scene, camera, w, h);
    pass.output = GTAOPass.OUTPUT.Denoise;
    pass.updateGtaoMaterial(s);
  } else if (entry.kind === 'three-ssao') {
    const { kernelSize, ...rest } = s;              // a constructor argument (undefined: its default, 32)
    pass = new SSAOPass(scene, camera, w, h, kernelSize);
    pass.output = SSAOPass.OUTPUT.Blur;
    Object.assign(pass, rest);
  } else if (entry.kind === 'n8ao') {
    pass = new N8AOPass(scene, camera, w, h);
    pass.setDisplayMode('AO');
    const { qualityMode, ...rest } = s;
    if (qualityMode) pass.setQualityMode(qualityMode);   // first: it sets the sample counts the rest may change
    // Read linearly: N8AOPass sRGB-encodes its output while gammaCorrection is true, its default
    // (src/N8AOPass.js:106, :823); a user's composer encodes once, at its end. A setting may override it.
    Object.assign(pass.configuration, { gammaCorrection: false, ...rest });
  } else if (entry.kind === 'lutao') {
    const { LutaoAOPass } = await import(entry.base + 'lutao-three.js');
    const { loadBundle } = await import(entry.base + 'lutao-bundle.js');
    // entry.settings: lutao's own speed settings (peers.toml [[lutao]] settings: scale 0.5), as a user sets them.
    pass = new LutaoAOPass(scene, camera, w, h, { output: 'ao', program: entry.variant, ...s,
                                                  bundle: await loadBundle(new URL(entry.base, location.href)) });
    await pass.ready;
  }
  if (pass) composer.addPass(pass);
  return {
    pass, renderer,
    frame() { composer.render(); },
    read() {
      composer.render();
      const px = new Float32Array(w * h * 4);
      renderer.readRenderTargetPixels(composer.readBuffer, 0, 0, w, h, px);
      return px;
    },
    finish() { const px = new Float32Array(4); renderer.readRenderTargetPixels(composer.readBuffer, 0, 0, 1, 1, px); },
    dispose() { composer.dispose(); pass?.dispose?.(); renderer.dispose(); renderer.forceContextLoss(); },
  };
}

// ---- Babylon.js ------------------------------------------------------------------------------------

// An engine (a WebGL context) of its own for every entry, as for three: nothing inherited.
function engineB(w, h) {
  const canvas = document.createElement('canvas');
  canvas.width = w; canvas.height = h;
  document.body.appendChild(canvas);
  const engine = new B.Engine(canvas, false, { preserveDrawingBuffer: true, antialias: false, stencil: true });
  engine.setSize(w, h);
  return engine;
}

export function babylonScene(engine, spec) {
  const scene = new B.Scene(engine);
  scene.useRightHandedSystem = true;              // lutao's scenes, like three's, are right-handed
  scene.clearColor = new B.Color4(0, 0, 0, 1);
  const mat = new B.StandardMaterial('m', scene);
  mat.diffuseColor = new B.Color3(...(spec.colour || [1, 1, 1]));
  mat.backFaceCulling = false;
  for (const p of spec.primitives) {
    let mesh;
    if (p.type === 'quad') {
      const c = p.centre, u = p.u, v = p.v;
      const at = (a, b) => [c[0] + a * u[0] + b * v[0], c[1] + a * u[1] + b * v[1], c[2] + a * u[2] + b * v[2]];
      mesh = new B.Mesh('quad', scene);
      const vd = new B.VertexData();
      vd.positions = [...at(-1, -1), ...at(1, -1), ...at(1, 1), ...at(-1, 1)];
      vd.indices = [0, 1, 2, 0, 2, 3];
      vd.normals = Array(4).fill(p.normal).flat();
      vd.applyToMesh(mesh);
    } else if (p.type === 'instances') {
      const m = sphereArrays(p.rings, p.segments, p.radius);
      mesh = new B.Mesh('instances', scene);
      const vd = new B.VertexData();
      vd.positions = m.pos;
      vd.normals = m.nor;
      vd.indices = m.idx;
      vd.applyToMesh(mesh);
      const buf = new Float32Array(16 * p.at.length);
      p.at.forEach((c, i) => B.Matrix.Translation(c[0], c[1], c[2]).copyToArray(buf, 16 * i));
      mesh.thinInstanceSetBuffer('matrix', buf, 16);
    } else if (p.type === 'sphere') {
      mesh = B.MeshBuilder.CreateSphere('s', { diameter: 2 * p.radius, segments: 96 }, scene);
      mesh.position.set(...p.centre);
    } else {
      mesh = B.MeshBuilder.CreateBox('b', { width: p.size[0], height: p.size[1], depth: p.size[2] }, scene);
      mesh.position.set(...p.centre);
    }
    mesh.material = mat;
  }
  new B.HemisphericLight('h', new B.Vector3(0, 1, 0), scene);
  const c = spec.camera;
  const camera = new B.FreeCamera('c', new B.Vector3(...c.position), scene);
  camera.setTarget(new B.Vector3(...c.target));
  camera.fov = (c.fov_y * Math.PI) / 180;
  camera.minZ = c.near;
  camera.maxZ = c.far;
  return { scene, camera };
}

async function babylonEntry(spec, entry) {
  const { width: w, height: h } = spec;
  const engine = engineB(w, h);
  const { scene, camera } = babylonScene(engine, spec);
  const s = entry.settings || {};
  let pipeline = null;
  if (entry.kind === 'babylon-ssao2') {
    const { ssaoRatio = 1, ...rest } = s;          // the ratio is a constructor argument
    pipeline = new B.SSAO2RenderingPipeline('ssao2', scene, { ssaoRatio, blurRatio: 1 }, [camera]);
    Object.assign(pipeline, rest);
    scene.postProcessRenderPipelineManager.disableEffectInPipeline('ssao2', pipeline.SSAOCombineRenderEffect, camera);
  } else if (entry.kind === 'babylon-ssao') {
    const { ssaoRatio = 1, ...rest } = s;
    pipeline = new B.SSAORenderingPipeline('ssao', scene, { ssaoRatio, combineRatio: 1 }, [camera]);
    Object.assign(pipeline, rest);
    scene.postProcessRenderPipelineManager.disableEffectInPipeline('ssao', pipeline.SSAOCombineRenderEffect, camera);
  } else if (entry.kind === 'lutao') {
    // The bundle's script-tag entry, made on this page's BABYLON (lutao-babylon.js imports @babylonjs/core).
    const { LutaoAORenderingPipeline } = (await import(entry.base + 'lutao-babylon-umd.js')).lutaoBabylon(B);
    const { loadBundle } = await import(entry.base + 'lutao-bundle.js');
    pipeline = new LutaoAORenderingPipeline('lutao', scene, camera, { output: 'ao', program: entry.variant, ...s,
                                                                        bundle: await loadBundle(new URL(entry.base, location.href)) });
    await pipeline.ready;
  }
  await scene.whenReadyAsync();
  const gl = engine._gl;
  return {
    pass: pipeline, scene,
    frame() { scene.render(); },
    read() {
      scene.render();
      const px = new Uint8Array(w * h * 4);
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      return Float32Array.from(px, (x) => x / 255);
    },
    finish() { const px = new Uint8Array(4); gl.bindFramebuffer(gl.FRAMEBUFFER, null); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); },
    dispose() { pipeline?.dispose(); scene.dispose(); engine.dispose(); engine.getRenderingCanvas()?.remove(); },
  };
}

const ENTRY_OF = { three: threeEntry, babylon: babylonEntry };

// Peers draw their sample kernels and noise with Math.random when they are made: seeded here, so the
// same run gives the same images (and two runs of one peer can be compared at all).
function seeded(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6D2B79F5) >>> 0;
    let t = Math.imul(a ^ (a >>> 15), 1 | a);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
const ENTRY = ENTRY_OF;

// Math.random seeded for the whole of a call: a peer may draw its kernel when made or at its first frame.
async function withSeed(fn) {
  const random = Math.random;
  Math.random = seeded(1);
  try {
    return await fn();
  } finally {
    Math.random = random;
  }
}

// One entry on one scene: its AO (RGBA floats, row 0 = bottom) and, for lutao's, its G-buffer.
window.lutaoPeerRender = (a) => withSeed(() => peerRender(a));

async function peerRender({ spec, entry, engine, again = false }) {
  const e = await ENTRY[engine](spec, entry);
  try {
    e.read();                                     // a first frame: every program compiled, denoisers warm
    const ao = e.read();
    const out = { ao: encode(ao) };
    if (again) out.again = encode(e.read());      // a third frame: the same, for a method without history
    if (entry.kind === 'lutao') {
      const g = await e.pass.read('gbuffer', e.renderer);
      out.gbuffer = encode(g.data);
    }
    return out;
  } finally {
    e.dispose();
  }
}

// Every entry's frame time on one scene, interleaved rounds; `scene` is the engine drawing the scene
// alone (its RenderPass, or its plain render), whose time each entry's is taken against.
window.lutaoPeerTime = (a) => withSeed(() => peerTime(a));

// Chromium keeps at most 16 live WebGL contexts (older ones are lost and then draw nothing, in no
// time); every entry has its own. So the peers are timed in batches, each with the scene alone and
// lutao's entries beside them: every ratio is of two entries timed in the same rounds.
const BATCH = 8;

async function peerTime({ spec, entries, engine, rounds, frames }) {
  const lutao = entries.filter((en) => en.kind === 'lutao');
  const others = entries.filter((en) => en.kind !== 'lutao');
  const batches = [];
  for (let i = 0; i < Math.max(others.length, 1); i += BATCH) {
    batches.push(await timeBatch(spec, engine, [{ name: 'scene', kind: 'scene' }, ...lutao,
                                                ...others.slice(i, i + BATCH)], rounds, frames));
  }
  return { batches };
}

async function timeBatch(spec, engine, all, rounds, frames) {
  const made = [];
  for (const en of all) {
    const e = await ENTRY[engine](spec, en);
    e.frame(); e.finish();
    made.push([en.name, e]);
  }
  const ms = Object.fromEntries(all.map((en) => [en.name, []]));
  for (let r = 0; r < rounds; r++) {
    const order = made.map((_, i) => made[(i + r) % made.length]);
    for (const [name, e] of order) {
      const t0 = performance.now();
      for (let k = 0; k < frames; k++) e.frame();
      e.finish();
      ms[name].push((performance.now() - t0) / frames);
    }
  }
  for (const [, e] of made) e.dispose();
  return ms;
}
window.lutaoPeersReady = true;
